//! Characterisation: the SHA-256 of every endpoint's answer for a fixed set
//! of inputs, compared with `tests/characterisation.sha256`. Written before
//! the operations layer and the gait module were moved into their own
//! rooms, and kept: a change of any answer's bytes is either a bug or a
//! deliberate change that rewrites the file (`WRITE_CHARACTERISATION=1`)
//! and says so in its commit.
//!
//! Inputs: the synthetic walker on both skeletons (always) and, when
//! `MOTIONSMITH_DATA` is set, every 10th real clip of
//! `bandai-namco-2/{walk,run,wave-right-hand}` in name order. Entries of a
//! set that did not run (no data) are kept as they are in the file.

#[allow(dead_code)]
mod common;

use std::collections::BTreeMap;
use std::path::Path;

use axum::Router;
use axum::body::Body;
use axum::http::{Request, header};
use http_body_util::BodyExt;
use motionsmith::api::{self, AppState};
use motionsmith::config::Config;
use motionsmith::domain::bvh::{self, Axis};
use motionsmith::domain::synth::{self, FootModel, StyleShift, SynthMotion, WalkerParams};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};
use tower::ServiceExt;

use common::data::{clips_in, data_dir};

const HASH_FILE: &str = "tests/characterisation.sha256";

/// Answers by name: `status sha256`.
type Answers = BTreeMap<String, String>;

struct Recorder {
    app: Router,
    answers: Answers,
    prefix: String,
}

impl Recorder {
    fn new(prefix: &str) -> Self {
        Recorder {
            app: api::router(AppState::new(Config::default())),
            answers: Answers::new(),
            prefix: prefix.to_string(),
        }
    }

    async fn send(&mut self, name: &str, request: Request<Body>) -> Vec<u8> {
        let response = self
            .app
            .clone()
            .oneshot(request)
            .await
            .expect("the router answers");
        let status = response.status().as_u16();
        let body = response
            .into_body()
            .collect()
            .await
            .expect("the body collects")
            .to_bytes()
            .to_vec();
        let digest = Sha256::digest(&body);
        let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
        let key = format!("{}/{name}", self.prefix);
        assert!(
            !self.answers.contains_key(&key),
            "answer name used twice: {key}"
        );
        self.answers.insert(key, format!("{status} {hex}"));
        body
    }

    async fn post_json(&mut self, name: &str, uri: &str, body: &Value) -> Vec<u8> {
        let mut body = body.clone();
        if let Some(fields) = body.as_object_mut() {
            for (option, value) in without_ground(uri) {
                fields.insert(option.to_string(), json!(value));
            }
        }
        let request = Request::post(uri)
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from(serde_json::to_vec(&body).expect("JSON")))
            .expect("request");
        self.send(name, request).await
    }

    async fn post_raw(&mut self, name: &str, uri: &str, text: &str) -> Vec<u8> {
        let mut uri = uri.to_string();
        for (option, value) in without_ground(&uri) {
            let sep = if uri.contains('?') { '&' } else { '?' };
            uri = format!("{uri}{sep}{option}={value}");
        }
        let request = Request::post(uri)
            .header(header::CONTENT_TYPE, "text/plain")
            .body(Body::from(text.to_string()))
            .expect("request");
        self.send(name, request).await
    }

    async fn get(&mut self, name: &str, uri: &str) -> Vec<u8> {
        let request = Request::get(uri).body(Body::empty()).expect("request");
        self.send(name, request).await
    }
}

/// The options that switch ground contact off on `uri`'s endpoint (the
/// contact report and foot locking came after these answers were
/// recorded; switched off, every answer keeps its bytes).
fn without_ground(uri: &str) -> &'static [(&'static str, bool)] {
    let path = uri.split('?').next().unwrap_or(uri);
    match path {
        "/v1/extract-cycle" | "/v1/evaluate" => &[("contacts", false)],
        "/v1/loop" | "/v1/connect" | "/v1/blend" | "/v1/emphasize" => {
            &[("contacts", false), ("foot_lock", false)]
        }
        _ => &[],
    }
}

fn bvh_field(answer: &[u8]) -> String {
    let value: Value = serde_json::from_slice(answer).expect("a JSON answer");
    value["bvh"]
        .as_str()
        .unwrap_or_else(|| panic!("no bvh in {}", String::from_utf8_lossy(answer)))
        .to_string()
}

