//! glTF, GLB and the portable BVH as every clip endpoint answers them
//! (through the router, as a client gets them): the round numbers
//! (duration, joints, size), the report in `extras`, the options' checks,
//! and the fixtures for the checks by clients nobody here wrote
//! (`scripts/gltf-check.sh`: the Khronos glTF-Validator, three.js's
//! `GLTFLoader` and `BVHLoader`), written when `GLTF_CHECK_DIR` is set.

#[allow(dead_code)]
mod common;

use std::path::Path;

use axum::Router;
use axum::body::Body;
use axum::http::{Request, header};
use http_body_util::BodyExt;
use motionsmith::api::{self, AppState};
use motionsmith::config::Config;
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::motion;
use motionsmith::domain::synth::{self, LabelledWalkers, WalkerParams};
use serde_json::{Value, json};
use tower::ServiceExt;

use common::data::{clips_in, data_dir, file_name};

/// Metres per unit of the synthetic CMU skeleton (CMU's 1/0.45 inch).
const CMU_UNIT_SCALE: f64 = 0.0254 / 0.45;

/// One answer: status, content type, body.
struct Reply {
    status: u16,
    content_type: String,
    body: Vec<u8>,
}

async fn send(app: &Router, request: Request<Body>) -> Reply {
    let response = app
        .clone()
        .oneshot(request)
        .await
        .expect("the router answers");
    let status = response.status().as_u16();
    let content_type = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default()
        .to_string();
    let body = response
        .into_body()
        .collect()
        .await
        .expect("body")
        .to_bytes()
        .to_vec();
    Reply {
        status,
        content_type,
        body,
    }
}

/// A request of a clip endpoint with the output options still to add:
/// raw BVH bodies take them in the query, JSON bodies as fields.
#[derive(Clone)]
enum Call {
    Get(String),
    Raw(String, String),
    Json(String, Value),
}

impl Call {
    fn with(&self, output: &[(&str, Value)]) -> Request<Body> {
        let query = |uri: &str| {
            let mut uri = uri.to_string();
            for (k, v) in output {
                let text = v.as_str().map_or_else(|| v.to_string(), str::to_string);
                uri.push(if uri.contains('?') { '&' } else { '?' });
                uri.push_str(&format!("{k}={text}"));
            }
            uri
        };
        match self {
            Call::Get(uri) => Request::get(query(uri))
                .body(Body::empty())
                .expect("request"),
            Call::Raw(uri, text) => Request::post(query(uri))
                .header(header::CONTENT_TYPE, "text/plain")
                .body(Body::from(text.clone()))
                .expect("request"),
            Call::Json(uri, body) => {
                let mut body = body.clone();
                for (k, v) in output {
                    body[*k] = v.clone();
                }
                Request::post(uri.as_str())
                    .header(header::CONTENT_TYPE, "application/json")
                    .body(Body::from(body.to_string()))
                    .expect("request")
            }
        }
    }
}

/// The clip endpoints on one clip (`text`, at least two cycles long),
/// `other` a second clip of its skeleton and `model_id` a model of it.
fn endpoint_calls(text: &str, other: &str, model_id: &str) -> Vec<(&'static str, Call)> {
    vec![
        ("inspect", Call::Raw("/v1/inspect".into(), text.into())),
        (
            "extract-cycle",
            Call::Raw("/v1/extract-cycle?plot=true".into(), text.into()),
        ),
        (
            "loop",
            Call::Raw("/v1/loop?extract_cycle=true&cycles=2".into(), text.into()),
        ),
        (
            "connect",
            Call::Json(
                "/v1/connect".into(),
                json!({"first": text, "second": other}),
            ),
        ),
        (
            "blend",
            Call::Json(
                "/v1/blend".into(),
                json!({"motions": [{"bvh": text, "weight": 1}, {"bvh": other, "weight": 2}]}),
            ),
        ),
        (
            "emphasize",
            Call::Json(
                "/v1/emphasize".into(),
                json!({"model_id": model_id, "bvh": text, "components": [{"index": 1, "amount": 1.5}], "cycles": 2}),
            ),
        ),
        (
            "retarget",
            Call::Json(
                "/v1/retarget".into(),
                json!({"bvh": text, "target": bvh::write(&synth::mixamo_like())}),
            ),
        ),
    ]
}

