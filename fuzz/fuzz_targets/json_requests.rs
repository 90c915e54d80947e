//! Any JSON-typed body sent to any POST operation of the service: the answer
//! is never a 5xx other than 503 (a request over its time budget is shed as
//! 503 by design; anything else means a handler failed). The first byte picks the operation (from the OpenAPI
//! document, so new endpoints are fuzzed without editing this file).
#![no_main]

use std::sync::OnceLock;

use axum::body::Body;
use axum::http::{Request, header};
use libfuzzer_sys::fuzz_target;
use motionsmith::api::{self, AppState};
use motionsmith::config::Config;
use tower::ServiceExt;

struct Harness {
    runtime: tokio::runtime::Runtime,
    router: axum::Router,
    paths: Vec<String>,
}

fn harness() -> &'static Harness {
    static HARNESS: OnceLock<Harness> = OnceLock::new();
    HARNESS.get_or_init(|| {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime");
        let mut config = Config::default();
        config.body_limit = 1 << 20;
        let router = api::router(AppState::new(config));
        let doc = api::openapi();
        let mut paths: Vec<String> = doc
            .paths
            .paths
            .iter()
            .filter(|(_, item)| item.post.is_some())
            .map(|(path, _)| path.clone())
            .filter(|p| !p.contains('{'))
            .collect();
        paths.sort();
        Harness {
            runtime,
            router,
            paths,
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let h = harness();
    let Some((&pick, body)) = data.split_first() else {
        return;
    };
    if h.paths.is_empty() {
        return;
    }
    let path = &h.paths[pick as usize % h.paths.len()];
    let request = Request::post(path.as_str())
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body.to_vec()))
        .expect("request");
    let status = h
        .runtime
        .block_on(h.router.clone().oneshot(request))
        .expect("infallible")
        .status();
    assert!(
        !status.is_server_error() || status.as_u16() == 503,
        "{path} answered {status}"
    );
});
