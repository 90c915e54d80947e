//! Loop, connect, blend and evaluate through the router.

use axum::http::StatusCode;
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::evaluate::{EvaluateOptions, evaluate};
use motionsmith::domain::synth::{SynthMotion, WalkerParams, walker};
use motionsmith::ops::answer::ClipResponse;
use motionsmith::ops::edit::{BlendReport, ConnectReport, EvaluateResponse, LoopReport, Method};
use motionsmith::ops::mirror::{MirrorAxis, MirrorReport};
use serde_json::json;

use crate::helpers::{app, post_json, post_raw};

fn walk(frames: usize) -> Bvh {
    walker(&WalkerParams {
        frames,
        ..WalkerParams::default()
    })
    .unwrap()
}

fn parse(text: &str) -> Bvh {
    bvh::parse(text, &BvhLimits::default()).unwrap()
}

#[tokio::test]
async fn loop_repeats_the_cycle_and_reports_every_methods_scores() {
    let cycle = walk(32);
    let answer = post_json(
        &app(),
        "/v1/loop",
        &json!({ "bvh": bvh::write(&cycle), "cycles": 3 }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let body: ClipResponse<LoopReport> = answer.json();
    assert_eq!(parse(&body.bvh).frames, 96);
    assert_ne!(body.report.method, Method::Auto);
    assert_eq!(body.report.seam_frames, vec![32, 64]);
    assert!(body.report.scores.lagrange.d > 0.0);
    assert!(
        body.report.scores.none.max_velocity_jump >= body.report.scores.lagrange.max_velocity_jump
    );
}

#[tokio::test]
async fn loop_takes_raw_bvh_with_options_in_the_query_and_answers_bvh() {
    let cycle = walk(32);
    let answer = post_raw(
        &app(),
        "/v1/loop?cycles=2&method=lagrange&format=bvh",
        bvh::write(&cycle),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    assert!(answer.content_type().starts_with("text/plain"));
    assert_eq!(parse(&answer.text()).frames, 64);
}

#[tokio::test]
async fn loop_can_extract_the_cycle_first() {
    let clip = walk(128);
    let answer = post_json(
        &app(),
        "/v1/loop",
        &json!({ "bvh": bvh::write(&clip), "extract_cycle": true }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let body: ClipResponse<LoopReport> = answer.json();
    assert_eq!(body.report.cycle_frames, 32);
    assert!(body.report.cycle_start_frame.is_some());
}

#[tokio::test]
async fn a_clip_too_short_to_loop_is_unprocessable() {
    let answer = post_json(&app(), "/v1/loop", &json!({ "bvh": bvh::write(&walk(6)) })).await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(answer.problem().status, 422);
}

#[tokio::test]
async fn connect_joins_two_clips_and_reports_the_seam() {
    let a = walk(60);
    let b = walker(&WalkerParams {
        motion: SynthMotion::Run,
        frames: 50,
        ..WalkerParams::default()
    })
    .unwrap();
    let request = json!({ "first": bvh::write(&a), "second": bvh::write(&b), "method": "spline" });
    let answer = post_json(&app(), "/v1/connect", &request).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let body: ClipResponse<ConnectReport> = answer.json();
    assert_eq!(parse(&body.bvh).frames, 110);
    assert_eq!(body.report.seam_frame, 60);
    assert_eq!(body.report.method, Method::Spline);
    assert!((3..=30).contains(&body.report.m));
}

#[tokio::test]
async fn clips_of_different_skeletons_do_not_connect() {
    let request = json!({
        "first": bvh::write(&walk(60)),
        "second": bvh::write(&walker(&WalkerParams::cmu()).unwrap()),
    });
    let answer = post_json(&app(), "/v1/connect", &request).await;
    assert_eq!(
        answer.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        answer.text()
    );
    assert!(answer.problem().detail.contains("skeleton"));
}

#[tokio::test]
async fn a_problem_names_the_field_at_fault() {
    let request = json!({
        "first": bvh::write(&walk(60)),
        "second": "HIERARCHY\nBONE x\n",
    });
    let answer = post_json(&app(), "/v1/connect", &request).await;
    assert_eq!(answer.status, StatusCode::BAD_REQUEST, "{}", answer.text());
    let p = answer.problem();
    assert_eq!(p.field.as_deref(), Some("second"));
    assert!(p.detail.starts_with("second: "), "{}", p.detail);
    assert_eq!((p.line, p.column), (Some(2), Some(1)));
    let loop_answer = post_raw(&app(), "/v1/loop?m=5000", bvh::write(&walk(60))).await;
    assert_eq!(loop_answer.problem().field.as_deref(), Some("m"));
}

#[tokio::test]
async fn a_clip_blended_with_itself_comes_back() {
    let clip = walk(40);
    let text = bvh::write(&clip);
    let request =
        // Foot locking off: the blend itself must give the clip back.
        json!({ "motions": [{ "bvh": text, "weight": 1.0 }, { "bvh": text, "weight": 3.0 }], "foot_lock": false });
    let answer = post_json(&app(), "/v1/blend", &request).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let body: ClipResponse<BlendReport> = answer.json();
    assert_eq!(body.report.weights, vec![0.25, 0.75]);
    let out = parse(&body.bvh);
    for (a, b) in out.values.iter().zip(&clip.values) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
}

#[tokio::test]
async fn a_blend_of_one_clip_is_unprocessable() {
    let request = json!({ "motions": [{ "bvh": bvh::write(&walk(40)), "weight": 1.0 }] });
    let answer = post_json(&app(), "/v1/blend", &request).await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
}

#[tokio::test]
async fn evaluate_answers_the_domain_scores_and_checks_the_range() {
    let clip = walk(128);
    let answer = post_json(
        &app(),
        "/v1/evaluate",
        &json!({ "bvh": bvh::write(&clip), "start_frame": 10 }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let e: EvaluateResponse = answer.json();
    let o = EvaluateOptions {
        frames: Some(10..128),
        ..EvaluateOptions::default()
    };
    let want = evaluate(&clip, &o).unwrap();
    assert_eq!(e.c, want.c);
    assert_eq!(e.d, want.d);
    assert_eq!(e.channels.len(), want.channels.len());
    assert!(e.d > 0.0 && e.c.is_some());
    let bad = post_raw(
        &app(),
        "/v1/evaluate?start_frame=100&end_frame=50",
        bvh::write(&clip),
    )
    .await;
    assert_eq!(bad.status, StatusCode::UNPROCESSABLE_ENTITY);
}

#[tokio::test]
async fn mirror_swaps_the_sides_and_mirroring_twice_gives_the_bytes_back() {
    // The CMU-like skeleton mirrors by sign flips alone: bit for bit back.
    let cmu = bvh::write(
        &walker(&WalkerParams {
            frames: 150,
            ..WalkerParams::cmu()
        })
        .unwrap(),
    );
    let once = post_raw(&app(), "/v1/mirror?format=bvh", cmu.clone()).await;
    assert_eq!(once.status, StatusCode::OK, "{}", once.text());
    assert_ne!(once.text(), cmu);
    let twice = post_raw(&app(), "/v1/mirror?format=bvh", once.text()).await;
    assert_eq!(twice.text(), cmu);
    // The Bandai-like one needs half turns: back to rounding.
    let walk40 = walk(40);
    let text = bvh::write(&walk40);
    let once = post_raw(&app(), "/v1/mirror?format=bvh", text.clone()).await;
    let twice = post_raw(&app(), "/v1/mirror?format=bvh", once.text()).await;
    let back = parse(&twice.text());
    let worst = back
        .values
        .iter()
        .zip(&walk40.values)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
    let answer = post_json(&app(), "/v1/mirror", &json!({ "bvh": text })).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let body: ClipResponse<MirrorReport> = answer.json();
    assert_eq!(body.report.pairs.len(), 8);
    assert!(
        body.report
            .pairs
            .contains(&["Hand_L".to_string(), "Hand_R".to_string()])
    );
    assert_eq!(body.report.axis, MirrorAxis::X);
    assert!(body.report.unmatched.is_empty());
    // Given pairs and axis: only those are swapped.
    let given = post_json(
        &app(),
        "/v1/mirror",
        &json!({ "bvh": text, "pairs": [["UpperLeg_L", "UpperLeg_R"]], "axis": "z" }),
    )
    .await;
    let body: ClipResponse<MirrorReport> = given.json();
    assert_eq!(body.report.pairs.len(), 1);
    assert_eq!(body.report.axis, MirrorAxis::Z);
    assert_eq!(body.report.sideways, None);
    let unknown = post_json(
        &app(),
        "/v1/mirror",
        &json!({ "bvh": text, "pairs": [["Hand_L", "Paw_R"]] }),
    )
    .await;
    assert_eq!(unknown.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(unknown.text().contains("Paw_R"), "{}", unknown.text());
    let bad_axis = post_raw(&app(), "/v1/mirror?axis=w", text).await;
    assert!(bad_axis.status.is_client_error());
}

#[tokio::test]
async fn blend_reports_the_phase_it_aligned_and_off_leaves_the_report_as_before() {
    let cycle = |phase: f64| {
        bvh::write(
            &walker(&WalkerParams {
                frames: 32,
                phase,
                ..WalkerParams::default()
            })
            .unwrap(),
        )
    };
    let motions = json!([{"bvh": cycle(0.0), "weight": 1}, {"bvh": cycle(0.5), "weight": 1}]);
    let answer = post_json(&app(), "/v1/blend", &json!({ "motions": motions })).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let report: serde_json::Value = answer.json::<serde_json::Value>()["report"].clone();
    assert_eq!(report["align"], "phase");
    assert_eq!(report["alignment"][0], json!({}));
    assert!(report["alignment"][1]["phase_from"].is_string());
    let fraction = report["alignment"][1]["phase_fraction"].as_f64().unwrap();
    assert!((fraction - 0.5).abs() < 1e-9, "{fraction}");
    let off = post_json(
        &app(),
        "/v1/blend",
        &json!({ "motions": motions, "align": "off" }),
    )
    .await;
    let report: serde_json::Value = off.json::<serde_json::Value>()["report"].clone();
    assert!(report.get("align").is_none() && report.get("alignment").is_none());
}
