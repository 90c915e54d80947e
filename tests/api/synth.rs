use axum::http::StatusCode;
use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::domain::synth::{self, WalkerParams};
use motionsmith::ops::answer::ClipResponse;
use motionsmith::ops::inspect::InspectResponse;
use motionsmith::ops::synth::{SynthQuery, SynthReport};

use crate::helpers::{app, get, post_raw};

#[tokio::test]
async fn synth_answers_the_walkers_clip_as_bvh_text() {
    let answer = get(&app(), "/v1/synth").await;
    assert_eq!(answer.status, StatusCode::OK);
    assert!(answer.content_type().starts_with("text/plain"));
    let clip = bvh::parse(&answer.text(), &BvhLimits::default()).unwrap();
    assert_eq!(clip, synth::walker(&WalkerParams::default()).unwrap());
}

#[tokio::test]
async fn synth_query_parameters_reach_the_walker() {
    let uri = "/v1/synth?skeleton=cmu&motion=run&frames=300&period_frames=100.5\
               &lead_in_frames=20&noise_deg=0.5&seed=9&heading_deg=180";
    let answer = get(&app(), uri).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let clip = bvh::parse(&answer.text(), &BvhLimits::default()).unwrap();
    let query: SynthQuery = serde_urlencoded_query(uri);
    let expected = synth::walker(&query.params()).unwrap();
    assert_eq!(clip, expected);
    assert_eq!(clip.frames, 300);
    assert_eq!(clip.joints.len(), 25);
    assert_eq!(clip.frame_time, 1.0 / 120.0);
}

fn serde_urlencoded_query(uri: &str) -> SynthQuery {
    let uri: axum::http::Uri = uri.parse().unwrap();
    axum::extract::Query::<SynthQuery>::try_from_uri(&uri)
        .unwrap()
        .0
}

#[tokio::test]
async fn synth_format_json_reports_the_parameters_used() {
    let answer = get(&app(), "/v1/synth?frames=64&period_frames=30&format=json").await;
    assert_eq!(answer.status, StatusCode::OK);
    let body: ClipResponse<SynthReport> = answer.json();
    assert_eq!(body.report.frames, 64);
    assert_eq!(body.report.period_frames, 30.0);
    assert_eq!(body.report.fps, 30.0);
    let clip = bvh::parse(&body.bvh, &BvhLimits::default()).unwrap();
    assert_eq!(clip.frames, 64);
}

#[tokio::test]
async fn a_synthetic_clip_piped_into_inspect_reports_its_shape() {
    let app = app();
    let text = get(&app, "/v1/synth?frames=90").await.text();
    let answer = post_raw(&app, "/v1/inspect", text).await;
    assert_eq!(answer.status, StatusCode::OK);
    let summary: InspectResponse = answer.json();
    assert_eq!(summary.frames, 90);
    assert_eq!(summary.root, "joint_Root");
    assert_eq!(summary.channel_count, 22 * 6);
    assert!((summary.duration_s - 3.0).abs() < 1e-12);
}

#[tokio::test]
async fn synth_refuses_bad_parameters_with_problems() {
    let app = app();
    let cases = [
        (
            "/v1/synth?frames=100001",
            StatusCode::PAYLOAD_TOO_LARGE,
            "/problems/synth/too-many-frames",
        ),
        (
            "/v1/synth?period_frames=0",
            StatusCode::UNPROCESSABLE_ENTITY,
            "/problems/synth/invalid-parameter",
        ),
        (
            "/v1/synth?fps=nan",
            StatusCode::UNPROCESSABLE_ENTITY,
            "/problems/synth/invalid-parameter",
        ),
        (
            "/v1/synth?frames=10&lead_in_frames=11",
            StatusCode::UNPROCESSABLE_ENTITY,
            "/problems/synth/invalid-parameter",
        ),
        (
            "/v1/synth?skeleton=horse",
            StatusCode::BAD_REQUEST,
            "/problems/query",
        ),
        (
            "/v1/synth?frames=-3",
            StatusCode::BAD_REQUEST,
            "/problems/query",
        ),
    ];
    for (uri, status, type_) in cases {
        let answer = get(&app, uri).await;
        assert_eq!(answer.status, status, "{uri}");
        assert_eq!(answer.problem().type_, type_, "{uri}");
    }
}

#[tokio::test]
async fn synth_feet_chooses_planted_feet_by_default_or_the_swinging_walker() {
    let app = app();
    let swinging = get(&app, "/v1/synth?frames=64&feet=swinging").await;
    assert_eq!(swinging.status, StatusCode::OK, "{}", swinging.text());
    let expected = synth::walker(&WalkerParams {
        frames: 64,
        feet: synth::FootModel::Swinging,
        ..WalkerParams::default()
    })
    .unwrap();
    let clip = bvh::parse(&swinging.text(), &BvhLimits::default()).unwrap();
    assert_eq!(clip, expected);
    let planted = get(&app, "/v1/synth?frames=64&format=json").await;
    let body: ClipResponse<SynthReport> = planted.json();
    assert_eq!(
        body.report.feet,
        motionsmith::ops::synth::SynthFeet::Planted
    );
    assert_ne!(
        bvh::parse(&body.bvh, &BvhLimits::default()).unwrap(),
        expected
    );
    let unknown = get(&app, "/v1/synth?feet=hovering").await;
    assert_eq!(unknown.status, StatusCode::BAD_REQUEST);
    let unreachable = get(&app, "/v1/synth?speed=400&period_frames=40").await;
    assert_eq!(unreachable.status, StatusCode::UNPROCESSABLE_ENTITY);
}