/// Every one-clip and two-clip operation on `clips` (each at least two
/// cycles long), named by `names`.
async fn clip_operations(r: &mut Recorder, names: &[String], clips: &[String]) {
    for (name, text) in names.iter().zip(clips) {
        r.post_raw(&format!("{name}/inspect"), "/v1/inspect", text)
            .await;
        r.post_raw(
            &format!("{name}/inspect-bvh"),
            "/v1/inspect?format=bvh",
            text,
        )
        .await;
        let cycle = r
            .post_json(
                &format!("{name}/extract-cycle"),
                "/v1/extract-cycle?curve=true",
                &json!({"bvh": text, "plot": true}),
            )
            .await;
        let cycle = bvh_field(&cycle);
        r.post_raw(
            &format!("{name}/extract-cycle-paper"),
            "/v1/extract-cycle?refine_cut=false&trim_end=false&balanced_start=false&energy_share=0.9",
            text,
        )
        .await;
        r.post_raw(
            &format!("{name}/loop-extract"),
            "/v1/loop?extract_cycle=true&cycles=2&plot=true",
            text,
        )
        .await;
        for method in ["auto", "lagrange", "spline", "inertialization", "none"] {
            r.post_json(
                &format!("{name}/loop-{method}"),
                "/v1/loop",
                &json!({"bvh": cycle, "method": method, "cycles": 3, "m": 4, "n": 2}),
            )
            .await;
        }
        r.post_raw(&format!("{name}/evaluate"), "/v1/evaluate", text)
            .await;
        r.post_json(
            &format!("{name}/evaluate-range"),
            "/v1/evaluate",
            &json!({"bvh": text, "start_frame": 3, "end_frame": 60}),
        )
        .await;
    }
    for k in 0..clips.len() {
        let (a, b) = (&clips[k], &clips[(k + 1) % clips.len()]);
        let name = &names[k];
        r.post_json(
            &format!("{name}/connect"),
            "/v1/connect",
            &json!({"first": a, "second": b, "plot": true}),
        )
        .await;
        r.post_json(
            &format!("{name}/connect-spline-heading"),
            "/v1/connect",
            &json!({"first": a, "second": b, "method": "spline", "match_heading": true, "max_m": 12}),
        )
        .await;
        r.post_json(
            &format!("{name}/blend"),
            "/v1/blend",
            // Recorded before blends aligned phases: alignment off keeps them.
            &json!({"motions": [{"bvh": a, "weight": 1.0}, {"bvh": b, "weight": 3.0}],
                    "align": "off"}),
        )
        .await;
        r.post_json(
            &format!("{name}/blend-average"),
            "/v1/blend",
            &json!({"motions": [{"bvh": a, "weight": 1.0}, {"bvh": b, "weight": 1.0}],
                    "rotation": "average", "frames": 40, "align": "off"}),
        )
        .await;
    }
}

/// analyze, the model cache, export, emphasize, score and the plots for a
/// training set; `probes` are clips scored and emphasised.
async fn gait_operations(r: &mut Recorder, training: Value, probes: &[String], attribute: &str) {
    let analysis = r.post_json("analyze", "/v1/analyze", &training).await;
    let analysis: Value = serde_json::from_slice(&analysis).expect("analysis JSON");
    let id = analysis["model_id"]
        .as_str()
        .unwrap_or_else(|| panic!("no model id: {analysis}"))
        .to_string();
    let export = r.get("export", &format!("/v1/models/{id}/export")).await;
    let model: Value = serde_json::from_slice(&export).expect("exported model");
    r.get("summary", &format!("/v1/models/{id}")).await;
    r.get("list", "/v1/models").await;
    for (name, query) in [
        ("scree", "scree.svg"),
        ("scores", "scores.svg"),
        ("scores-23", "scores.svg?x=2&y=3"),
        (
            "scores-attribute",
            &format!("scores.svg?attribute={attribute}"),
        ),
        ("importance", "importance.svg?component=2"),
        (
            "group-means",
            &format!("group-means.svg?attribute={attribute}"),
        ),
    ] {
        r.get(
            &format!("plot-{name}"),
            &format!("/v1/models/{id}/plots/{query}"),
        )
        .await;
    }
    let groups: Vec<String> = analysis["features"][attribute]["positive"]
        .as_str()
        .map(|g| vec![g.to_string()])
        .unwrap_or_default();
    let toward = groups.first().cloned().unwrap_or_default();
    r.post_json(
        "emphasize-mean",
        "/v1/emphasize",
        &json!({"model_id": id, "features": [{"attribute": attribute, "toward": toward, "amount": 2}], "cycles": 2}),
    )
    .await;
    for (k, probe) in probes.iter().enumerate() {
        r.post_json(
            &format!("emphasize-{k}"),
            "/v1/emphasize",
            &json!({"model_id": id, "bvh": probe,
                    "features": [{"attribute": attribute, "toward": toward, "amount": 3}],
                    "speed": 1.2, "cycles": 2}),
        )
        .await;
        r.post_json(
            &format!("emphasize-scale-{k}"),
            "/v1/emphasize",
            &json!({"model": model, "bvh": probe, "mode": "scale",
                    "components": [{"index": 2, "amount": 1.5}]}),
        )
        .await;
        r.post_json(
            &format!("score-{k}"),
            "/v1/score",
            &json!({"model_id": id, "bvh": probe}),
        )
        .await;
    }
    let euler = {
        let mut t = training.clone();
        t["representation"] = json!("euler");
        t["centering"] = json!("none");
        t["components"] = json!(4);
        t
    };
    r.post_json("analyze-euler-none", "/v1/analyze", &euler)
        .await;
}

