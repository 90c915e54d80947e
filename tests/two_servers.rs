//! Two server processes of the built binary on loopback: a model trained on
//! one replica, exported and sent inline to the other, gives the same
//! emphasize answer byte for byte. This is what lets any replica serve any
//! request (README, "Scaling"): nothing but the request itself is needed.

#[allow(dead_code)]
mod common;

use std::net::SocketAddr;

use serde_json::Value;

use common::http::{self, Reply};
use common::server::Binary;
use common::walkers::{analyze_body, emphasize_female, gender_walkers};

fn spawn() -> Binary {
    Binary::start(&["--cpu-budget-secs", "120"])
}

/// One exchange with an optional JSON body; answers carry a content length.
fn request(addr: SocketAddr, method: &str, path: &str, json: Option<&Value>) -> (u16, Vec<u8>) {
    let Reply { status, head, body } = http::json_exchange(addr, method, path, json);
    assert!(
        !head
            .to_ascii_lowercase()
            .contains("transfer-encoding: chunked"),
        "answers carry a content length"
    );
    (status, body)
}

#[test]
fn a_model_exported_from_one_replica_gives_the_same_emphasize_answer_on_another() {
    let (a, b) = (spawn(), spawn());
    let set = gender_walkers(22);
    let id = http::trained_model_id(a.addr, &analyze_body(&set[..10]));

    let (status, exported) = request(a.addr, "GET", &format!("/v1/models/{id}/export"), None);
    assert_eq!(status, 200);
    let model: Value = serde_json::from_slice(&exported).expect("an exported model");

    let emphasize = |model: (&str, Value)| emphasize_female(&set[21].0, model);
    // Replica B has never seen the model: by id it does not know it.
    let (status, _) = request(
        b.addr,
        "POST",
        "/v1/emphasize",
        Some(&emphasize(("model_id", Value::String(id.clone())))),
    );
    assert_eq!(status, 404);

    let (status, on_a) = request(
        a.addr,
        "POST",
        "/v1/emphasize",
        Some(&emphasize(("model_id", Value::String(id)))),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&on_a));
    let (status, on_b) = request(
        b.addr,
        "POST",
        "/v1/emphasize",
        Some(&emphasize(("model", model))),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&on_b));
    assert!(on_a == on_b, "the two replicas answer differently");
    // The answer is a real edit: the clip changed and the report says so.
    let answer: Value = serde_json::from_slice(&on_b).expect("json");
    let out = answer["bvh"].as_str().expect("bvh");
    assert!(out.starts_with("HIERARCHY"));
    assert_ne!(out, set[21].0);
}
