//! `POST /v1/extract-cycle` through the router: JSON and raw bodies, the
//! BVH-only answer, the curve, and 422 problem documents for clips the
//! extraction cannot use.

use axum::http::StatusCode;
use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::domain::synth::{WalkerParams, walker};
use motionsmith::ops::answer::ClipResponse;
use motionsmith::ops::cycle::CycleReportBody;
use serde_json::json;

use crate::helpers::{app, post_json, post_raw};

fn walk_text(frames: usize) -> String {
    let clip = walker(&WalkerParams {
        frames,
        lead_in_frames: frames.min(30),
        period_frames: 32.0,
        noise_deg: 0.3,
        ..WalkerParams::default()
    })
    .expect("walker");
    bvh::write(&clip)
}

#[tokio::test]
async fn a_walk_comes_back_as_one_cycle_with_its_report() {
    let text = walk_text(200);
    let answer = post_json(&app(), "/v1/extract-cycle", &json!({ "bvh": text })).await;
    assert_eq!(answer.status, StatusCode::OK);
    let body: ClipResponse<CycleReportBody> = answer.json();
    let r = &body.report;
    assert!((r.period_frames as f64 - 32.0).abs() <= 1.0, "{r:?}");
    assert!((r.period_s - r.period_frames_refined / 30.0).abs() < 1e-9);
    assert!(
        r.start_frame >= 27 && r.start_frame + r.period_frames <= 200,
        "{r:?}"
    );
    assert!(!r.channels_used.is_empty());
    assert_eq!(r.curve, None);
    let input = bvh::parse(&text, &BvhLimits::default()).expect("valid");
    let cycle = bvh::parse(&body.bvh, &BvhLimits::default()).expect("valid output");
    assert_eq!(cycle.frames, r.period_frames);
    assert_eq!(
        cycle,
        input.slice_frames(r.start_frame, r.start_frame + r.period_frames)
    );
}

#[tokio::test]
async fn raw_bvh_with_query_options_and_format_bvh_gives_the_clip_alone() {
    let text = walk_text(200);
    let answer = post_raw(
        &app(),
        "/v1/extract-cycle?format=bvh&max_period_s=2&refine_cut=false",
        text.clone(),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK);
    assert!(
        answer.content_type().starts_with("text/plain"),
        "{}",
        answer.content_type()
    );
    let cycle = bvh::parse(&answer.text(), &BvhLimits::default()).expect("valid output");
    assert!((cycle.frames as f64 - 32.0).abs() <= 1.0);
}

#[tokio::test]
async fn curve_true_adds_the_autocorrelation_curve() {
    let text = walk_text(200);
    let answer = post_json(
        &app(),
        "/v1/extract-cycle?curve=true",
        &json!({ "bvh": text }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK);
    let body: ClipResponse<CycleReportBody> = answer.json();
    let curve = body.report.curve.expect("curve asked for");
    assert!((curve[0] - 1.0).abs() < 1e-9);
    assert!(curve.len() > body.report.period_frames);
}

#[tokio::test]
async fn a_clip_too_short_for_two_cycles_is_a_422_that_says_so() {
    let answer = post_json(
        &app(),
        "/v1/extract-cycle",
        &json!({ "bvh": walk_text(12) }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
    let p = answer.problem();
    assert!(p.type_.ends_with("cycle/too-short"), "{}", p.type_);
    assert!(p.detail.contains("too short"), "{}", p.detail);
}

#[tokio::test]
async fn a_still_clip_and_a_non_periodic_one_are_422s_that_say_which() {
    // Still: every frame the same pose.
    let mut still = bvh::parse(&walk_text(120), &BvhLimits::default()).expect("valid");
    let first = still.frame(0).to_vec();
    for f in 0..still.frames {
        still.frame_mut(f).copy_from_slice(&first);
    }
    let answer = post_json(
        &app(),
        "/v1/extract-cycle",
        &json!({ "bvh": bvh::write(&still) }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(answer.problem().type_.ends_with("cycle/no-moving-channels"));

    // One slow sweep of every rotation channel.
    let mut sweep = still.clone();
    let layout = sweep.channel_layout();
    for f in 0..sweep.frames {
        let t = f as f64 / sweep.frames as f64;
        for (c, (_, ch)) in layout.iter().enumerate() {
            if ch.is_rotation() {
                sweep.frame_mut(f)[c] = 80.0 * (std::f64::consts::PI * t).sin() - 40.0;
            }
        }
    }
    let answer = post_json(
        &app(),
        "/v1/extract-cycle",
        &json!({ "bvh": bvh::write(&sweep) }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
    let p = answer.problem();
    assert!(p.type_.ends_with("cycle/not-periodic"), "{}", p.type_);
    assert!(
        p.detail.contains("periodic") || p.detail.contains("repeat"),
        "{}",
        p.detail
    );
}

#[tokio::test]
async fn an_out_of_range_option_is_a_422_naming_the_field() {
    let answer = post_json(
        &app(),
        "/v1/extract-cycle",
        &json!({ "bvh": walk_text(200), "epsilon": 2.0 }),
    )
    .await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
    let p = answer.problem();
    assert!(p.detail.contains("epsilon"), "{}", p.detail);
}