/// Walker `i` of a labelled synthetic set: female on even i (arm shifts),
/// old on i % 4 < 2 (spine and knee shifts).
fn labelled_walker(i: usize) -> (String, Value) {
    let female = i.is_multiple_of(2);
    let old = i % 4 < 2;
    let mut styles = vec![StyleShift::new("Head", Axis::Y, (i % 5) as f64 * 0.5 - 1.0)];
    if female {
        styles.push(StyleShift::new("UpperArm_L", Axis::Z, 8.0));
        styles.push(StyleShift::new("UpperArm_R", Axis::Z, -8.0));
    }
    if old {
        styles.push(StyleShift::new("Spine", Axis::X, 7.0));
        styles.push(StyleShift::new("LowerLeg_R", Axis::X, 6.0));
    }
    let params = WalkerParams {
        period_frames: 30.0 + (i % 5) as f64,
        frames: 130,
        amplitude_scale: 0.92 + 0.02 * (i % 7) as f64,
        noise_deg: 0.2,
        seed: 700 + i as u64,
        styles,
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    };
    let text = bvh::write(&synth::walker(&params).expect("walker"));
    let labels = json!({
        "gender": if female { "female" } else { "male" },
        "age": if old { "old" } else { "young" },
    });
    (text, labels)
}

async fn synthetic_answers() -> Answers {
    let mut r = Recorder::new("synth");
    let bandai = WalkerParams {
        frames: 160,
        lead_in_frames: 20,
        noise_deg: 0.3,
        heading_deg: 170.0,
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    };
    let bandai_run = WalkerParams {
        motion: SynthMotion::Run,
        period_frames: 24.5,
        speed: 300.0,
        seed: 5,
        ..bandai.clone()
    };
    let cmu = WalkerParams {
        noise_deg: 0.2,
        feet: FootModel::Swinging,
        ..WalkerParams::cmu()
    };
    let cmu_wave = WalkerParams {
        motion: SynthMotion::WaveRightHand,
        period_frames: 100.0,
        seed: 9,
        feet: FootModel::Swinging,
        ..WalkerParams::cmu()
    };
    for (skeleton, clips) in [
        ("bandai", vec![bandai, bandai_run]),
        ("cmu", vec![cmu, cmu_wave]),
    ] {
        let names: Vec<String> = (0..clips.len()).map(|k| format!("{skeleton}{k}")).collect();
        let texts: Vec<String> = clips
            .iter()
            .map(|p| bvh::write(&synth::walker(p).expect("walker")))
            .collect();
        clip_operations(&mut r, &names, &texts).await;
    }
    for query in [
        "",
        "?skeleton=cmu",
        "?motion=run&seed=3&noise_deg=0.5",
        "?skeleton=cmu&motion=wave-right-hand&format=json",
    ] {
        // The answers recorded before planted feet: the swinging walker.
        let swinging = if query.is_empty() { "?" } else { "&" };
        r.get(
            &format!("synth{query}"),
            &format!("/v1/synth{query}{swinging}feet=swinging"),
        )
        .await;
    }
    let motions: Vec<Value> = (0..12)
        .map(|i| {
            let (bvh, labels) = labelled_walker(i);
            json!({"name": format!("w{i}.bvh"), "bvh": bvh, "labels": labels})
        })
        .collect();
    let probes = vec![labelled_walker(20).0, labelled_walker(23).0];
    gait_operations(&mut r, json!({"motions": motions}), &probes, "gender").await;
    r.answers
}

