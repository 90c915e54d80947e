//! Shared test helpers: the router without a socket, request builders and a
//! small clip built from domain types (the oracle for what inspect reports).

use axum::Router;
use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode, header};
use http_body_util::BodyExt;
use motionsmith::api::{self, AppState};
use motionsmith::config::Config;
use motionsmith::domain::bvh::{Bvh, Channel, Joint};
use motionsmith::domain::rng::SplitMix64;
use motionsmith::ops::problem::Problem;
use tower::ServiceExt;

pub fn app() -> Router {
    app_with(Config::default())
}

pub fn app_with(config: Config) -> Router {
    api::router(AppState::new(config))
}

/// A finished exchange.
pub struct Answer {
    pub status: StatusCode,
    pub headers: HeaderMap,
    pub body: Vec<u8>,
}

impl Answer {
    pub fn content_type(&self) -> &str {
        self.headers
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
    }

    pub fn text(&self) -> String {
        String::from_utf8(self.body.clone()).expect("answer is UTF-8")
    }

    pub fn json<T: serde::de::DeserializeOwned>(&self) -> T {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "answer is not the expected JSON ({e}): {}",
                String::from_utf8_lossy(&self.body[..self.body.len().min(500)])
            )
        })
    }

    /// The problem document, checking its media type and status field.
    pub fn problem(&self) -> Problem {
        assert_eq!(
            self.content_type(),
            "application/problem+json",
            "status {} body {}",
            self.status,
            String::from_utf8_lossy(&self.body[..self.body.len().min(300)])
        );
        let p: Problem = self.json();
        assert_eq!(p.status, self.status.as_u16());
        assert!(!p.title.is_empty());
        assert!(!p.detail.is_empty());
        p
    }
}

pub async fn send(app: &Router, request: Request<Body>) -> Answer {
    let response = app
        .clone()
        .oneshot(request)
        .await
        .expect("the router never fails");
    let (parts, body) = response.into_parts();
    let body = body
        .collect()
        .await
        .expect("body collects")
        .to_bytes()
        .to_vec();
    Answer {
        status: parts.status,
        headers: parts.headers,
        body,
    }
}

pub async fn get(app: &Router, uri: &str) -> Answer {
    send(app, Request::get(uri).body(Body::empty()).unwrap()).await
}

/// POST with a content type (none when `content_type` is empty).
pub async fn post(app: &Router, uri: &str, content_type: &str, body: impl Into<Body>) -> Answer {
    let mut builder = Request::post(uri);
    if !content_type.is_empty() {
        builder = builder.header(header::CONTENT_TYPE, content_type);
    }
    send(app, builder.body(body.into()).unwrap()).await
}

pub async fn post_raw(app: &Router, uri: &str, bvh: impl Into<Body>) -> Answer {
    post(app, uri, "text/plain", bvh).await
}

pub async fn post_json(app: &Router, uri: &str, value: &serde_json::Value) -> Answer {
    post(
        app,
        uri,
        "application/json",
        serde_json::to_vec(value).unwrap(),
    )
    .await
}

/// A three-joint clip with two End Sites, mixed channel orders and seeded
/// random values (degrees), built from domain types.
pub fn small_clip(frames: usize, seed: u64) -> Bvh {
    let joints = vec![
        Joint {
            name: "Hips".into(),
            parent: None,
            offset: [0.0, 90.5, -1.25],
            channels: Channel::POSITION_THEN_ZXY_ROTATION.to_vec(),
            end_site: None,
        },
        Joint {
            name: "Left Thigh".into(),
            parent: Some(0),
            offset: [8.0, -2.0, 0.1],
            channels: vec![
                Channel::Y_ROTATION,
                Channel::X_ROTATION,
                Channel::Z_ROTATION,
            ],
            end_site: Some([0.0, -40.0, 0.0]),
        },
        Joint {
            name: "Chest".into(),
            parent: Some(0),
            offset: [0.0, 12.0, 0.0],
            channels: vec![
                Channel::X_ROTATION,
                Channel::Z_ROTATION,
                Channel::Y_ROTATION,
            ],
            end_site: Some([0.0, 20.0, 0.0]),
        },
    ];
    let mut rng = SplitMix64::new(seed);
    let values = (0..frames * 12)
        .map(|_| rng.uniform(-179.0, 179.0))
        .collect();
    Bvh {
        joints,
        frame_time: 1.0 / 30.0,
        frames,
        values,
    }
}

/// 1-based line and column (in characters) of the first `needle` in `text`.
pub fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` is in the text"));
    position_at(text, at)
}

/// 1-based line and column of byte offset `at`.
pub fn position_at(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |p| p + 1);
    (line, before[line_start..].chars().count() + 1)
}
