//! The service's router in the benchmark's process: JSON requests sent
//! without a socket, so a figure is server time.

use axum::body::{Body, Bytes};
use axum::http::Request;
use motionsmith::api::{self, AppState};
use motionsmith::config::Config;
use tower::ServiceExt;

/// The router with the default configuration and a runtime to drive it.
pub struct Client {
    app: axum::Router,
    rt: tokio::runtime::Runtime,
}

impl Client {
    pub fn new() -> Client {
        Client {
            app: api::router(AppState::new(Config::default())),
            rt: tokio::runtime::Runtime::new().expect("runtime"),
        }
    }

    /// POSTs `body` as JSON to `uri` and returns the answer's body; a
    /// failure status panics.
    pub fn post(&self, uri: &str, body: &serde_json::Value) -> Bytes {
        let req = Request::post(uri)
            .header("content-type", "application/json")
            .body(Body::from(serde_json::to_vec(body).expect("json")))
            .expect("request");
        let resp = self
            .rt
            .block_on(self.app.clone().oneshot(req))
            .expect("router");
        assert!(resp.status().is_success(), "{}", resp.status());
        self.rt
            .block_on(axum::body::to_bytes(resp.into_body(), usize::MAX))
            .expect("body")
    }

    /// Trains a model of `walks` through `POST /v1/analyze` (then cached
    /// in this router) and returns its id.
    pub fn analyze(&self, walks: &[super::data::LabelledWalk]) -> String {
        let motions: Vec<serde_json::Value> = walks
            .iter()
            .map(|w| serde_json::json!({"name": w.name, "bvh": w.text, "labels": w.labels}))
            .collect();
        let answer = self.post("/v1/analyze", &serde_json::json!({"motions": motions}));
        let analysis: serde_json::Value = serde_json::from_slice(&answer).expect("analysis");
        analysis["model_id"].as_str().expect("id").to_string()
    }
}