fn every_tenth(dir: &Path, action: &str) -> Vec<(String, String)> {
    clips_in(&dir.join(action))
        .iter()
        .step_by(10)
        .map(|p| {
            let name = p
                .file_stem()
                .expect("a name")
                .to_string_lossy()
                .into_owned();
            (name, std::fs::read_to_string(p).expect("a UTF-8 clip"))
        })
        .collect()
}

async fn real_answers(dir: &Path) -> Answers {
    let mut r = Recorder::new("real");
    let mut walks = Vec::new();
    for action in ["walk", "run", "wave-right-hand"] {
        let clips = every_tenth(dir, action);
        let (names, texts): (Vec<String>, Vec<String>) = clips.into_iter().unzip();
        clip_operations(&mut r, &names, &texts).await;
        if action == "walk" {
            walks = names.into_iter().zip(texts).collect();
        }
    }
    // The labels of the chosen walks, from the data's own table.
    let table = std::fs::read_to_string(dir.join("labels.csv")).expect("labels.csv");
    let mut header: Vec<String> = Vec::new();
    let mut labels: BTreeMap<String, Value> = BTreeMap::new();
    for (n, line) in table.lines().enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        if n == 0 {
            header = cells.iter().map(|c| c.to_string()).collect();
            continue;
        }
        let stem = Path::new(cells[0])
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut map = serde_json::Map::new();
        for (h, c) in header.iter().zip(&cells).skip(1) {
            if !c.is_empty() && h != "content" {
                map.insert(h.clone(), json!(c));
            }
        }
        labels.insert(stem, Value::Object(map));
    }
    let motions: Vec<Value> = walks
        .iter()
        .map(|(name, bvh)| json!({"name": format!("{name}.bvh"), "bvh": bvh, "labels": labels[name]}))
        .collect();
    let probes: Vec<String> = walks.iter().step_by(6).map(|(_, b)| b.clone()).collect();
    gait_operations(&mut r, json!({"motions": motions}), &probes, "style").await;
    r.answers
}

fn read_hash_file(path: &Path) -> Answers {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Answers::new();
    };
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (name, value) = l.split_once('\t').expect("`name<TAB>status sha256` lines");
            (name.to_string(), value.to_string())
        })
        .collect()
}

fn write_hash_file(path: &Path, answers: &Answers) {
    let mut text = String::from(
        "# SHA-256 of each answer of tests/characterisation.rs: name<TAB>status sha256\n",
    );
    for (name, value) in answers {
        text.push_str(&format!("{name}\t{value}\n"));
    }
    std::fs::write(path, text).expect("the hash file writes");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_answer_keeps_its_bytes() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(HASH_FILE);
    let recorded = read_hash_file(&path);
    let mut computed = synthetic_answers().await;
    let ran_real = match data_dir() {
        Some(dir) => {
            computed.extend(real_answers(&dir).await);
            true
        }
        None => {
            println!("skipped the real clips: MOTIONSMITH_DATA is not set");
            false
        }
    };
    let in_scope = |name: &str| ran_real || name.starts_with("synth/");
    if std::env::var_os("WRITE_CHARACTERISATION").is_some() {
        let mut all: Answers = recorded
            .into_iter()
            .filter(|(name, _)| !in_scope(name))
            .collect();
        all.extend(computed);
        write_hash_file(&path, &all);
        return;
    }
    let mut differences = Vec::new();
    for (name, value) in &computed {
        match recorded.get(name) {
            Some(old) if old == value => {}
            Some(old) => differences.push(format!("{name}: was {old}, now {value}")),
            None => differences.push(format!("{name}: new answer {value}")),
        }
    }
    for name in recorded.keys().filter(|n| in_scope(n)) {
        if !computed.contains_key(name) {
            differences.push(format!("{name}: no longer produced"));
        }
    }
    let failed = computed.values().filter(|v| !v.starts_with("200 ")).count();
    assert!(
        differences.is_empty(),
        "{} of {} answers differ from {HASH_FILE} (WRITE_CHARACTERISATION=1 rewrites it):\n{}",
        differences.len(),
        computed.len(),
        differences.join("\n")
    );
    println!(
        "{} answers unchanged ({failed} of them not 200)",
        computed.len()
    );
}
