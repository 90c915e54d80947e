use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use motionsmith::config::Config;
use motionsmith::domain::bvh;
use motionsmith::ops::problem::Problem;
use serde_json::json;

use crate::common::walkers::{self, analyze_body, walker_texts};
use crate::helpers::{Answer, app, app_with, get, post_json, post_raw, send, small_clip};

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
    let app = app_with(config_with(|c| c.parser.max_frames = 10));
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
    let app = app_with(config_with(|c| c.parser.max_joints = 2));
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
    let app = app_with(config_with(|c| c.parser.max_depth = 1));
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

/// A router whose requests may use `secs` seconds of CPU.
fn with_cpu_budget(secs: f64) -> axum::Router {
    app_with(config_with(|c| c.cpu_budget_secs = secs))
}

/// The problem of `answer`, checked to be the 503 of a spent CPU budget.
fn cpu_budget_problem(answer: &Answer, what: &str) -> Problem {
    assert_eq!(
        answer.status,
        StatusCode::SERVICE_UNAVAILABLE,
        "{what}: {}",
        answer.text()
    );
    let p = answer.problem();
    assert_eq!(p.type_, "/problems/cpu-budget");
    p
}

/// An analyze of six unlabelled 130-frame walkers.
fn analyze_six_walkers() -> serde_json::Value {
    analyze_body(&walker_texts(6, &walkers::unlabelled(130, 70)))
}

#[tokio::test]
async fn training_over_the_cpu_budget_is_stopped_with_a_503_problem() {
    // Training six walkers takes tens of milliseconds; a millisecond budget
    // runs out at one of the checks between clips and stages.
    let tight = with_cpu_budget(0.001);
    let answer = post_json(&tight, "/v1/analyze", &analyze_six_walkers()).await;
    let p = cpu_budget_problem(&answer, "/v1/analyze");
    assert_eq!(answer.headers[header::RETRY_AFTER], "1");
    assert!(p.detail.contains("0.001 s"), "{}", p.detail);

    let roomy = with_cpu_budget(120.0);
    let answer = post_json(&roomy, "/v1/analyze", &analyze_six_walkers()).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
}

#[tokio::test]
async fn one_clip_endpoints_have_a_smaller_body_limit_than_analyze() {
    let app = app_with(config_with(|c| c.clip_body_limit = 2048));
    let text = bvh::write(&small_clip(80, 3));
    assert!(text.len() > 2048);
    for path in ["/v1/inspect", "/v1/extract-cycle", "/v1/loop"] {
        // Undeclared length: refused while reading.
        let answer = post_raw(&app, path, text.clone()).await;
        assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE, "{path}");
        let p = answer.problem();
        assert_eq!(p.type_, "/problems/body-too-large");
        assert!(p.detail.contains("2048 bytes"), "{path}: {}", p.detail);
        // Declared length: refused before reading.
        let json_body = json!({ "bvh": text }).to_string();
        let declared = Request::post(path)
            .header(header::CONTENT_TYPE, "application/json")
            .header(header::CONTENT_LENGTH, json_body.len())
            .body(Body::from(json_body))
            .unwrap();
        let answer = send(&app, declared).await;
        assert_eq!(answer.status, StatusCode::PAYLOAD_TOO_LARGE, "{path}");
        assert!(answer.problem().detail.contains("2048 bytes"));
    }
    // Many clips in one analyze: far over 2048 bytes, under its own limit.
    let body = analyze_six_walkers();
    assert!(body.to_string().len() > 100 * 2048);
    let answer = post_json(&app, "/v1/analyze", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
}

/// Trains on `app` from [`analyze_six_walkers`]: the model id and the
/// exported model.
async fn train_and_export(app: &axum::Router) -> (String, serde_json::Value) {
    let trained = post_json(app, "/v1/analyze", &analyze_six_walkers()).await;
    assert_eq!(trained.status, StatusCode::OK, "{}", trained.text());
    let id = trained.json::<serde_json::Value>()["model_id"]
        .as_str()
        .expect("model_id")
        .to_string();
    let exported = get(app, &format!("/v1/models/{id}/export")).await;
    assert_eq!(exported.status, StatusCode::OK);
    (id, exported.json())
}

#[tokio::test]
async fn an_inline_model_over_the_cap_is_a_413_and_the_cached_one_still_works() {
    let app = app_with(config_with(|c| c.max_model_bytes = 10_000));
    let (id, model) = train_and_export(&app).await;
    let clip = analyze_six_walkers()["motions"][0]["bvh"].clone();

    for path in ["/v1/score", "/v1/emphasize"] {
        let inline = post_json(&app, path, &json!({ "model": model, "bvh": clip })).await;
        assert_eq!(inline.status, StatusCode::PAYLOAD_TOO_LARGE, "{path}");
        let p = inline.problem();
        assert_eq!(p.type_, "/problems/models/too-large");
        assert!(p.detail.starts_with("model: "), "{}", p.detail);
        assert!(p.detail.contains("10000"), "{}", p.detail);
    }
    let by_id = post_json(&app, "/v1/score", &json!({ "model_id": id, "bvh": clip })).await;
    assert_eq!(by_id.status, StatusCode::OK, "{}", by_id.text());
    // Under the default cap the same inline model is taken.
    let inline = post_json(
        &app_with(Config::default()),
        "/v1/score",
        &json!({ "model": model, "bvh": clip }),
    )
    .await;
    assert_eq!(inline.status, StatusCode::OK, "{}", inline.text());
}

/// A 3000-frame walk as BVH text: its cycle search takes far more than a
/// millisecond and asks the budget once per start frame.
fn long_walk_bvh() -> String {
    let params = motionsmith::domain::synth::WalkerParams {
        frames: 3000,
        ..Default::default()
    };
    bvh::write(&motionsmith::domain::synth::walker(&params).expect("walker"))
}

#[tokio::test]
async fn cycle_extraction_over_the_cpu_budget_is_stopped_with_a_503_problem() {
    let text = long_walk_bvh();
    let tight = with_cpu_budget(0.001);
    for path in ["/v1/extract-cycle", "/v1/loop?extract_cycle=true"] {
        let answer = post_raw(&tight, path, text.clone()).await;
        cpu_budget_problem(&answer, path);
    }
    let roomy = with_cpu_budget(120.0);
    for path in ["/v1/extract-cycle", "/v1/loop?extract_cycle=true"] {
        let answer = post_raw(&roomy, path, text.clone()).await;
        assert_eq!(answer.status, StatusCode::OK, "{path}: {}", answer.text());
    }
}

#[tokio::test]
async fn emphasize_and_score_of_a_long_clip_over_the_cpu_budget_are_stopped_with_a_503() {
    // The model is trained where there is time and travels inline.
    let roomy = with_cpu_budget(120.0);
    let (_, model) = train_and_export(&roomy).await;
    let long = long_walk_bvh();
    let tight = with_cpu_budget(0.001);
    for path in ["/v1/score", "/v1/emphasize"] {
        let body = json!({ "model": model, "bvh": long });
        let answer = post_json(&tight, path, &body).await;
        cpu_budget_problem(&answer, path);
        let answer = post_json(&roomy, path, &body).await;
        assert_eq!(answer.status, StatusCode::OK, "{path}: {}", answer.text());
    }
}
