//! Server time of the operation endpoints for one typical clip: the whole
//! handler path through the router (body parsing, BVH parse, domain work,
//! BVH write, JSON), without a socket. `cargo bench --bench endpoints`
//!
//! The typical clip is a 300-frame (10 s at 30 fps) synthetic walk with the
//! real walks' skeleton; the gait model is trained from 12 walkers of the
//! default labelled set (gender and age planted), 200 frames each.

#[allow(dead_code)]
#[path = "../tests/common/walkers.rs"]
mod walkers;

use axum::Router;
use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use criterion::{Criterion, criterion_group, criterion_main};
use http_body_util::BodyExt;
use motionsmith::api::{self, AppState};
use motionsmith::config::Config;
use motionsmith::domain::bvh;
use motionsmith::domain::synth::{self, LabelledWalkers, WalkerParams};
use serde_json::{Value, json};
use tower::ServiceExt;

use walkers::{analyze_body, walker_texts};

fn walk(frames: usize, seed: u64) -> String {
    let params = WalkerParams {
        frames,
        lead_in_frames: 20,
        noise_deg: 0.3,
        seed,
        ..WalkerParams::default()
    };
    bvh::write(&synth::walker(&params).expect("walker parameters are valid"))
}

fn request(path: &str, content_type: &str, body: String) -> Request<Body> {
    Request::post(path)
        .header(header::CONTENT_TYPE, content_type)
        .body(Body::from(body))
        .expect("request")
}

async fn send(app: &Router, req: Request<Body>) -> (StatusCode, Vec<u8>) {
    let response = app.clone().oneshot(req).await.expect("infallible");
    let status = response.status();
    let body = response
        .into_body()
        .collect()
        .await
        .expect("body")
        .to_bytes();
    (status, body.to_vec())
}

fn endpoints(c: &mut Criterion) {
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let app = api::router(AppState::new(Config::default()));
    let clip = walk(300, 1);
    let second = walk(300, 2);

    let mut labelled = LabelledWalkers::default();
    labelled.base.frames = 200;
    labelled.base.lead_in_frames = 20;
    labelled.base.noise_deg = 0.3;
    let analyze = analyze_body(&walker_texts(12, &labelled)).to_string();
    let (status, body) = runtime.block_on(send(
        &app,
        request("/v1/analyze", "application/json", analyze.clone()),
    ));
    assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&body));
    let model: Value = serde_json::from_slice(&body).expect("analyze JSON");
    let model_id = model["model_id"].as_str().expect("model_id").to_string();

    let raw = "text/plain";
    let cases: Vec<(&str, String, &str, String)> = vec![
        ("inspect", "/v1/inspect".into(), raw, clip.clone()),
        (
            "extract-cycle",
            "/v1/extract-cycle".into(),
            raw,
            clip.clone(),
        ),
        (
            "loop (extract_cycle, 3 cycles)",
            "/v1/loop?extract_cycle=true&cycles=3".into(),
            raw,
            clip.clone(),
        ),
        (
            "loop (extract_cycle, 3 cycles, without foot lock)",
            "/v1/loop?extract_cycle=true&cycles=3&foot_lock=false&contacts=false".into(),
            raw,
            clip.clone(),
        ),
        (
            "connect",
            "/v1/connect".into(),
            "application/json",
            json!({"first": clip, "second": second}).to_string(),
        ),
        (
            "connect (without foot lock)",
            "/v1/connect".into(),
            "application/json",
            json!({"first": clip, "second": second, "foot_lock": false, "contacts": false})
                .to_string(),
        ),
        ("evaluate", "/v1/evaluate".into(), raw, clip.clone()),
        (
            "emphasize (+2 female, 2 cycles)",
            "/v1/emphasize".into(),
            "application/json",
            json!({"model_id": model_id, "bvh": clip, "cycles": 2,
                   "features": [{"attribute": "gender", "toward": "female", "amount": 2}]})
            .to_string(),
        ),
        (
            "score",
            "/v1/score".into(),
            "application/json",
            json!({"model_id": model_id, "bvh": clip}).to_string(),
        ),
    ];

    let mut group = c.benchmark_group("endpoint/300-frame-walk");
    group.sample_size(20);
    for (name, path, content_type, body) in &cases {
        let (status, answer) =
            runtime.block_on(send(&app, request(path, content_type, body.clone())));
        assert_eq!(
            status,
            StatusCode::OK,
            "{name}: {}",
            String::from_utf8_lossy(&answer)
        );
        group.bench_function(*name, |b| {
            b.iter(|| runtime.block_on(send(&app, request(path, content_type, body.clone()))))
        });
    }
    group.finish();

    let mut group = c.benchmark_group("endpoint/training");
    group.sample_size(10);
    group.bench_function("analyze 12 walkers (fresh router, no cache hit)", |b| {
        b.iter(|| {
            let fresh = api::router(AppState::new(Config::default()));
            runtime.block_on(send(
                &fresh,
                request("/v1/analyze", "application/json", analyze.clone()),
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, endpoints);
criterion_main!(benches);
