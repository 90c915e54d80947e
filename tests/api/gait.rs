//! Gait-model endpoints: analyze (JSON and multipart), the model cache,
//! export/import, emphasize and score, preloading. Clips come from the
//! synthetic walker with planted gender and age shifts.

use axum::body::Body;
use axum::http::{Request, StatusCode};
use motionsmith::config::Config;
use std::sync::OnceLock;

use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::domain::synth::LabelledWalkers;
use motionsmith::ops::analyze::AnalyzeResponse;
use motionsmith::ops::answer::ClipResponse;
use motionsmith::ops::gait::{EmphasizeReport, ScoreResponse};
use motionsmith::ops::models::{ImportResponse, ModelList};
use serde_json::{Value, json};

use crate::common::walkers::walker_texts;
use crate::helpers::{app, app_with, get, post, post_json, send};

/// The first walkers of the default labelled set: female on even i (arms
/// out), old on i % 4 < 2 (spine lean, knee bend), each with its own
/// period, amplitude and head turn. BVH text and labels.
fn walkers() -> &'static [(String, Value)] {
    static SET: OnceLock<Vec<(String, Value)>> = OnceLock::new();
    SET.get_or_init(|| walker_texts(42, &LabelledWalkers::default()))
}

fn walker(i: usize) -> String {
    walkers()[i].0.clone()
}

fn labels(i: usize) -> &'static Value {
    &walkers()[i].1
}

fn analyze_body(n: usize) -> Value {
    crate::common::walkers::analyze_body(&walkers()[..n])
}

async fn analyze(app: &axum::Router, n: usize) -> AnalyzeResponse {
    let answer = post_json(app, "/v1/analyze", &analyze_body(n)).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    answer.json()
}

fn female_plus_three(model: Value) -> Value {
    let mut body = json!({
        "bvh": walker(41),
        "features": [{"attribute": "gender", "toward": "female", "amount": 3}],
        "cycles": 2,
    });
    let obj = body.as_object_mut().expect("object");
    match model {
        Value::String(id) => obj.insert("model_id".into(), Value::String(id)),
        other => obj.insert("model".into(), other),
    };
    body
}

#[tokio::test]
async fn analyze_names_the_planted_features_and_the_same_request_gives_the_same_id() {
    let app = app();
    let first = analyze(&app, 16).await;
    assert_eq!(first.model_id.len(), 64);
    assert_eq!(first.motions, 16);
    for attribute in ["gender", "age"] {
        let f = &first.features[attribute];
        assert!(
            f.axis_auc.expect("cross-validated") >= 0.95,
            "{attribute}: {:?}",
            f.axis_auc
        );
        assert_eq!(f.groups.values().sum::<usize>(), 16);
    }
    assert_eq!(first.scores.len(), 16);
    assert_eq!(first.components[0].index, 1);
    assert!(!first.components[0].top_channels.is_empty());
    let again = analyze(&app, 16).await;
    assert_eq!(again.model_id, first.model_id);
    // Another server computes the same id from the same request.
    assert_eq!(
        analyze(&crate::helpers::app(), 16).await.model_id,
        first.model_id
    );
}