/// The JSON chunk of a GLB.
fn glb_json(glb: &[u8]) -> Value {
    assert_eq!(&glb[..4], b"glTF", "GLB magic");
    let word =
        |at: usize| u32::from_le_bytes([glb[at], glb[at + 1], glb[at + 2], glb[at + 3]]) as usize;
    assert_eq!(word(4), 2, "GLB version");
    assert_eq!(word(8), glb.len(), "GLB length");
    assert_eq!(&glb[16..20], b"JSON");
    serde_json::from_slice(&glb[20..20 + word(12)]).expect("the JSON chunk parses")
}

/// The clip of a lossless BVH answer (`bvh` format) or JSON answer.
fn clip_of(reply: &Reply) -> Bvh {
    let text = if reply.content_type.starts_with("application/json") {
        let v: Value = serde_json::from_slice(&reply.body).expect("JSON");
        v["bvh"].as_str().expect("bvh").to_string()
    } else {
        String::from_utf8(reply.body.clone()).expect("UTF-8")
    };
    bvh::parse(&text, &BvhLimits::default()).expect("the answer parses")
}

/// Checks a glTF document against the clip it encodes: the skin's joints
/// are the clip's joints by name and order, the animation lasts frames x
/// frame time, End Sites are leaf nodes.
fn assert_matches_clip(doc: &Value, clip: &Bvh, what: &str) {
    let nodes = doc["nodes"].as_array().expect("nodes");
    let joints = doc["skins"][0]["joints"].as_array().expect("skin joints");
    let names: Vec<&str> = joints
        .iter()
        .map(|j| {
            nodes[j.as_u64().expect("index") as usize]["name"]
                .as_str()
                .expect("name")
        })
        .collect();
    let expected: Vec<&str> = clip.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, expected, "{what}: skin joints");
    let ends = clip.joints.iter().filter(|j| j.end_site.is_some()).count();
    assert_eq!(nodes.len(), clip.joints.len() + ends, "{what}: nodes");
    let animation = &doc["animations"][0];
    let input = animation["samplers"][0]["input"].as_u64().expect("input") as usize;
    let end = doc["accessors"][input]["max"][0]
        .as_f64()
        .expect("max time");
    let duration = clip.frames as f64 * clip.frame_time;
    assert!(
        (end - duration).abs() <= 1e-6 * duration.max(1.0),
        "{what}: duration {end} s, clip {duration} s"
    );
    assert_eq!(
        doc["accessors"][input]["count"],
        json!(clip.frames + 1),
        "{what}"
    );
}

/// The format whose answer holds the lossless clip of an endpoint (the
/// JSON answer, which also takes `plot`; inspect's is its summary).
fn clip_format(endpoint: &str) -> Value {
    json!(if endpoint == "inspect" { "bvh" } else { "json" })
}

async fn model_id(app: &Router, training: &Value) -> String {
    let reply = send(
        app,
        Call::Json("/v1/analyze".into(), training.clone()).with(&[]),
    )
    .await;
    assert_eq!(
        reply.status,
        200,
        "{}",
        String::from_utf8_lossy(&reply.body)
    );
    let v: Value = serde_json::from_slice(&reply.body).expect("analysis");
    v["model_id"].as_str().expect("model id").to_string()
}

fn synthetic_training(base: WalkerParams) -> Value {
    let spec = LabelledWalkers {
        base,
        attributes: Vec::new(),
        variation: synth::WalkerVariation {
            seed: 3,
            period_spread_frames: 4.0,
            ..Default::default()
        },
    };
    common::walkers::analyze_body(&common::walkers::walker_texts(6, &spec))
}

/// The synthetic cases: (name, clip text, other clip, training, unit scale).
fn synthetic_cases() -> Vec<(&'static str, String, String, Value, f64)> {
    let bandai = WalkerParams {
        frames: 100,
        noise_deg: 0.2,
        ..WalkerParams::default()
    };
    let cmu = WalkerParams {
        frames: 400,
        noise_deg: 0.2,
        ..WalkerParams::cmu()
    };
    [("bandai", bandai, 0.01), ("cmu", cmu, CMU_UNIT_SCALE)]
        .into_iter()
        .map(|(name, p, scale)| {
            let text = bvh::write(&synth::walker(&p).expect("walker"));
            let other = WalkerParams {
                seed: 11,
                amplitude_scale: 1.2,
                ..p.clone()
            };
            let other = bvh::write(&synth::walker(&other).expect("walker"));
            (name, text, other, synthetic_training(p), scale)
        })
        .collect()
}

