use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::ops::inspect::InspectResponse;
use serde_json::json;

use crate::common::data::{clips_in, data_dir};
use crate::helpers::{app, post, post_json, post_raw, send, small_clip};

#[tokio::test]
async fn inspect_reports_the_skeleton_and_timing_it_was_given() {
    let clip = small_clip(7, 1);
    let answer = post_json(&app(), "/v1/inspect", &json!({ "bvh": bvh::write(&clip) })).await;
    assert_eq!(answer.status, StatusCode::OK);
    assert_eq!(answer.content_type(), "application/json");
    let report: InspectResponse = answer.json();

    assert_eq!(report.root, "Hips");
    assert_eq!(report.frames, 7);
    assert_eq!(report.frame_time, clip.frame_time);
    assert!((report.duration_s - 7.0 / 30.0).abs() < 1e-12);
    assert_eq!(report.channel_count, 12);
    assert_eq!(report.joints.len(), clip.joints.len());
    for (got, joint) in report.joints.iter().zip(&clip.joints) {
        assert_eq!(got.name, joint.name);
        assert_eq!(
            got.parent.as_deref(),
            joint.parent.map(|p| clip.joints[p].name.as_str())
        );
        assert_eq!(got.offset, joint.offset);
        let names: Vec<&str> = joint.channels.iter().map(|c| c.name()).collect();
        assert_eq!(got.channels, names);
        assert_eq!(got.end_site, joint.end_site);
    }
}

#[tokio::test]
async fn a_raw_body_gives_the_same_answer_as_json() {
    let app = app();
    let text = bvh::write(&small_clip(4, 2));
    let from_json = post_json(&app, "/v1/inspect", &json!({ "bvh": text })).await;
    for content_type in [
        "text/plain",
        "text/plain; charset=utf-8",
        "application/octet-stream",
        // What `curl --data-binary @walk.bvh` sends without -H.
        "application/x-www-form-urlencoded",
        "",
    ] {
        let raw = post(&app, "/v1/inspect", content_type, text.clone()).await;
        assert_eq!(raw.status, StatusCode::OK, "{content_type}");
        assert_eq!(
            raw.json::<InspectResponse>(),
            from_json.json::<InspectResponse>(),
            "{content_type}"
        );
    }
}

#[tokio::test]
async fn format_bvh_returns_the_clip_written_back_losslessly() {
    let clip = small_clip(25, 3);
    let app = app();
    // CRLF and tabs on the way in; the service's own layout on the way out.
    let text = bvh::write(&clip).replace('\n', "\r\n").replace("  ", "\t");
    let answer = post_raw(&app, "/v1/inspect?format=bvh", text.clone()).await;
    assert_eq!(answer.status, StatusCode::OK);
    assert!(answer.content_type().starts_with("text/plain"));
    let back = bvh::parse(&answer.text(), &BvhLimits::default()).expect("answer parses");
    assert_eq!(back, clip, "every value reads back as the same f64");

    let json_in = post_json(&app, "/v1/inspect?format=bvh", &json!({ "bvh": text })).await;
    assert_eq!(json_in.text(), answer.text());
}

#[tokio::test]
async fn accept_text_plain_also_returns_the_bvh() {
    let clip = small_clip(3, 4);
    let request = Request::post("/v1/inspect")
        .header(header::CONTENT_TYPE, "text/plain")
        .header(header::ACCEPT, "text/plain")
        .body(Body::from(bvh::write(&clip)))
        .unwrap();
    let answer = send(&app(), request).await;
    assert_eq!(answer.status, StatusCode::OK);
    assert_eq!(answer.text(), bvh::write(&clip));
}

#[tokio::test]
async fn an_unknown_format_is_a_400_problem() {
    let answer = post_raw(
        &app(),
        "/v1/inspect?format=xml",
        bvh::write(&small_clip(2, 5)),
    )
    .await;
    assert_eq!(answer.status, StatusCode::BAD_REQUEST);
    assert_eq!(answer.problem().type_, "/problems/query");
}

#[tokio::test]
async fn a_wrong_content_type_is_a_415_problem() {
    let app = app();
    for content_type in [
        "image/png",
        "application/xml",
        "multipart/form-data; boundary=x",
    ] {
        let answer = post(&app, "/v1/inspect", content_type, "HIERARCHY").await;
        assert_eq!(
            answer.status,
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "{content_type}"
        );
        assert_eq!(answer.problem().type_, "/problems/unsupported-media-type");
    }
}

#[tokio::test]
async fn real_walks_round_trip_through_the_router() {
    let Some(root) = data_dir() else { return };
    let files = clips_in(&root.join("walk"));
    assert!(files.len() >= 10);
    let app = app();
    // Every 20th walk keeps the test quick; the codec tests read them all.
    for path in files.iter().step_by(20) {
        let bytes = std::fs::read(path).unwrap();
        let original = bvh::parse_bytes(&bytes, &BvhLimits::default()).unwrap();
        let summary = post(
            &app,
            "/v1/inspect",
            "application/octet-stream",
            bytes.clone(),
        )
        .await;
        assert_eq!(summary.status, StatusCode::OK, "{}", path.display());
        let summary: InspectResponse = summary.json();
        assert_eq!(summary.frames, original.frames);
        assert_eq!(summary.joints.len(), 22);
        assert_eq!(summary.channel_count, 22 * 6);

        let written = post(&app, "/v1/inspect?format=bvh", "text/plain", bytes).await;
        let back = bvh::parse(&written.text(), &BvhLimits::default()).unwrap();
        assert_eq!(back, original, "{}", path.display());
    }
}
