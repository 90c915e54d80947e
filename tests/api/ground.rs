//! Ground contact through the router: the `ground` report of every clip
//! answer, its off switches, `in_place`, and skeletons without feet.

use axum::http::StatusCode;
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::motion::root_position_channels;
use motionsmith::domain::synth::{WalkerParams, walker};
use serde_json::{Value, json};

use crate::helpers::{app, post_json, post_raw, small_clip};

fn walk(frames: usize) -> String {
    bvh::write(
        &walker(&WalkerParams {
            frames,
            ..WalkerParams::default()
        })
        .unwrap(),
    )
}

fn parse(text: &str) -> Bvh {
    bvh::parse(text, &BvhLimits::default()).unwrap()
}

async fn ok(uri: &str, body: &Value) -> Value {
    let answer = post_json(&app(), uri, body).await;
    assert_eq!(answer.status, StatusCode::OK, "{uri}: {}", answer.text());
    answer.json()
}

#[tokio::test]
async fn every_clip_answer_reports_both_feet_unless_switched_off() {
    let clip = walk(128);
    let cycle = walk(32);
    let requests = [
        ("/v1/extract-cycle", json!({"bvh": clip})),
        ("/v1/loop", json!({"bvh": cycle, "cycles": 2})),
        ("/v1/connect", json!({"first": clip, "second": clip})),
        (
            "/v1/blend",
            json!({"motions": [{"bvh": clip, "weight": 1}, {"bvh": clip, "weight": 2}]}),
        ),
    ];
    for (uri, body) in &requests {
        let answer = ok(uri, body).await;
        let ground = &answer["report"]["ground"];
        let feet = ground["contacts"]["feet"].as_array().expect("two feet");
        assert_eq!(feet.len(), 2, "{uri}");
        assert_eq!(feet[0]["side"], "left");
        assert_eq!(feet[0]["ankle_joint"], "Foot_L");
        assert_eq!(feet[1]["ankle_joint"], "Foot_R");
        let m = &ground["contacts"]["measures"];
        for key in [
            "slide_per_contact_frame",
            "sliding_share",
            "deepest_toe_below_floor",
        ] {
            assert!(
                m[key].as_f64().is_some_and(f64::is_finite),
                "{uri} {key}: {m}"
            );
        }
        // The Bandai leg: 39.1 + 41.0 cm, so the thresholds stay near 3 cm and 30 cm/s.
        let t = &ground["contacts"]["thresholds"];
        assert!((t["height"].as_f64().unwrap() - 3.0).abs() < 0.05, "{t}");
        assert!((t["speed"].as_f64().unwrap() - 30.0).abs() < 0.5, "{t}");
        let locks = *uri != "/v1/extract-cycle";
        assert_eq!(ground["foot_lock"].is_object(), locks, "{uri}: {ground}");

        let mut off = body.clone();
        off["contacts"] = json!(false);
        off["foot_lock"] = json!(false);
        let plain = ok(uri, &off).await;
        assert!(
            plain["report"].get("ground").is_none(),
            "{uri}: {}",
            plain["report"]
        );
    }
    let evaluated = ok("/v1/evaluate", &json!({"bvh": clip})).await;
    assert_eq!(
        evaluated["ground"]["contacts"]["feet"]
            .as_array()
            .map(Vec::len),
        Some(2)
    );
}

#[tokio::test]
async fn query_options_switch_ground_off_on_raw_bodies() {
    let cycle = walk(32);
    let answer = post_raw(
        &app(),
        "/v1/loop?cycles=2&contacts=false&foot_lock=false",
        cycle.clone(),
    )
    .await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.text());
    let body: Value = answer.json();
    assert!(body["report"].get("ground").is_none());
    let answer = post_raw(&app(), "/v1/loop?foot_lock=maybe", cycle).await;
    assert!(answer.status.is_client_error(), "{}", answer.status);
    let problem = answer.problem();
    assert!(problem.detail.contains("maybe"), "{}", problem.detail);
}