#[tokio::test]
async fn every_clip_endpoint_answers_gltf_and_glb_of_its_clip_with_the_report_in_extras() {
    let app = api::router(AppState::new(Config::default()));
    for (skeleton, text, other, training, scale) in synthetic_cases() {
        let id = model_id(&app, &training).await;
        let mut calls = endpoint_calls(&text, &other, &id);
        calls.push((
            "synth",
            Call::Get(format!("/v1/synth?skeleton={skeleton}&frames=90")),
        ));
        for (endpoint, call) in calls {
            let what = format!("{skeleton} {endpoint}");
            let json_reply = send(&app, call.with(&[("format", json!("json"))])).await;
            assert_eq!(
                json_reply.status,
                200,
                "{what}: {}",
                String::from_utf8_lossy(&json_reply.body)
            );
            let lossless = send(&app, call.with(&[("format", clip_format(endpoint))])).await;
            let clip = clip_of(&lossless);
            let scale = json!(scale);
            let glb = send(
                &app,
                call.with(&[("format", json!("glb")), ("unit_scale", scale.clone())]),
            )
            .await;
            assert_eq!(
                glb.status,
                200,
                "{what}: {}",
                String::from_utf8_lossy(&glb.body)
            );
            assert_eq!(glb.content_type, "model/gltf-binary", "{what}");
            let from_glb = glb_json(&glb.body);
            assert_matches_clip(&from_glb, &clip, &what);
            let gltf = send(
                &app,
                call.with(&[("format", json!("gltf")), ("unit_scale", scale)]),
            )
            .await;
            assert_eq!(gltf.content_type, "model/gltf+json", "{what}");
            let doc: Value = serde_json::from_slice(&gltf.body).expect("glTF JSON");
            assert_matches_clip(&doc, &clip, &what);
            let uri = doc["buffers"][0]["uri"].as_str().expect("embedded buffer");
            assert!(
                uri.starts_with("data:application/octet-stream;base64,"),
                "{what}"
            );
            // The same document apart from where the buffer lives.
            let mut without_uri = doc.clone();
            without_uri["buffers"][0]
                .as_object_mut()
                .expect("buffer")
                .remove("uri");
            assert_eq!(without_uri, from_glb, "{what}");
            if endpoint != "inspect" {
                let answer: Value = serde_json::from_slice(&json_reply.body).expect("JSON");
                assert_eq!(from_glb["extras"]["report"], answer["report"], "{what}");
                assert_eq!(from_glb["extras"].get("plot"), answer.get("plot"), "{what}");
            }
        }
    }
}

#[tokio::test]
async fn lossless_is_every_endpoints_default_and_portable_moves_every_joint_alike() {
    let app = api::router(AppState::new(Config::default()));
    let text = bvh::write(&synth::walker(&WalkerParams::default()).expect("walker"));
    let call = Call::Raw("/v1/loop?cycles=2&extract_cycle=true".into(), text.clone());
    let default = send(&app, call.with(&[("format", json!("bvh"))])).await;
    let lossless = send(
        &app,
        call.with(&[("format", json!("bvh")), ("bvh_form", json!("lossless"))]),
    )
    .await;
    assert_eq!(default.body, lossless.body);
    let portable = send(
        &app,
        call.with(&[("format", json!("bvh")), ("bvh_form", json!("portable"))]),
    )
    .await;
    let (a, b) = (clip_of(&lossless), clip_of(&portable));
    assert_ne!(a, b, "the Bandai skeleton's channels change");
    // Only the root's and the Hips' position channels stay (the Hips move).
    assert_eq!(
        b.channel_count(),
        a.channel_count() - 3 * (a.joints.len() - 2)
    );
    for (pa, pb) in motion::world_positions(&a)
        .iter()
        .zip(&motion::world_positions(&b))
    {
        for (x, y) in pa.iter().zip(pb) {
            assert_eq!(x, y);
        }
    }
    // The JSON field works as the query parameter does.
    let json_call = Call::Json("/v1/inspect".into(), json!({"bvh": text}));
    let inspect = send(
        &app,
        json_call.with(&[("format", json!("bvh")), ("bvh_form", json!("portable"))]),
    )
    .await;
    let input = bvh::parse(&text, &BvhLimits::default()).expect("walker parses");
    assert_eq!(clip_of(&inspect), bvh::portable(&input));
}

