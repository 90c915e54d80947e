//! The committed `openapi/openapi.json` must equal the document generated
//! from the code. `UPDATE_OPENAPI=1 cargo test --test api openapi` rewrites
//! it after an intended API change.

use std::path::Path;

use motionsmith::api::{self, API_VERSION};
use serde_json::Value;

fn generated() -> String {
    let mut text = serde_json::to_string_pretty(&api::openapi()).expect("document serialises");
    text.push('\n');
    text
}

#[test]
fn committed_openapi_document_matches_the_code() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi/openapi.json");
    let fresh = generated();
    if std::env::var_os("UPDATE_OPENAPI").is_some_and(|v| v == "1") {
        std::fs::write(&path, &fresh).expect("openapi/openapi.json is writable");
        println!("rewrote {}", path.display());
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "openapi/openapi.json is out of date with the code; \
         run `UPDATE_OPENAPI=1 cargo test --test api openapi` and commit the result"
    );
}

#[test]
fn the_document_pins_its_api_version() {
    let doc: Value = serde_json::from_str(&generated()).unwrap();
    assert_eq!(doc["info"]["version"], API_VERSION);
    assert_eq!(doc["openapi"].as_str().map(|v| &v[..2]), Some("3."));
}

#[test]
fn every_operation_documents_a_success_body_and_problem_json_errors() {
    let doc: Value = serde_json::from_str(&generated()).unwrap();
    let paths = doc["paths"].as_object().expect("paths");
    assert!(paths.contains_key("/v1/inspect"));
    for (path, item) in paths {
        for (method, op) in item.as_object().unwrap() {
            let responses = op["responses"].as_object().expect("responses");
            let success = responses
                .iter()
                .find(|(code, _)| code.starts_with('2'))
                .unwrap_or_else(|| panic!("{method} {path} has no 2xx"));
            assert!(
                success.1.get("content").is_some() || success.0 == "204",
                "{method} {path} documents no 2xx body"
            );
            let problems: Vec<&String> = responses
                .iter()
                .filter(|(code, _)| code.starts_with('4') || code.starts_with('5'))
                .map(|(code, r)| {
                    assert!(
                        r["content"]["application/problem+json"].is_object(),
                        "{method} {path} {code} is not problem+json"
                    );
                    code
                })
                .collect();
            let probe = path == "/healthz";
            assert!(
                probe || !problems.is_empty(),
                "{method} {path} lists no problem responses"
            );
            if path.starts_with("/v1/") {
                assert!(
                    problems.iter().any(|c| c.starts_with('4')),
                    "{method} {path} lists no 4xx"
                );
            }
        }
    }
}

fn collect_refs<'a>(value: &'a Value, out: &mut Vec<&'a str>) {
    match value {
        Value::Object(map) => {
            for (key, v) in map {
                match (key.as_str(), v) {
                    ("$ref", Value::String(r)) => out.push(r),
                    _ => collect_refs(v, out),
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|v| collect_refs(v, out)),
        _ => {}
    }
}

#[test]
fn every_schema_reference_resolves() {
    let doc: Value = serde_json::from_str(&generated()).unwrap();
    let mut refs = Vec::new();
    collect_refs(&doc, &mut refs);
    assert!(!refs.is_empty());
    for r in refs {
        let name = r
            .strip_prefix("#/components/schemas/")
            .unwrap_or_else(|| panic!("unexpected reference {r}"));
        assert!(
            doc["components"]["schemas"][name].is_object(),
            "{r} is referenced but not defined"
        );
    }
}
