use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use motionsmith::config::Config;
use motionsmith::domain::bvh;
use serde_json::json;

use crate::helpers::{app, app_with, get, post_json, post_raw, send, small_clip};

fn config_with(f: impl FnOnce(&mut Config)) -> Config {
    let mut config = Config::default();
    f(&mut config);
    config
}

#[tokio::test]
async fn a_body_over_the_limit_is_a_413_problem_with_or_without_content_length() {
    let app = app_with(config_with(|c| c.body_limit = 1024));
    let text = bvh::write(&small_clip(40, 1));
    assert!(text.len() > 1024);

    // Declared length: refused before the body is read.
    let declared = Request::post("/v1/inspect")
        .header(header::CONTENT_TYPE, "text/plain")
        .header(header::CONTENT_LENGTH, text.len())
        .body(Body::from(text.clone()))
        .unwrap();
    let answer = send(&app, declared).await;
    assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE);
    assert_eq!(answer.problem().type_, "/problems/body-too-large");

    // No declared length: refused while reading.
    let answer = post_raw(&app, "/v1/inspect", text.clone()).await;
    assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE);
    assert!(answer.problem().detail.contains("1024"));

    let answer = post_json(&app, "/v1/inspect", &json!({ "bvh": text })).await;
    assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE);

    // A body under the limit still passes.
    let small = bvh::write(&small_clip(1, 1));
    assert!(small.len() < 1024);
    assert_eq!(
        post_raw(&app, "/v1/inspect", small).await.status,
        StatusCode::OK
    );
}

#[tokio::test]
async fn more_frames_than_configured_is_a_413_with_position() {
    let app = app_with(config_with(|c| c.max_frames = 10));
    assert_eq!(
        post_raw(&app, "/v1/inspect", bvh::write(&small_clip(10, 2)))
            .await
            .status,
        StatusCode::OK
    );
    let answer = post_raw(&app, "/v1/inspect", bvh::write(&small_clip(11, 2))).await;
    assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE);
    let p = answer.problem();
    assert_eq!(p.type_, "/problems/bvh/too-many-frames");
    assert!(p.line.is_some() && p.column.is_some());
}

#[tokio::test]
async fn more_joints_than_configured_is_a_413_with_position() {
    let app = app_with(config_with(|c| c.max_joints = 2));
    let answer = post_raw(&app, "/v1/inspect", bvh::write(&small_clip(1, 3))).await;
    assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE);
    let p = answer.problem();
    assert_eq!(p.type_, "/problems/bvh/too-many-joints");
    // The third joint, `Chest`, is the one over the limit.
    let text = bvh::write(&small_clip(1, 3));
    let chest_line = text.lines().position(|l| l.contains("Chest")).unwrap() + 1;
    assert_eq!(p.line, Some(chest_line));
}

#[tokio::test]
async fn nesting_deeper_than_configured_is_a_413() {
    let app = app_with(config_with(|c| c.max_depth = 1));
    let answer = post_raw(&app, "/v1/inspect", bvh::write(&small_clip(1, 4))).await;
    assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE);
    assert_eq!(answer.problem().type_, "/problems/bvh/too-deep");
}

#[tokio::test]
async fn with_a_token_set_v1_needs_it_and_health_stays_open() {
    let app = app_with(config_with(|c| c.api_token = Some("s3cret".into())));
    let text = bvh::write(&small_clip(2, 5));
    let with = |auth: Option<&str>| {
        let mut builder = Request::post("/v1/inspect").header(header::CONTENT_TYPE, "text/plain");
        if let Some(auth) = auth {
            builder = builder.header(header::AUTHORIZATION, auth);
        }
        builder.body(Body::from(text.clone())).unwrap()
    };
    for auth in [
        None,
        Some("Bearer wrong"),
        Some("Bearer s3cre"),
        Some("Basic s3cret"),
    ] {
        let answer = send(&app, with(auth)).await;
        assert_eq!(answer.status, StatusCode::UNAUTHORIZED, "{auth:?}");
        answer.problem();
        assert_eq!(answer.headers[header::WWW_AUTHENTICATE], "Bearer");
    }
    assert_eq!(
        send(&app, with(Some("Bearer s3cret"))).await.status,
        StatusCode::OK
    );
    assert_eq!(
        send(&app, with(Some("bearer s3cret"))).await.status,
        StatusCode::OK
    );
    assert_eq!(get(&app, "/healthz").await.status, StatusCode::OK);
    assert_eq!(get(&app, "/openapi.json").await.status, StatusCode::OK);
}

#[tokio::test]
async fn no_cors_headers_unless_origins_are_configured() {
    let request = |app: &axum::Router| {
        let app = app.clone();
        async move {
            send(
                &app,
                Request::get("/healthz")
                    .header(header::ORIGIN, "http://ui.test")
                    .body(Body::empty())
                    .unwrap(),
            )
            .await
        }
    };
    let closed = request(&app()).await;
    assert!(
        !closed
            .headers
            .contains_key(header::ACCESS_CONTROL_ALLOW_ORIGIN)
    );

    let open = app_with(config_with(|c| {
        c.cors_origins = vec!["http://ui.test".into()]
    }));
    let answer = request(&open).await;
    assert_eq!(
        answer.headers[header::ACCESS_CONTROL_ALLOW_ORIGIN],
        "http://ui.test"
    );
}

fn analyze_six_walkers() -> serde_json::Value {
    let motions: Vec<serde_json::Value> = (0..6)
        .map(|i| {
            let params = motionsmith::domain::synth::WalkerParams {
                frames: 130,
                period_frames: 30.0 + i as f64,
                seed: 70 + i,
                ..Default::default()
            };
            let clip = motionsmith::domain::synth::walker(&params).expect("walker");
            json!({ "name": format!("w{i}.bvh"), "bvh": bvh::write(&clip) })
        })
        .collect();
    json!({ "motions": motions })
}

#[tokio::test]
async fn training_over_the_cpu_budget_is_stopped_with_a_503_problem() {
    // Training six walkers takes tens of milliseconds; a millisecond budget
    // runs out at one of the checks between clips and stages.
    let tight = app_with(config_with(|c| c.cpu_budget_secs = 0.001));
    let answer = post_json(&tight, "/v1/analyze", &analyze_six_walkers()).await;
    assert_eq!(
        answer.status,
        StatusCode::SERVICE_UNAVAILABLE,
        "{}",
        answer.text()
    );
    assert_eq!(answer.headers[header::RETRY_AFTER], "1");
    let p = answer.problem();
    assert_eq!(p.type_, "/problems/cpu-budget");
    assert!(p.detail.contains("0.001 s"), "{}", p.detail);

    let roomy = app_with(config_with(|c| c.cpu_budget_secs = 120.0));
    let answer = post_json(&roomy, "/v1/analyze", &analyze_six_walkers()).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
}