#[tokio::test]
async fn bad_output_options_are_refused_with_problems() {
    let app = api::router(AppState::new(Config::default()));
    let text = bvh::write(&synth::walker(&WalkerParams::default()).expect("walker"));
    for (query, status) in [
        ("format=glb&unit_scale=0", 422),
        ("format=glb&unit_scale=-1", 422),
        ("format=gltf&unit_scale=metres", 400),
        ("format=png", 400),
        ("bvh_form=compact", 400),
    ] {
        let reply = send(
            &app,
            Call::Raw(format!("/v1/inspect?{query}"), text.clone()).with(&[]),
        )
        .await;
        assert_eq!(
            reply.status,
            status,
            "{query}: {}",
            String::from_utf8_lossy(&reply.body)
        );
        assert_eq!(reply.content_type, "application/problem+json", "{query}");
    }
    let body = json!({"bvh": text, "format": "glb", "unit_scale": 0});
    let reply = send(&app, Call::Json("/v1/loop".into(), body).with(&[])).await;
    assert_eq!(reply.status, 422);
    let problem: Value = serde_json::from_slice(&reply.body).expect("problem");
    assert_eq!(problem["field"], "unit_scale");
}

#[tokio::test]
async fn a_four_cycle_loop_of_a_real_walk_as_glb_is_at_most_half_its_bvh() {
    let Some(root) = data_dir() else { return };
    let app = api::router(AppState::new(Config::default()));
    let walk = &clips_in(&root.join("walk"))[0];
    let text = std::fs::read_to_string(walk).expect("walk");
    let call = Call::Raw("/v1/loop?extract_cycle=true&cycles=4".into(), text);
    let bvh = send(&app, call.with(&[("format", json!("bvh"))])).await;
    let glb = send(&app, call.with(&[("format", json!("glb"))])).await;
    assert_eq!((bvh.status, glb.status), (200, 200));
    eprintln!(
        "{}: 4-cycle loop, BVH {} bytes, GLB {} bytes ({:.2})",
        file_name(walk),
        bvh.body.len(),
        glb.body.len(),
        glb.body.len() as f64 / bvh.body.len() as f64
    );
    assert!(2 * glb.body.len() <= bvh.body.len());
}

/// Five frames spread over a clip.
fn sample_frames(frames: usize) -> Vec<usize> {
    (0..5).map(|k| k * (frames - 1) / 4).collect()
}

/// The service's forward kinematics at the sample frames, in metres:
/// `[{frame, time, positions: {joint: [x, y, z]}}]`.
fn expected_poses(clip: &Bvh, scale: f64) -> Value {
    sample_frames(clip.frames)
        .into_iter()
        .map(|f| {
            let pose = motion::frame_pose(clip, f).expect("frame");
            let positions: serde_json::Map<String, Value> = clip
                .joints
                .iter()
                .zip(&pose.positions)
                .map(|(j, p)| (j.name.clone(), json!(p.map(|x| x * scale))))
                .collect();
            json!({"frame": f, "time": f as f64 * clip.frame_time, "positions": positions})
        })
        .collect()
}

/// Clips of one skeleton (name, BVH text), the training request of a model
/// of them and their metres per length unit.
struct ClipSet {
    name: String,
    clips: Vec<(String, String)>,
    training: Value,
    scale: f64,
}

