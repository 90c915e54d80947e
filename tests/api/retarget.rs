//! Humanoid maps and retargeting through the router.

use axum::http::StatusCode;
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::synth::{self, SkeletonKind, WalkerParams, walker};
use serde_json::{Value, json};

use crate::helpers::{app, post_json};

fn text(clip: &Bvh) -> String {
    bvh::write(clip)
}

fn rest_of(p: WalkerParams) -> Bvh {
    walker(&WalkerParams { frames: 1, ..p }).unwrap()
}

fn walk() -> String {
    text(
        &walker(&WalkerParams {
            frames: 64,
            ..WalkerParams::default()
        })
        .unwrap(),
    )
}

#[tokio::test]
async fn the_map_of_each_family_is_complete_and_names_what_is_left_out() {
    for (clip, left_over) in [
        (text(&rest_of(WalkerParams::default())), 1),
        (text(&rest_of(WalkerParams::cmu())), 4),
        (text(&synth::mixamo_like()), 5),
    ] {
        let answer = post_json(&app(), "/v1/skeleton/map", &json!({"bvh": clip})).await;
        assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
        let v: Value = answer.json();
        assert_eq!(v["map"].as_object().unwrap().len(), 21);
        assert_eq!(v["unmapped_bones"], json!([]));
        assert_eq!(v["unmapped_joints"].as_array().unwrap().len(), left_over);
    }
}