// Found by schemathesis (negative_data_rejection): the query options were
// read for multipart requests only, so a JSON request with
// `?cycle=<garbage>` trained a model as if the query were absent.
#[tokio::test]
async fn analyze_applies_and_validates_query_options_on_json_requests_too() {
    let app = app();
    // Six clips: five components by default, so 3 and 2 are both visible.
    let body = analyze_body(6);
    for bad in [
        "cycle=sideways",
        "representation=quaternion",
        "components=0",
    ] {
        let answer = post_json(&app, &format!("/v1/analyze?{bad}"), &body).await;
        assert!(
            answer.status == StatusCode::BAD_REQUEST
                || answer.status == StatusCode::UNPROCESSABLE_ENTITY,
            "{bad}: {} {}",
            answer.status,
            answer.text()
        );
        answer.problem();
    }
    // A good query option is used: 3 components instead of the default.
    let answer = post_json(&app, "/v1/analyze?components=3", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let from_query: AnalyzeResponse = answer.json();
    assert_eq!(from_query.components.len(), 3);
    // A field of the body wins over the query.
    let mut with_field = body.clone();
    with_field["components"] = json!(2);
    let answer = post_json(&app, "/v1/analyze?components=3", &with_field).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let from_body: AnalyzeResponse = answer.json();
    assert_eq!(from_body.components.len(), 2);
}

#[tokio::test]
async fn analyze_takes_multipart_files_with_a_labels_csv() {
    let boundary = "gait-boundary";
    let mut body = String::new();
    let mut csv = String::from("file,gender,age\n");
    for i in 0..12 {
        body.push_str(&format!(
            "--{boundary}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"w{i}.bvh\"\r\n\
             Content-Type: text/plain\r\n\r\n{}\r\n",
            walker(i)
        ));
        let l = labels(i);
        csv.push_str(&format!(
            "walk/w{i}.bvh,{},{}\n",
            l["gender"].as_str().unwrap_or(""),
            l["age"].as_str().unwrap_or("")
        ));
    }
    body.push_str(&format!(
        "--{boundary}\r\nContent-Disposition: form-data; name=\"labels\"; filename=\"labels.csv\"\r\n\r\n{csv}\r\n--{boundary}--\r\n"
    ));
    let answer = post(
        &app(),
        "/v1/analyze?components=8",
        &format!("multipart/form-data; boundary={boundary}"),
        body,
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let analysis: AnalyzeResponse = answer.json();
    assert_eq!(analysis.motions, 12);
    assert!(analysis.explained_variance_ratio.len() <= 8);
    assert_eq!(analysis.features["gender"].groups["female"], 6);
    assert!(analysis.features.contains_key("age"));
}

#[tokio::test]
async fn models_are_listed_summarised_deleted_and_unknown_ids_get_404() {
    let app = app();
    let id = analyze(&app, 12).await.model_id;
    let list: ModelList = get(&app, "/v1/models").await.json();
    assert_eq!(list.models.len(), 1);
    assert_eq!(list.models[0].model_id, id);
    assert!(list.bytes > 0 && list.bytes <= list.max_bytes);
    let summary = get(&app, &format!("/v1/models/{id}")).await;
    assert_eq!(summary.status, StatusCode::OK);
    assert_eq!(summary.json::<AnalyzeResponse>().model_id, id);
    let missing = get(&app, "/v1/models/0000").await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND);
    missing.problem();
    let delete = |uri: String| Request::delete(uri).body(Body::empty()).expect("request");
    assert_eq!(
        send(&app, delete(format!("/v1/models/{id}"))).await.status,
        StatusCode::NO_CONTENT
    );
    assert_eq!(
        send(&app, delete(format!("/v1/models/{id}"))).await.status,
        StatusCode::NOT_FOUND
    );
    let emphasize = post_json(&app, "/v1/emphasize", &female_plus_three(Value::String(id))).await;
    assert_eq!(emphasize.status, StatusCode::NOT_FOUND);
    emphasize.problem();
}

#[tokio::test]
async fn export_then_import_on_a_fresh_server_gives_byte_identical_emphasis() {
    let a = app();
    let id = analyze(&a, 12).await.model_id;
    let exported = get(&a, &format!("/v1/models/{id}/export")).await;
    assert_eq!(exported.status, StatusCode::OK);
    let b = app();
    let imported = post(
        &b,
        "/v1/models/import",
        "application/json",
        exported.body.clone(),
    )
    .await;
    assert_eq!(imported.status, StatusCode::OK, "{}", imported.text());
    let new_id = imported.json::<ImportResponse>().model_id;
    let on_a = post_json(&a, "/v1/emphasize", &female_plus_three(Value::String(id))).await;
    let on_b = post_json(
        &b,
        "/v1/emphasize",
        &female_plus_three(Value::String(new_id)),
    )
    .await;
    assert_eq!(on_a.status, StatusCode::OK, "{}", on_a.text());
    assert_eq!(on_a.body, on_b.body);
    // The inline model gives the same clip on a server that has no cache entry.
    let model: Value = serde_json::from_slice(&exported.body).expect("model JSON");
    let inline = post_json(&app(), "/v1/emphasize", &female_plus_three(model)).await;
    let x: ClipResponse<EmphasizeReport> = on_a.json();
    let y: ClipResponse<EmphasizeReport> = inline.json();
    assert_eq!(x.bvh, y.bvh);
    let bad = post(
        &b,
        "/v1/models/import",
        "application/json",
        "{\"format\": 1}",
    )
    .await;
    assert_eq!(bad.status, StatusCode::UNPROCESSABLE_ENTITY);
    bad.problem();
}

#[tokio::test]
async fn an_emphasised_clip_scores_three_deviations_further_toward_female() {
    let app = app();
    let id = analyze(&app, 16).await.model_id;
    let mut body = female_plus_three(Value::String(id.clone()));
    body["cycles"] = json!(1);
    let answer = post_json(&app, "/v1/emphasize", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let out: ClipResponse<EmphasizeReport> = answer.json();
    let toward_female = |v: &motionsmith::ops::gait::FeatureValue| {
        if v.toward == "female" {
            v.value
        } else {
            -v.value
        }
    };
    let before = toward_female(&out.report.features_before["gender"]);
    let after = toward_female(&out.report.features_after["gender"]);
    assert!(
        (after - before - 3.0).abs() < 1e-6,
        "model-space move {}",
        after - before
    );
    let clip = bvh::parse(&out.bvh, &BvhLimits::default()).expect("parses");
    assert_eq!(clip.joints.len(), 22);
    let scored = post_json(
        &app,
        "/v1/score",
        &json!({"model_id": id, "bvh": out.bvh, "cycle": "whole"}),
    )
    .await;
    assert_eq!(scored.status, StatusCode::OK, "{}", scored.text());
    let s: ScoreResponse = scored.json();
    let moved = toward_female(&s.features["gender"]) - before;
    assert!((moved - 3.0).abs() < 0.5, "re-scored move {moved}");
    // BVH alone on request.
    let text = post_json(&app, "/v1/emphasize?format=bvh", &body).await;
    assert!(text.content_type().starts_with("text/plain"));
    assert_eq!(text.text(), out.bvh);
}

#[tokio::test]
async fn emphasis_without_a_clip_generates_from_the_mean_walk() {
    let app = app();
    let id = analyze(&app, 12).await.model_id;
    let body = json!({"model_id": id, "features": [{"attribute": "age", "toward": "old", "amount": 2}], "cycles": 3});
    let answer = post_json(&app, "/v1/emphasize", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let out: ClipResponse<EmphasizeReport> = answer.json();
    let age = &out.report.features_after["age"];
    let old = if age.toward == "old" {
        age.value
    } else {
        -age.value
    };
    assert!((old - 2.0).abs() < 1e-6);
    let clip = bvh::parse(&out.bvh, &BvhLimits::default()).expect("parses");
    assert_eq!(clip.frames, 3 * out.report.output_cycle_frames);
    let unknown =
        json!({"model_id": id, "features": [{"attribute": "mood", "toward": "calm", "amount": 1}]});
    let refused = post_json(&app, "/v1/emphasize", &unknown).await;
    assert_eq!(refused.status, StatusCode::UNPROCESSABLE_ENTITY);
    refused.problem();
}

#[tokio::test]
async fn a_cache_over_its_byte_budget_evicts_the_least_recently_used_model_over_http() {
    let probe = app();
    let first = analyze(&probe, 12).await;
    let list: ModelList = get(&probe, "/v1/models").await.json();
    let one = list.models[0].bytes;
    // Room for one model and a half.
    let app = app_with(Config {
        cache_bytes: one * 3 / 2,
        ..Config::default()
    });
    assert_eq!(analyze(&app, 12).await.model_id, first.model_id);
    let second = analyze(&app, 13).await;
    assert_ne!(second.model_id, first.model_id);
    assert_eq!(
        get(&app, &format!("/v1/models/{}", first.model_id))
            .await
            .status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(
        get(&app, &format!("/v1/models/{}", second.model_id))
            .await
            .status,
        StatusCode::OK
    );
}

#[tokio::test]
async fn a_preloaded_folder_is_listed_as_a_pinned_model_from_the_first_request() {
    let dir = std::env::temp_dir().join(format!("motionsmith-preload-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut csv = String::from("file,content,gender,age\n");
    for i in 0..12 {
        std::fs::write(dir.join(format!("w{i:02}.bvh")), walker(i)).expect("write clip");
        let l = labels(i);
        csv.push_str(&format!(
            "walk/w{i:02}.bvh,walk,{},{}\n",
            l["gender"].as_str().unwrap_or(""),
            l["age"].as_str().unwrap_or("")
        ));
    }
    std::fs::write(dir.join("labels.csv"), csv).expect("write labels");
    let app = app_with(Config {
        preload: Some(dir.clone()),
        ..Config::default()
    });
    std::fs::remove_dir_all(&dir).ok();
    let list: ModelList = get(&app, "/v1/models").await.json();
    assert_eq!(list.models.len(), 1);
    assert!(list.models[0].pinned);
    assert_eq!(list.models[0].motions, 12);
    assert!(list.models[0].features.contains(&"gender".to_string()));
    let id = &list.models[0].model_id;
    let delete = Request::delete(format!("/v1/models/{id}"))
        .body(Body::empty())
        .expect("request");
    assert_eq!(
        send(&app, delete).await.status,
        StatusCode::UNPROCESSABLE_ENTITY
    );
}

#[tokio::test]
async fn analyze_with_mirror_trains_on_every_clip_and_its_mirror() {
    let mut body = analyze_body(6);
    let plain = post_json(&app(), "/v1/analyze", &body).await;
    body["mirror"] = json!(true);
    let answer = post_json(&app(), "/v1/analyze", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let (plain, mirrored): (Value, Value) = (plain.json(), answer.json());
    assert_eq!(mirrored["motions"], 12);
    assert_ne!(mirrored["model_id"], plain["model_id"]);
    let names: Vec<&str> = mirrored["scores"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names[6], "w0.bvh (mirrored)");
}
