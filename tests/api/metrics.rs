//! `GET /metrics`: one request to every route is counted under its route
//! template with the status it got; the in-flight gauge and the cache
//! figures match what the test did. Each router has its own registry, so
//! counts are exact even with many routers in this process.

use std::collections::BTreeMap;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode, header};
use motionsmith::config::Config;
use motionsmith::domain::synth::{LabelledWalkers, PlantedAttribute};
use motionsmith::ops::models::ModelList;
use serde_json::Value;

use crate::common::walkers::{analyze_body, walker_texts};
use crate::helpers::{app, app_with, get, post_json, send};

/// `(method, route, status)` of one request line.
type Series = (String, String, String);

/// The samples of metric `name`, keyed by their label set.
fn samples(text: &str, name: &str) -> BTreeMap<BTreeMap<String, String>, f64> {
    let mut out = BTreeMap::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let Some(rest) = line.strip_prefix(name) else {
            continue;
        };
        let (labels, value) = match rest.strip_prefix('{') {
            Some(r) => {
                let (l, v) = r.split_once("} ").expect("labels close before the value");
                (l, v)
            }
            None => match rest.strip_prefix(' ') {
                Some(v) => ("", v),
                None => continue, // a longer name with this prefix
            },
        };
        let mut set = BTreeMap::new();
        for pair in labels.split("\",").filter(|p| !p.is_empty()) {
            let (k, v) = pair.split_once("=\"").expect("label is k=\"v\"");
            set.insert(k.to_string(), v.trim_end_matches('"').to_string());
        }
        out.insert(set, value.parse::<f64>().expect("sample value is a number"));
    }
    out
}

fn scalar(text: &str, name: &str) -> f64 {
    let s = samples(text, name);
    assert_eq!(s.len(), 1, "one unlabelled `{name}` sample in:\n{text}");
    s[&BTreeMap::new()]
}

/// Request counts by (method, route, status).
fn request_counts(text: &str, name: &str) -> BTreeMap<Series, f64> {
    samples(text, name)
        .into_iter()
        .map(|(l, v)| {
            (
                (l["method"].clone(), l["route"].clone(), l["status"].clone()),
                v,
            )
        })
        .collect()
}

async fn scrape(app: &axum::Router) -> String {
    let answer = get(app, "/metrics").await;
    assert_eq!(answer.status, StatusCode::OK);
    assert!(
        answer.content_type().starts_with("text/plain"),
        "{}",
        answer.content_type()
    );
    answer.text()
}

/// Every documented operation as `(method, template)`, plus the routes
/// outside the OpenAPI document.
fn every_route() -> Vec<(Method, String)> {
    let mut routes = Vec::new();
    for (path, item) in motionsmith::api::openapi().paths.paths {
        let ops = [
            (Method::GET, item.get.is_some()),
            (Method::POST, item.post.is_some()),
            (Method::PUT, item.put.is_some()),
            (Method::DELETE, item.delete.is_some()),
            (Method::PATCH, item.patch.is_some()),
        ];
        for (m, present) in ops {
            if present {
                routes.push((m, path.clone()));
            }
        }
    }
    assert!(routes.len() >= 10, "the document lists the API: {routes:?}");
    for extra in ["/", "/assets/{file}", "/openapi.json", "/metrics"] {
        routes.push((Method::GET, extra.to_string()));
    }
    routes
}

/// A concrete path for a template: every `{param}` becomes `x1`.
fn concrete(template: &str) -> String {
    let mut out = String::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let close = rest[open..].find('}').expect("closed parameter") + open;
        out.push_str("x1");
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    out
}

#[tokio::test]
async fn metrics_counts_one_request_to_each_route_under_its_template_and_status() {
    let app = app();
    let mut expected: BTreeMap<Series, f64> = BTreeMap::new();
    for (method, template) in every_route() {
        let request = Request::builder()
            .method(method.clone())
            .uri(concrete(&template))
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from("{}"))
            .expect("request");
        let answer = send(&app, request).await;
        *expected
            .entry((
                method.to_string(),
                template,
                answer.status.as_u16().to_string(),
            ))
            .or_insert(0.0) += 1.0;
    }
    let raw = "/v1/no/such/route/7f3a9";
    let answer = get(&app, raw).await;
    assert_eq!(answer.status, StatusCode::NOT_FOUND);
    *expected
        .entry(("GET".into(), "unmatched".into(), "404".into()))
        .or_insert(0.0) += 1.0;

    let text = scrape(&app).await;
    assert_eq!(request_counts(&text, "http_requests_total"), expected);
    // Every counted request was also timed.
    assert_eq!(
        request_counts(&text, "http_request_duration_seconds_count"),
        expected
    );
    // Ids and raw paths never become labels.
    assert!(!text.contains("x1") && !text.contains("7f3a9"), "{text}");
    // The scrape being answered is the one request in flight.
    assert_eq!(scalar(&text, "http_requests_in_flight"), 1.0);
    for name in [
        "motionsmith_cache_models",
        "motionsmith_cache_bytes",
        "motionsmith_cache_hits_total",
        "motionsmith_cache_evictions_total",
    ] {
        assert_eq!(scalar(&text, name), 0.0, "{name}");
    }
    assert_eq!(scalar(&text, "motionsmith_cache_max_models"), 64.0);
    // Looking up model `x1` (get, export) missed the cache.
    assert!(scalar(&text, "motionsmith_cache_misses_total") >= 2.0);

    // The first scrape is counted once it has finished.
    let again = scrape(&app).await;
    let counts = request_counts(&again, "http_requests_total");
    let metrics_get = ("GET".to_string(), "/metrics".to_string(), "200".to_string());
    assert_eq!(counts[&metrics_get], expected[&metrics_get] + 1.0);
}