#[tokio::test]
async fn unknown_names_are_a_422_listing_the_bones_not_mapped() {
    let clip = walk()
        .replace("Foot_L", "Pied_G")
        .replace("UpperArm_R", "Bras_D");
    let answer = post_json(&app(), "/v1/skeleton/map", &json!({"bvh": clip})).await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
    let problem = answer.problem();
    assert!(
        problem.type_.ends_with("/problems/skeleton/unmapped-bones"),
        "{}",
        problem.type_
    );
    assert!(
        problem.detail.contains("rightUpperArm, leftFoot"),
        "{}",
        problem.detail
    );
    // The map found, corrected and sent back, is accepted.
    let mut map: Value = post_json(&app(), "/v1/skeleton/map", &json!({"bvh": walk()}))
        .await
        .json();
    map["map"]["leftFoot"] = json!("Pied_G");
    map["map"]["rightUpperArm"] = json!("Bras_D");
    let answer = post_json(
        &app(),
        "/v1/skeleton/map",
        &json!({"bvh": clip, "map": map["map"]}),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let answer = post_json(
        &app(),
        "/v1/retarget",
        &json!({"bvh": clip, "target": text(&synth::mixamo_like()), "map": map["map"]}),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let bad = post_json(
        &app(),
        "/v1/skeleton/map",
        &json!({"bvh": clip, "map": {"hips": "Nobody"}}),
    )
    .await;
    assert_eq!(bad.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(bad.problem().field.as_deref(), Some("map"));
}

#[tokio::test]
async fn retarget_answers_the_clip_on_the_target_skeleton_with_its_feet_locked() {
    let target = text(&synth::mixamo_like());
    let body = json!({"bvh": walk(), "target": target, "rest": "t"});
    let answer = post_json(&app(), "/v1/retarget", &body).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let v: Value = answer.json();
    let clip = bvh::parse(v["bvh"].as_str().unwrap(), &BvhLimits::default()).unwrap();
    assert_eq!(clip.frames, 64);
    assert_eq!(clip.joints, synth::mixamo_like().joints);
    let report = &v["report"];
    assert_eq!(report["transferred"].as_array().unwrap().len(), 21);
    assert_eq!(report["rest"], "t");
    assert!(report["scale"].as_f64().unwrap() > 1.0);
    assert_eq!(report["target_map"]["leftFoot"], "mixamorig:LeftFoot");
    let ground = &report["ground"];
    assert!(
        ground["foot_lock"]["pinned_frames"].as_u64().unwrap() > 40,
        "{ground}"
    );
    assert_eq!(
        ground["contacts"]["feet"][0]["ankle_joint"],
        "mixamorig:LeftFoot"
    );
    // The GLB of the same answer.
    let glb = post_json(&app(), "/v1/retarget?format=glb", &body).await;
    assert_eq!(glb.status, StatusCode::OK);
    assert_eq!(&glb.body[..4], b"glTF");
}

#[tokio::test]
async fn a_target_without_frames_or_with_unknown_names_is_a_422_in_its_field() {
    let empty = text(&synth::skeleton(SkeletonKind::Cmu));
    let answer = post_json(
        &app(),
        "/v1/retarget",
        &json!({"bvh": walk(), "target": empty}),
    )
    .await;
    assert_eq!(
        answer.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        answer.text()
    );
    let renamed = text(&synth::mixamo_like()).replace("mixamorig:LeftFoot", "x1");
    let answer = post_json(
        &app(),
        "/v1/retarget",
        &json!({"bvh": walk(), "target": renamed}),
    )
    .await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(answer.problem().field.as_deref(), Some("target"));
}

#[tokio::test]
async fn score_retargets_a_clip_on_another_skeleton_into_the_models_and_says_so() {
    use crate::common::walkers::{analyze_body, walker_texts};
    let spec = motionsmith::domain::synth::LabelledWalkers::default();
    let walkers = walker_texts(16, &spec);
    let service = app();
    let analyzed = post_json(&service, "/v1/analyze", &analyze_body(&walkers)).await;
    assert_eq!(analyzed.status, StatusCode::OK, "{}", analyzed.text());
    let analyzed: Value = analyzed.json();
    let model: Value = crate::helpers::get(
        &service,
        &format!(
            "/v1/models/{}/export",
            analyzed["model_id"].as_str().unwrap()
        ),
    )
    .await
    .json();
    let own = walkers[3].0.clone();
    let same: Value = post_json(&app(), "/v1/score", &json!({"model": model, "bvh": own}))
        .await
        .json();
    assert!(same.get("retargeted").is_none());
    let parsed = bvh::parse(&own, &BvhLimits::default()).unwrap();
    let body = json!({"bvh": own, "target": text(&synth::mixamo_like())});
    let on_mixamo: Value = post_json(&app(), "/v1/retarget", &body).await.json();
    let answer = post_json(
        &app(),
        "/v1/score",
        &json!({"model": model, "bvh": on_mixamo["bvh"]}),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let other: Value = answer.json();
    assert_eq!(
        other["retargeted"]["transferred"].as_array().unwrap().len(),
        21
    );
    assert!(parsed.frames > 0);
    // Every component is scored; how close the scores come to the
    // original's is not held here (the cut of the cycle may move).
    assert_eq!(
        other["scores"].as_array().unwrap().len(),
        same["scores"].as_array().unwrap().len()
    );
}

/// `base` with the fields of `extra` set on it.
fn merged(base: &Value, extra: Value) -> Value {
    let mut out = base.clone();
    for (k, v) in extra.as_object().unwrap() {
        out[k] = v.clone();
    }
    out
}

/// Loop, connect and blend delivered on `target` take the input skeleton's
/// rest pose as `bvh_rest`: the answer is the edit on the input's skeleton
/// retargeted with that rest. Without it the result's own first frame is
/// the rest, and the bones come out turned by that frame's pose.
#[tokio::test]
async fn edits_on_a_target_take_the_input_skeletons_rest_pose_as_bvh_rest() {
    let target = text(&synth::mixamo_like());
    let clip = walker(&WalkerParams {
        frames: 64,
        ..WalkerParams::default()
    })
    .unwrap();
    // A rest pose other than the clip's first frame: a frame mid-stride.
    let rest = text(&clip.slice_frames(20, 21));
    let walk = text(&clip);
    let blend_motions = json!([{"bvh": walk, "weight": 1.0}, {"bvh": walk, "weight": 1.0}]);
    let edits = [
        ("/v1/loop", json!({"bvh": walk, "cycles": 2})),
        ("/v1/connect", json!({"first": walk, "second": walk})),
        ("/v1/blend", json!({"motions": blend_motions})),
    ];
    for (uri, body) in edits {
        let body = merged(&body, json!({"foot_lock": false}));
        let with = |extra: Value| merged(&body, extra);
        let edited = post_json(&app(), uri, &with(json!({}))).await;
        assert_eq!(edited.status, StatusCode::OK, "{uri}: {}", edited.text());
        let edited: Value = edited.json();
        let retargeted: Value = post_json(
            &app(),
            "/v1/retarget",
            &json!({"bvh": edited["bvh"], "target": target, "bvh_rest": rest, "foot_lock": false}),
        )
        .await
        .json();
        let on_target = |extra: Value| with(merged(&json!({"target": target}), extra));
        let rested = post_json(&app(), uri, &on_target(json!({"bvh_rest": rest}))).await;
        assert_eq!(rested.status, StatusCode::OK, "{uri}: {}", rested.text());
        let rested: Value = rested.json();
        assert_eq!(rested["bvh"], retargeted["bvh"], "{uri}");
        assert!(rested["report"]["on_target"].is_object(), "{uri}");
        let unrested: Value = post_json(&app(), uri, &on_target(json!({}))).await.json();
        assert_ne!(
            unrested["bvh"], rested["bvh"],
            "{uri}: the rest pose matters"
        );
        // A rest pose on another skeleton is a 422 in its field.
        let wrong = post_json(&app(), uri, &on_target(json!({"bvh_rest": target}))).await;
        assert_eq!(wrong.status, StatusCode::UNPROCESSABLE_ENTITY, "{uri}");
        assert_eq!(wrong.problem().field.as_deref(), Some("bvh_rest"), "{uri}");
    }
}
