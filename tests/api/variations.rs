//! `POST /v1/variations` on a model of synthetic labelled walkers: the
//! walks, determinism, the conditioning, and the limits (422s).

use axum::http::StatusCode;
use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::domain::synth::LabelledWalkers;
use motionsmith::ops::analyze::AnalyzeResponse;
use motionsmith::ops::variations::VariationsResponse;
use serde_json::{Value, json};

use crate::common::walkers::{analyze_body, walker_texts};
use crate::helpers::{app, post_json};

async fn model_id(app: &axum::Router) -> String {
    let body = analyze_body(&walker_texts(16, &LabelledWalkers::default()));
    let answer = post_json(app, "/v1/analyze", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    answer.json::<AnalyzeResponse>().model_id
}

fn request(id: &str, extra: Value) -> Value {
    let mut body = json!({"model_id": id, "count": 4, "seed": 9, "cycles": 2});
    for (k, v) in extra.as_object().expect("object") {
        body[k] = v.clone();
    }
    body
}

#[tokio::test]
async fn variations_answers_count_walks_of_whole_cycles_deterministically() {
    let app = app();
    let id = model_id(&app).await;
    let first = post_json(&app, "/v1/variations", &request(&id, json!({}))).await;
    assert_eq!(first.status, StatusCode::OK, "{}", first.text());
    assert_eq!(first.content_type(), "application/json");
    let again = post_json(&app, "/v1/variations", &request(&id, json!({}))).await;
    assert_eq!(first.body, again.body, "same seed, same bytes");
    let answer: VariationsResponse = first.json();
    assert_eq!(answer.variations.len(), 4);
    for (i, v) in answer.variations.iter().enumerate() {
        let clip = bvh::parse(&v.bvh, &BvhLimits::default()).expect("parses");
        assert_eq!(v.report.index, i);
        assert_eq!(v.report.cycles, 2);
        assert_eq!(clip.frames, 2 * v.report.cycle_frames, "whole cycles");
        assert!(v.report.phase_offset_frames < v.report.cycle_frames);
        let ground = v.report.ground.as_ref().expect("ground");
        assert!(ground.foot_lock.is_some(), "foot-locked by default");
    }
    let other = post_json(&app, "/v1/variations", &request(&id, json!({"seed": 10}))).await;
    let other: VariationsResponse = other.json();
    for (a, b) in answer.variations.iter().zip(&other.variations) {
        assert_ne!(a.bvh, b.bvh);
    }
    // Conditioned with no spread: every walker at the amount, as drawn.
    let female = json!({"features": [{"attribute": "gender", "toward": "female", "amount": 2}]});
    let conditioned = post_json(&app, "/v1/variations", &request(&id, female)).await;
    assert_eq!(conditioned.status, StatusCode::OK, "{}", conditioned.text());
    let conditioned: VariationsResponse = conditioned.json();
    for v in &conditioned.variations {
        let g = &v.report.features["gender"];
        let toward_female = if g.toward == "female" {
            g.value
        } else {
            -g.value
        };
        assert!((toward_female - 2.0).abs() < 1e-9, "{toward_female}");
    }
    let fast = json!({"speed": {"toward": "fast", "amount": 1.5}});
    let fast = post_json(&app, "/v1/variations", &request(&id, fast)).await;
    assert_eq!(fast.status, StatusCode::OK, "{}", fast.text());
    let fast: VariationsResponse = fast.json();
    // At 1.5 deviations fast, up to the rounding to whole frames.
    for v in &fast.variations {
        let value = v.report.speed.value;
        assert!((value + 1.5).abs() < 0.1, "{value}");
        assert_eq!(
            v.report.cycle_frames,
            fast.variations[0].report.cycle_frames
        );
    }
}

#[tokio::test]
async fn variations_refuses_what_it_cannot_answer_with_a_422() {
    let app = app();
    let id = model_id(&app).await;
    let cases = [
        (json!({"format": "bvh"}), "format"),
        (json!({"format": "glb"}), "format"),
        (json!({"count": 0}), "count"),
        (json!({"count": 101}), "count"),
        (json!({"cycles": 0}), "cycles"),
        (json!({"cycles": 21}), "cycles"),
        (json!({"unit_scale": -1}), "unit_scale"),
        (
            json!({"features": [{"attribute": "height", "toward": "tall", "amount": 1}]}),
            "",
        ),
        (
            json!({"features": [{"attribute": "gender", "toward": "female", "amount": 1, "spread": -1}]}),
            "",
        ),
        (
            json!({"features": [
                {"attribute": "gender", "toward": "female", "amount": 1},
                {"attribute": "gender", "toward": "male", "amount": 1}
            ]}),
            "",
        ),
    ];
    for (extra, field) in cases {
        let answer = post_json(&app, "/v1/variations", &request(&id, extra.clone())).await;
        assert_eq!(
            answer.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{extra}: {}",
            answer.text()
        );
        let problem = answer.problem();
        if !field.is_empty() {
            assert!(
                problem.detail.contains(field) || problem.type_.contains(field),
                "{extra}: {problem:?}"
            );
        }
    }
    let query = post_json(&app, "/v1/variations?format=gltf", &request(&id, json!({}))).await;
    assert_eq!(query.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(query.problem().type_, "/problems/variations/format");
}