#[tokio::test]
async fn routers_built_side_by_side_keep_separate_counts() {
    let a = app();
    let b = app();
    for _ in 0..3 {
        assert_eq!(get(&a, "/healthz").await.status, StatusCode::OK);
    }
    get(&b, "/healthz").await;
    let key = ("GET".to_string(), "/healthz".to_string(), "200".to_string());
    assert_eq!(
        request_counts(&scrape(&a).await, "http_requests_total")[&key],
        3.0
    );
    assert_eq!(
        request_counts(&scrape(&b).await, "http_requests_total")[&key],
        1.0
    );
}

#[tokio::test]
async fn metrics_stay_open_with_a_token_and_count_the_refused_requests() {
    let app = app_with(Config {
        api_token: Some("s3cret-token".into()),
        ..Config::default()
    });
    assert_eq!(
        get(&app, "/v1/models").await.status,
        StatusCode::UNAUTHORIZED
    );
    let text = scrape(&app).await;
    let key = (
        "GET".to_string(),
        "/v1/models".to_string(),
        "401".to_string(),
    );
    assert_eq!(request_counts(&text, "http_requests_total")[&key], 1.0);
}

#[tokio::test]
async fn latency_buckets_are_cumulative_and_end_at_the_request_count() {
    let app = app();
    for _ in 0..5 {
        get(&app, "/healthz").await;
    }
    let text = scrape(&app).await;
    let buckets: Vec<(f64, f64)> = samples(&text, "http_request_duration_seconds_bucket")
        .into_iter()
        .filter(|(l, _)| l["route"] == "/healthz")
        .map(|(l, v)| {
            let le = if l["le"] == "+Inf" {
                f64::INFINITY
            } else {
                l["le"].parse().expect("le is a number")
            };
            (le, v)
        })
        .collect();
    let mut sorted = buckets.clone();
    sorted.sort_by(|x, y| x.0.total_cmp(&y.0));
    assert!(sorted.len() > 10, "{sorted:?}");
    assert!(sorted.windows(2).all(|w| w[0].1 <= w[1].1), "{sorted:?}");
    assert_eq!(sorted.last().expect("+Inf bucket"), &(f64::INFINITY, 5.0));
}

/// An analyze of `n` walkers of the default set, labelled only with a
/// group `g` (`a` on even i, `b` on odd) that plants no shift.
async fn analyze(app: &axum::Router, n: usize) -> String {
    let spec = LabelledWalkers {
        attributes: vec![PlantedAttribute::new("g", "a", Vec::new(), "b")],
        ..LabelledWalkers::default()
    };
    let body = analyze_body(&walker_texts(n, &spec));
    let answer = post_json(app, "/v1/analyze", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    answer.json::<Value>()["model_id"]
        .as_str()
        .expect("model_id")
        .to_string()
}

#[tokio::test]
async fn cache_hits_misses_and_evictions_follow_the_requests() {
    let probe = app();
    analyze(&probe, 10).await;
    let list: ModelList = get(&probe, "/v1/models").await.json();
    let one = list.models[0].bytes;
    // Room for one model and a half.
    let app = app_with(Config {
        cache_bytes: one * 3 / 2,
        ..Config::default()
    });
    let first = analyze(&app, 10).await; // miss, stored
    let model_uri = format!("/v1/models/{first}");
    assert_eq!(get(&app, &model_uri).await.status, StatusCode::OK); // hit
    let second = analyze(&app, 11).await; // miss, evicts the first
    assert_ne!(first, second);
    assert_eq!(get(&app, &model_uri).await.status, StatusCode::NOT_FOUND); // miss

    let list: ModelList = get(&app, "/v1/models").await.json();
    let text = scrape(&app).await;
    assert_eq!(scalar(&text, "motionsmith_cache_models"), 1.0);
    assert_eq!(
        scalar(&text, "motionsmith_cache_bytes"),
        list.models[0].bytes as f64
    );
    assert_eq!(scalar(&text, "motionsmith_cache_hits_total"), 1.0);
    assert_eq!(scalar(&text, "motionsmith_cache_misses_total"), 3.0);
    assert_eq!(scalar(&text, "motionsmith_cache_evictions_total"), 1.0);
    assert_eq!(
        scalar(&text, "motionsmith_cache_max_bytes"),
        (one * 3 / 2) as f64
    );
}