/// Writes the fixtures of `scripts/gltf-check.sh` into `$GLTF_CHECK_DIR`:
/// `validate/*.glb|gltf` (every clip endpoint on the synthetic walker at
/// both skeletons and on every 25th real clip of each folder) and
/// `threejs/cases.json` with each case's GLB, portable BVH and the
/// service's forward kinematics at five frames.
#[tokio::test]
async fn writes_the_client_check_fixtures_when_asked() {
    let Some(dir) = std::env::var_os("GLTF_CHECK_DIR") else {
        eprintln!("skipped: GLTF_CHECK_DIR not set (scripts/gltf-check.sh sets it)");
        return;
    };
    let dir = Path::new(&dir);
    let validate = dir.join("validate");
    let three = dir.join("threejs");
    std::fs::create_dir_all(&validate).expect("mkdir");
    std::fs::create_dir_all(&three).expect("mkdir");
    let app = api::router(AppState::new(Config::default()));
    let mut sets = Vec::new();
    for (name, text, other, training, scale) in synthetic_cases() {
        sets.push(ClipSet {
            name: format!("synth-{name}"),
            clips: vec![(name.to_string(), text), (format!("{name}-other"), other)],
            training,
            scale,
        });
    }
    if let Some(root) = data_dir() {
        let mut real = Vec::new();
        for folder in ["walk", "run", "wave-right-hand"] {
            for path in clips_in(&root.join(folder)).iter().step_by(25) {
                let text = std::fs::read_to_string(path).expect("clip");
                real.push((file_name(path).trim_end_matches(".bvh").to_string(), text));
            }
        }
        let motions: Vec<Value> = real
            .iter()
            .map(|(name, text)| json!({"name": format!("{name}.bvh"), "bvh": text}))
            .collect();
        sets.push(ClipSet {
            name: "real".into(),
            clips: real,
            training: json!({"motions": motions}),
            scale: 0.01,
        });
    }
    let mut written = 0;
    let mut cases = Vec::new();
    for ClipSet {
        name: set,
        clips,
        training,
        scale,
    } in &sets
    {
        let id = model_id(&app, training).await;
        // Synthetic sets: the clip with its partner; real: each clip with the next.
        let pairs: Vec<usize> = if set.starts_with("synth") {
            vec![0]
        } else {
            (0..clips.len()).collect()
        };
        for k in pairs {
            let (name, text) = &clips[k];
            let other = &clips[(k + 1) % clips.len()].1;
            let mut calls = endpoint_calls(text, other, &id);
            if let Some(skeleton) = set.strip_prefix("synth-") {
                calls.push((
                    "synth",
                    Call::Get(format!("/v1/synth?skeleton={skeleton}&frames=90")),
                ));
            }
            for (endpoint, call) in calls {
                let lossless = send(&app, call.with(&[("format", clip_format(endpoint))])).await;
                if lossless.status != 200 {
                    // The endpoint refuses this clip whatever the format
                    // (a wave has no cycle for a walk model, say).
                    eprintln!("{set}/{name}/{endpoint}: {} without glTF", lossless.status);
                    continue;
                }
                for format in ["glb", "gltf"] {
                    let reply = send(
                        &app,
                        call.with(&[("format", json!(format)), ("unit_scale", json!(scale))]),
                    )
                    .await;
                    assert_eq!(reply.status, 200, "{set}/{name}/{endpoint} {format}");
                    std::fs::write(
                        validate.join(format!("{set}-{name}-{endpoint}.{format}")),
                        &reply.body,
                    )
                    .expect("write");
                    written += 1;
                }
            }
        }
        // The three.js cases: the first clip looped (4 cycles), and
        // retargeted onto the CMU-like skeleton, as GLB and as portable
        // BVH, and the service's forward kinematics of each. (Not onto the
        // Mixamo-like one: three.js's animation binding reserves `:`, so
        // BVHLoader's tracks for `mixamorig:` joints bind to nothing; its
        // GLB, whose node names GLTFLoader sanitises, plays right.)
        let (name, text) = &clips[0];
        let looped = Call::Raw("/v1/loop?extract_cycle=true&cycles=4".into(), text.clone());
        let cmu_rest = synth::walker(&WalkerParams {
            frames: 1,
            ..WalkerParams::cmu()
        })
        .expect("walker");
        let retargeted = Call::Json(
            "/v1/retarget".into(),
            json!({"bvh": text, "target": bvh::write(&cmu_rest)}),
        );
        for (kind, call, scale) in [
            ("loop", looped, *scale),
            ("retarget", retargeted, CMU_UNIT_SCALE),
        ] {
            let clip = clip_of(&send(&app, call.with(&[("format", json!("bvh"))])).await);
            let glb = send(
                &app,
                call.with(&[("format", json!("glb")), ("unit_scale", json!(scale))]),
            )
            .await;
            let portable = send(
                &app,
                call.with(&[("format", json!("bvh")), ("bvh_form", json!("portable"))]),
            )
            .await;
            let case = format!("{set}-{name}-{kind}");
            std::fs::write(three.join(format!("{case}.glb")), &glb.body).expect("write");
            std::fs::write(three.join(format!("{case}.bvh")), &portable.body).expect("write");
            // The control: the lossless form, which three.js misreads on a
            // skeleton with position channels on every joint (and reads right
            // on one with them on the root only).
            let lossless = bvh::write(&clip);
            std::fs::write(three.join(format!("{case}.lossless.bvh")), lossless).expect("write");
            cases.push(json!({
            "name": case,
            "glb": format!("{case}.glb"),
            "bvh": format!("{case}.bvh"),
            "lossless_bvh": format!("{case}.lossless.bvh"),
            "lossless_misread": clip.joints.iter().skip(1).any(|j| j.channels.iter().any(|c| c.is_position())),
            "unit_scale": scale,
            "frames": clip.frames,
            "frame_time": clip.frame_time,
            "samples": expected_poses(&clip, scale),
        }));
        }
    }
    std::fs::write(
        three.join("cases.json"),
        serde_json::to_vec_pretty(&cases).expect("JSON"),
    )
    .expect("write");
    eprintln!(
        "wrote {written} glTF answers and {} three.js cases to {}",
        cases.len(),
        dir.display()
    );
    assert!(written >= 2 * 7 * 2, "{written} answers");
}