#[tokio::test]
async fn in_place_takes_the_travel_out_and_reports_it_per_frame() {
    let cycle = walk(32);
    let keep = ok("/v1/loop", &json!({"bvh": cycle, "cycles": 3})).await;
    let placed = ok(
        "/v1/loop",
        &json!({"bvh": cycle, "cycles": 3, "root_motion": "in_place"}),
    )
    .await;
    let keep_clip = parse(keep["bvh"].as_str().unwrap());
    let placed_clip = parse(placed["bvh"].as_str().unwrap());
    let velocity = placed["report"]["ground"]["root_velocity"]
        .as_array()
        .expect("root velocity");
    assert_eq!(velocity.len(), placed_clip.frames);
    let root = root_position_channels(&keep_clip);
    let (x, z) = (root[0], root[2]);
    let travel = |c: &Bvh, ch: usize| c.value(c.frames - 1, ch) - c.value(0, ch);
    // The walker walks 140 cm/s towards +Z: 96 frames at 30 fps.
    assert!(travel(&keep_clip, z) > 400.0);
    assert!(
        travel(&placed_clip, z).abs() < 1.0,
        "{}",
        travel(&placed_clip, z)
    );
    assert!(travel(&placed_clip, x).abs() < 1.0);
    // The velocity integrates back to the travel.
    let dt = placed_clip.frame_time;
    let mut sum = [0.0, 0.0];
    for (f, v) in velocity.iter().enumerate() {
        let want = [
            keep_clip.value(f, x) - placed_clip.value(f, x),
            keep_clip.value(f, z) - placed_clip.value(f, z),
        ];
        let base = [
            keep_clip.value(0, x) - placed_clip.value(0, x),
            keep_clip.value(0, z) - placed_clip.value(0, z),
        ];
        for a in 0..2 {
            assert!(
                (base[a] + sum[a] - want[a]).abs() < 1.0,
                "frame {f} axis {a}: {} vs {}",
                base[a] + sum[a],
                want[a]
            );
        }
        for (a, s) in sum.iter_mut().enumerate() {
            *s += v[a].as_f64().unwrap() * dt;
        }
    }
}

#[tokio::test]
async fn a_skeleton_without_feet_is_answered_and_says_why() {
    let clip = bvh::write(&small_clip(40, 3));
    let answer = ok("/v1/evaluate", &json!({"bvh": clip})).await;
    let why = answer["ground"]["unavailable"].as_str().expect("a reason");
    assert!(why.contains("left foot"), "{why}");
    let looped = ok("/v1/loop", &json!({"bvh": clip})).await;
    assert!(looped["report"]["ground"]["unavailable"].is_string());
    // Asked for explicitly, it is an error naming the fix.
    for body in [
        json!({"bvh": clip, "foot_lock": true}),
        json!({"bvh": clip, "contacts": true}),
    ] {
        let answer = post_json(&app(), "/v1/loop", &body).await;
        assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
        let problem = answer.problem();
        assert!(
            problem.type_.ends_with("/problems/ground/no-feet"),
            "{}",
            problem.type_
        );
    }
    // Naming the feet: the thigh's End Site serves as the toe.
    let named = post_json(
        &app(),
        "/v1/evaluate",
        &json!({"bvh": clip, "left_foot": "Nope", "right_foot": "Chest"}),
    )
    .await;
    assert_eq!(named.status, StatusCode::OK);
    let body: Value = named.json();
    assert!(
        body["ground"]["unavailable"]
            .as_str()
            .unwrap()
            .contains("Nope")
    );
}

#[tokio::test]
async fn a_unit_scale_that_is_no_length_is_refused_in_every_format() {
    for uri in [
        "/v1/synth?unit_scale=0",
        "/v1/synth?unit_scale=-1&format=json",
    ] {
        let answer = crate::helpers::get(&app(), uri).await;
        assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY, "{uri}");
        assert_eq!(answer.problem().field.as_deref(), Some("unit_scale"));
    }
    let answer = post_raw(&app(), "/v1/loop?unit_scale=0", walk(32)).await;
    assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY);
}
