//! The offline subcommands, run as the built binary, against the endpoints
//! through the router: the same input and options give the same bytes.

#[allow(dead_code)]
mod common;
#[allow(dead_code)]
#[path = "api/helpers.rs"]
mod helpers;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

use axum::http::StatusCode;
use clap::CommandFactory;
use motionsmith::domain::bvh;
use motionsmith::domain::synth::LabelledWalkers;
use serde_json::{Value, json};

use common::walkers::walker_texts;
use helpers::{app, get, post, post_json, post_raw};

const WALK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/walk.bvh");

/// Runs `motionsmith ARGS` with `stdin` as its input, without any
/// `MOTIONSMITH_*` settings from the environment.
fn run_with_stdin(args: &[&str], stdin: &[u8]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_motionsmith"));
    command
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (key, _) in std::env::vars() {
        if key.starts_with("MOTIONSMITH_") {
            command.env_remove(key);
        }
    }
    let mut child = command.spawn().expect("the binary starts");
    let mut pipe = child.stdin.take().expect("stdin is piped");
    // The child may exit before reading everything (a usage error): ignore
    // a broken pipe here, the exit status tells.
    let _ = pipe.write_all(stdin);
    drop(pipe);
    child.wait_with_output().expect("the binary finishes")
}

fn run(args: &[&str]) -> Output {
    run_with_stdin(args, b"")
}

/// The stdout of a successful run.
fn ok(args: &[&str]) -> Vec<u8> {
    let out = run(args);
    assert!(
        out.status.success(),
        "motionsmith {args:?} failed with {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// A fresh folder for one test's files.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("motionsmith-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp folder");
    dir
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temp path")
}

fn walk_text() -> String {
    std::fs::read_to_string(WALK).expect("fixture")
}

/// Walker `i` of the default labelled set (planted gender and age shifts,
/// as in the gait endpoint tests): BVH text and labels.
fn labelled(i: usize) -> &'static (String, Value) {
    static SET: OnceLock<Vec<(String, Value)>> = OnceLock::new();
    &SET.get_or_init(|| walker_texts(42, &LabelledWalkers::default()))[i]
}

fn walker(i: usize) -> String {
    labelled(i).0.clone()
}

fn label(i: usize, attribute: &str) -> &'static str {
    labelled(i).1[attribute].as_str().expect("a planted label")
}

/// The router's 200 answer to the synthetic walk posted raw to `path`.
async fn walk_answer(path: &str) -> Vec<u8> {
    let api = post_raw(&app(), path, walk_text()).await;
    assert_eq!(api.status, StatusCode::OK, "{path}: {}", api.text());
    api.body
}

#[tokio::test]
async fn loop_with_extract_cycle_is_byte_identical_to_the_endpoint() {
    let cli = ok(&[
        "loop",
        "--method",
        "spline",
        "--cycles",
        "2",
        "--extract-cycle",
        WALK,
    ]);
    let api = post_raw(
        &app(),
        "/v1/loop?format=bvh&method=spline&cycles=2&extract_cycle=true",
        walk_text(),
    )
    .await;
    assert_eq!(api.status, StatusCode::OK, "{}", api.text());
    assert!(cli.starts_with(b"HIERARCHY"));
    assert_eq!(cli, api.body);
    // The loop really has two cycles of the extracted one.
    let looped = bvh::parse(&String::from_utf8(cli).unwrap(), &Default::default()).unwrap();
    let cycle = ok(&["extract-cycle", WALK]);
    let cycle = bvh::parse(&String::from_utf8(cycle).unwrap(), &Default::default()).unwrap();
    assert_eq!(looped.frames, 2 * cycle.frames);
}

#[tokio::test]
async fn json_output_is_the_endpoints_json_answer() {
    let cli = ok(&["loop", "--extract-cycle", "--m", "4", "--json", WALK]);
    let api = post_raw(&app(), "/v1/loop?extract_cycle=true&m=4", walk_text()).await;
    assert_eq!(api.status, StatusCode::OK);
    assert_eq!(api.content_type(), "application/json");
    assert_eq!(cli, api.body);
    let answer: Value = serde_json::from_slice(&cli).expect("JSON");
    assert_eq!(answer["report"]["m"], 4);
    assert!(answer["bvh"].as_str().unwrap().starts_with("HIERARCHY"));

    // A JSON-only operation: evaluate with a frame range.
    let cli = ok(&["evaluate", "--start-frame", "10", "--end-frame", "90", WALK]);
    assert_eq!(
        cli,
        walk_answer("/v1/evaluate?start_frame=10&end_frame=90").await
    );

    // Boolean options with a value, and the curve in the report.
    let cli = ok(&[
        "extract-cycle",
        "--refine-cut=false",
        "--curve",
        "--json",
        WALK,
    ]);
    let api = post_raw(
        &app(),
        "/v1/extract-cycle?refine_cut=false&curve=true",
        walk_text(),
    )
    .await;
    assert_eq!(cli, api.body);
    let answer: Value = serde_json::from_slice(&cli).expect("JSON");
    assert!(
        answer["report"]["curve"]
            .as_array()
            .is_some_and(|c| c.len() > 10)
    );
}

#[tokio::test]
async fn a_cut_that_does_not_close_is_a_warning_on_stderr_and_in_the_report() {
    // No cut of a captured-like walk closes to a hundredth of a step.
    let args = [
        "extract-cycle",
        "--seam-ratio-limit",
        "0.01",
        "--json",
        WALK,
    ];
    let out = run(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let api = post_raw(
        &app(),
        "/v1/extract-cycle?seam_ratio_limit=0.01",
        walk_text(),
    )
    .await;
    assert_eq!(api.status, StatusCode::OK, "{}", api.text());
    assert_eq!(out.stdout, api.body);
    let answer: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let report = &answer["report"];
    let warning = &report["warnings"][0];
    assert_eq!(warning["code"], "seam-does-not-close");
    assert_eq!(warning["seam_ratio"], report["seam_ratio"]);
    assert_eq!(warning["limit"], 0.01);
    assert!(
        warning["channels"]
            .as_array()
            .is_some_and(|c| !c.is_empty())
    );
    let message = warning["message"].as_str().expect("a message");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end(), format!("warning: {message}"));
    assert!(report["closing_search"]["moved"].is_boolean());
    // At the default limit the walk's cut closes: nothing on stderr and no
    // warnings in the report.
    let calm = run(&["extract-cycle", "--json", WALK]);
    assert!(
        calm.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&calm.stderr)
    );
    let answer: Value = serde_json::from_slice(&calm.stdout).expect("JSON");
    assert!(answer["report"].get("warnings").is_none(), "{answer}");
}

#[tokio::test]
async fn plot_writes_the_endpoints_chart_to_a_file() {
    let dir = scratch("plot");
    let svg_path = dir.join("loop.svg");
    let cli = ok(&[
        "loop",
        "--extract-cycle",
        "--cycles",
        "3",
        "--plot",
        path_str(&svg_path),
        "--plot-channel",
        "Hips.Xrotation",
        "--json",
        WALK,
    ]);
    assert_eq!(
        cli,
        walk_answer("/v1/loop?extract_cycle=true&cycles=3&plot=true&plot_channel=Hips.Xrotation")
            .await
    );
    let answer: Value = serde_json::from_slice(&cli).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert_eq!(answer["plot"].as_str(), Some(svg.as_str()));
    let doc = roxmltree::Document::parse(&svg).expect("the chart is XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(svg.contains("Hips.Xrotation"));

    // Without --json the BVH goes to stdout and only the file holds the chart.
    let cycle_svg = dir.join("cycle.svg");
    let bvh_out = ok(&["extract-cycle", "--plot", path_str(&cycle_svg), WALK]);
    assert_eq!(bvh_out, ok(&["extract-cycle", WALK]));
    let svg = std::fs::read_to_string(&cycle_svg).unwrap();
    roxmltree::Document::parse(&svg).expect("the chart is XML");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn stdin_dash_reads_the_clip_from_standard_input() {
    let from_file = ok(&["loop", "--extract-cycle", "--method", "lagrange", WALK]);
    let out = run_with_stdin(
        &["loop", "--extract-cycle", "--method", "lagrange", "-"],
        walk_text().as_bytes(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.stdout, from_file);
    // Inspect through stdin: the JSON summary names the fixture's root.
    let out = run_with_stdin(&["inspect", "-"], walk_text().as_bytes());
    let summary: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(summary["root"], "joint_Root");
    assert_eq!(
        summary["frames"],
        bvh::parse(&walk_text(), &Default::default())
            .unwrap()
            .frames
    );
    // stdin can be read once only.
    let out = run(&["connect", "-", "-"]);
    assert_eq!(out.status.code(), Some(2));
}

#[tokio::test]
async fn connect_is_byte_identical_to_the_endpoint() {
    let dir = scratch("connect");
    let first = dir.join("first.bvh");
    let second = dir.join("second.bvh");
    std::fs::write(&first, walker(1)).unwrap();
    std::fs::write(&second, walker(2)).unwrap();
    let cli = ok(&[
        "connect",
        "--method",
        "inertialization",
        "--max-m",
        "12",
        "--match-heading",
        path_str(&first),
        path_str(&second),
    ]);
    let body = json!({
        "first": walker(1),
        "second": walker(2),
        "method": "inertialization",
        "max_m": 12,
        "match_heading": true,
    });
    let api = post_json(&app(), "/v1/connect?format=bvh", &body).await;
    assert_eq!(api.status, StatusCode::OK, "{}", api.text());
    assert_eq!(cli, api.body);
    let joined = bvh::parse(&String::from_utf8(cli).unwrap(), &Default::default()).unwrap();
    assert_eq!(joined.frames, 260);
    std::fs::remove_dir_all(dir).ok();
}

#[tokio::test]
async fn blend_and_inspect_bvh_are_byte_identical_to_the_endpoints() {
    let dir = scratch("blend");
    let a = dir.join("a.bvh");
    let b = dir.join("b.bvh");
    std::fs::write(&a, walker(3)).unwrap();
    std::fs::write(&b, walker(4)).unwrap();
    let cli = ok(&[
        "blend",
        "--weights",
        "0.25,0.75",
        "--rotation",
        "average",
        "--frames",
        "50",
        path_str(&a),
        path_str(&b),
    ]);
    let body = json!({
        "motions": [{"bvh": walker(3), "weight": 0.25}, {"bvh": walker(4), "weight": 0.75}],
        "rotation": "average",
        "frames": 50,
    });
    let api = post_json(&app(), "/v1/blend?format=bvh", &body).await;
    assert_eq!(api.status, StatusCode::OK, "{}", api.text());
    assert_eq!(cli, api.body);
    let blended = bvh::parse(&String::from_utf8(cli).unwrap(), &Default::default()).unwrap();
    assert_eq!(blended.frames, 50);
    // Equal weights by default; a weight count that does not fit is a usage error.
    let default = ok(&["blend", "--json", path_str(&a), path_str(&b)]);
    let report: Value = serde_json::from_slice(&default).unwrap();
    assert_eq!(report["report"]["weights"], json!([0.5, 0.5]));
    let out = run(&["blend", "--weights", "1", path_str(&a), path_str(&b)]);
    assert_eq!(out.status.code(), Some(2));

    let cli = ok(&["inspect", "--bvh", WALK]);
    let api = post_raw(&app(), "/v1/inspect?format=bvh", walk_text()).await;
    assert_eq!(cli, api.body);
    let cli = ok(&["inspect", WALK]);
    let api = post_raw(&app(), "/v1/inspect", walk_text()).await;
    assert_eq!(cli, api.body);
    std::fs::remove_dir_all(dir).ok();
}

#[tokio::test]
async fn glb_gltf_and_portable_output_are_the_endpoints_bytes() {
    let dir = scratch("gltf");
    // By flag, to stdout.
    let cli = ok(&[
        "loop",
        "--extract-cycle",
        "--format",
        "glb",
        "--unit-scale",
        "0.02",
        WALK,
    ]);
    assert_eq!(
        cli,
        walk_answer("/v1/loop?extract_cycle=true&format=glb&unit_scale=0.02").await
    );
    assert_eq!(&cli[..4], b"glTF");
    // By the output file's extension.
    let file = dir.join("cycle.gltf");
    ok(&["extract-cycle", "--output", path_str(&file), WALK]);
    let api = post_raw(&app(), "/v1/extract-cycle?format=gltf", walk_text()).await;
    assert_eq!(std::fs::read(&file).unwrap(), api.body);
    let file = dir.join("walk.glb");
    ok(&["inspect", "--output", path_str(&file), WALK]);
    let api = post_raw(&app(), "/v1/inspect?format=glb", walk_text()).await;
    assert_eq!(std::fs::read(&file).unwrap(), api.body);
    // The portable BVH.
    let cli = ok(&["inspect", "--format", "bvh", "--bvh-form", "portable", WALK]);
    let api = post_raw(
        &app(),
        "/v1/inspect?format=bvh&bvh_form=portable",
        walk_text(),
    )
    .await;
    assert_eq!(cli, api.body);
    // `--json` and another `--format` contradict each other: a usage error.
    let out = run(&["loop", "--json", "--format", "glb", WALK]);
    assert_eq!(out.status.code(), Some(2));
    let out = run(&["loop", "--format", "glb", "--unit-scale", "0", WALK]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(dir).ok();
}

#[tokio::test]
async fn analyze_exports_the_endpoints_model_and_emphasize_matches_the_endpoint() {
    let dir = scratch("gait");
    let boundary = "cli-boundary";
    let mut multipart = String::new();
    let mut csv = String::from("file,gender,age\n");
    for i in 0..12 {
        let name = format!("w{i:02}.bvh");
        std::fs::write(dir.join(&name), walker(i)).unwrap();
        multipart.push_str(&format!(
            "--{boundary}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"{name}\"\r\n\r\n{}\r\n",
            walker(i)
        ));
        csv.push_str(&format!(
            "walk/{name},{},{}\n",
            label(i, "gender"),
            label(i, "age")
        ));
    }
    multipart.push_str(&format!(
        "--{boundary}\r\nContent-Disposition: form-data; name=\"labels\"; filename=\"labels.csv\"\r\n\r\n{csv}\r\n--{boundary}--\r\n"
    ));
    std::fs::write(dir.join("labels.csv"), &csv).unwrap();

    // The folder form: every .bvh in it, labelled by its labels.csv.
    let model_path = dir.join("model.json");
    let report_path = dir.join("analysis.json");
    ok(&[
        "analyze",
        "--components",
        "8",
        "--output",
        path_str(&model_path),
        "--report",
        path_str(&report_path),
        path_str(&dir),
    ]);
    let model_bytes = std::fs::read(&model_path).unwrap();

    let app = app();
    let analysis = post(
        &app,
        "/v1/analyze?components=8",
        &format!("multipart/form-data; boundary={boundary}"),
        multipart,
    )
    .await;
    assert_eq!(analysis.status, StatusCode::OK, "{}", analysis.text());
    let analysis_json: Value = analysis.json();
    let id = analysis_json["model_id"].as_str().expect("model id");
    let export = get(&app, &format!("/v1/models/{id}/export")).await;
    assert_eq!(export.status, StatusCode::OK);
    assert_eq!(
        model_bytes, export.body,
        "analyze writes the exported model"
    );
    assert_eq!(std::fs::read(&report_path).unwrap(), analysis.body);
    assert!(
        analysis_json["features"]["gender"]["axis_auc"]
            .as_f64()
            .unwrap()
            >= 0.95
    );

    // Files and --labels name the same set: the same model.
    let files: Vec<String> = (0..12)
        .map(|i| path_str(&dir.join(format!("w{i:02}.bvh"))).to_string())
        .collect();
    let labels = path_str(&dir.join("labels.csv")).to_string();
    let mut args = vec!["analyze", "--components", "8", "--labels", labels.as_str()];
    args.extend(files.iter().map(String::as_str));
    assert_eq!(ok(&args), model_bytes);

    let input = dir.join("input.bvh");
    std::fs::write(&input, walker(41)).unwrap();
    let cli = ok(&[
        "emphasize",
        "--model",
        path_str(&model_path),
        "--features",
        "gender:female:3",
        "--cycles",
        "2",
        path_str(&input),
    ]);
    let model: Value = serde_json::from_slice(&model_bytes).unwrap();
    let body = json!({
        "model": model,
        "bvh": walker(41),
        "features": [{"attribute": "gender", "toward": "female", "amount": 3}],
        "cycles": 2,
    });
    let api = post_json(&app, "/v1/emphasize?format=bvh", &body).await;
    assert_eq!(api.status, StatusCode::OK, "{}", api.text());
    assert_eq!(cli, api.body);
    assert_ne!(cli, walker(41).into_bytes(), "the clip was changed");

    // Score: the same JSON as the endpoint.
    let cli = ok(&["score", "--model", path_str(&model_path), path_str(&input)]);
    let api = post_json(
        &app,
        "/v1/score",
        &json!({"model": model, "bvh": walker(41)}),
    )
    .await;
    assert_eq!(api.status, StatusCode::OK, "{}", api.text());
    assert_eq!(cli, api.body);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn malformed_bvh_fails_with_line_and_column_and_no_panic() {
    let text = walk_text();
    // Break one number in the motion section.
    let at = text.find("MOTION").expect("motion section");
    let line_at = at + text[at..].find("Frame Time").unwrap();
    let values_at = line_at + text[line_at..].find('\n').unwrap() + 1;
    let broken = format!("{}1.5.3{}", &text[..values_at], &text[values_at + 1..]);
    let (line, column) = helpers::position_at(&broken, values_at);

    let out = run_with_stdin(&["loop", "-"], broken.as_bytes());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty());
    assert!(stderr.contains("Bad Request"), "{stderr}");
    assert!(
        stderr.contains(&format!("line {line}, column {column}")),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("<stdin>:{line}:{column}")),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");

    // The second clip of a connect is named by its path.
    let dir = scratch("malformed");
    let bad = dir.join("bad.bvh");
    std::fs::write(&bad, &broken).unwrap();
    let out = run(&["connect", WALK, path_str(&bad)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("second: line"), "{stderr}");
    assert!(
        stderr.contains(&format!("{}:{line}:{column}", path_str(&bad))),
        "{stderr}"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn usage_input_and_file_errors_have_distinct_exit_codes() {
    let usage = run(&["loop", "--method", "sideways", WALK]);
    assert_eq!(usage.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&usage.stderr).contains("spline"));
    let missing = run(&["loop", "/nonexistent/walk.bvh"]);
    assert_eq!(missing.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/walk.bvh"));
    // Too many loop cycles: the endpoint's 422 with its detail.
    let refused = run(&["loop", "--cycles", "5000", WALK]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("Unprocessable Entity"), "{stderr}");
    assert!(stderr.contains("`cycles` is 5000"), "{stderr}");
}

/// Every JSON option of an endpoint has a flag of the same name in kebab
/// case (the clip inputs are positional arguments instead).
#[test]
fn flags_mirror_the_endpoints_json_options() {
    let api = motionsmith::api::openapi();
    let schemas = &api.components.as_ref().expect("components").schemas;
    let all = serde_json::to_value(schemas).expect("schemas JSON");
    let properties = |schema: &str| -> Vec<String> {
        let mut names = Vec::new();
        collect_properties(&all[schema], &all, &mut names);
        names
    };
    let cli = motionsmith::cli::command::Cli::command();
    let cases = [
        ("extract-cycle", "CycleRequest", &["bvh"][..]),
        ("loop", "LoopRequest", &["bvh"]),
        ("connect", "ConnectRequest", &["first", "second"]),
        ("blend", "BlendRequest", &["motions"]),
        ("evaluate", "EvaluateRequest", &["bvh"]),
        ("analyze", "AnalyzeRequest", &["motions"]),
        ("emphasize", "EmphasizeBody", &["bvh", "model_id"]),
        ("score", "ScoreBody", &["bvh", "model_id"]),
        ("mirror", "MirrorRequest", &["bvh"]),
        ("skeleton-map", "SkeletonMapBody", &["bvh"]),
        ("retarget", "RetargetBody", &["bvh"]),
        ("variations", "VariationsBody", &["model_id"]),
    ];
    for (subcommand, schema, positional) in cases {
        let command = cli
            .find_subcommand(subcommand)
            .unwrap_or_else(|| panic!("`{subcommand}` exists"));
        let flags: Vec<&str> = command
            .get_arguments()
            .filter_map(|a| a.get_long())
            .collect();
        let fields = properties(schema);
        assert!(!fields.is_empty(), "{schema} has properties");
        // And the other way: every flag is an option of the operation, or
        // one of the CLI's own (files, output, parser limits).
        for flag in &flags {
            let field = flag.replace('-', "_");
            assert!(
                fields.contains(&field) || CLI_ONLY_FLAGS.contains(flag),
                "`motionsmith {subcommand} --{flag}` is no {schema} field"
            );
        }
        for field in fields {
            if positional.contains(&field.as_str()) {
                continue;
            }
            let flag = field.replace('_', "-");
            assert!(
                flags.contains(&flag.as_str()),
                "`motionsmith {subcommand}` has no --{flag} for the {schema} field `{field}`"
            );
        }
    }
}

/// Flags of the offline subcommands that are no request field: where the
/// answer goes, the files read besides the clips, the parser limits, and
/// blend's weights (each clip's `weight` in the request).
const CLI_ONLY_FLAGS: [&str; 10] = [
    "json",
    "output",
    "report",
    "labels",
    "model",
    "weights",
    "max-frames",
    "max-joints",
    "max-depth",
    "max-token-bytes",
];

/// Property names of a schema, through `allOf` and `$ref` (flattened
/// option structs).
fn collect_properties(schema: &Value, all: &Value, out: &mut Vec<String>) {
    if let Some(name) = schema
        .get("$ref")
        .and_then(Value::as_str)
        .and_then(|r| r.strip_prefix("#/components/schemas/"))
    {
        collect_properties(&all[name], all, out);
    }
    if let Some(props) = schema.get("properties").and_then(Value::as_object) {
        out.extend(props.keys().cloned());
    }
    for key in ["allOf", "oneOf", "anyOf"] {
        for part in schema
            .get(key)
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            collect_properties(part, all, out);
        }
    }
}

/// Writes walkers `0..count` into `dir/walk/` and returns that folder; with
/// `labels`, a `labels.csv` keyed `walk/<file>` goes in `dir` (the layout
/// of the Bandai Namco set: one table above the action folders).
fn walk_folder(dir: &Path, count: usize, labels: bool) -> PathBuf {
    let walk = dir.join("walk");
    std::fs::create_dir_all(&walk).unwrap();
    let mut csv = String::from("file,content,gender,age\n");
    for i in 0..count {
        let name = format!("w{i:02}.bvh");
        std::fs::write(walk.join(&name), walker(i)).unwrap();
        csv.push_str(&format!(
            "walk/{name},walk,{},{}\n",
            label(i, "gender"),
            label(i, "age")
        ));
    }
    if labels {
        std::fs::write(dir.join("labels.csv"), csv).unwrap();
    }
    walk
}

/// The attributes an exported model has features for.
fn attributes(model: &[u8]) -> Vec<String> {
    let model: Value = serde_json::from_slice(model).expect("model JSON");
    let mut names: Vec<String> = model["features"]
        .as_array()
        .expect("features")
        .iter()
        .map(|f| f["attribute"].as_str().expect("attribute").to_string())
        .collect();
    names.sort();
    names
}

#[test]
fn analyze_finds_a_folders_labels_in_its_parent() {
    let dir = scratch("parent-labels");
    let walk = walk_folder(&dir, 12, true);
    let out = run(&["analyze", "--components", "8", path_str(&walk)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    assert_eq!(attributes(&out.stdout), ["age", "gender"]);
    // The same table given by hand: the same model.
    let labels = dir.join("labels.csv");
    let by_hand = ok(&[
        "analyze",
        "--components",
        "8",
        "--labels",
        path_str(&labels),
        path_str(&walk),
    ]);
    assert_eq!(by_hand, out.stdout);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn analyze_without_labels_warns_and_emphasize_says_how_to_add_them() {
    let dir = scratch("no-labels");
    let walk = walk_folder(&dir, 6, false);
    let report = dir.join("analysis.json");
    let model = dir.join("model.json");
    let out = run(&[
        "analyze",
        "--report",
        path_str(&report),
        "-o",
        path_str(&model),
        path_str(&walk),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("warning: no labels.csv in"), "{stderr}");
    assert!(stderr.contains("no clip has labels"), "{stderr}");
    assert!(attributes(&std::fs::read(&model).unwrap()).is_empty());
    let analysis: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let warnings = analysis["warnings"].as_array().expect("warnings");
    assert!(
        warnings[0].as_str().unwrap().contains("no clip has labels"),
        "{warnings:?}"
    );

    let refused = run(&[
        "emphasize",
        "--model",
        path_str(&model),
        "--features",
        "age:old:2",
    ]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("the model has no attribute `age`; it has no attributes at all"),
        "{stderr}"
    );
    assert!(stderr.contains("labels.csv"), "{stderr}");
    std::fs::remove_dir_all(dir).ok();
}

/// The real set, when present: `analyze .../bandai-namco-2/walk` labels the
/// clips from the table one folder up.
#[test]
fn analyze_of_the_bandai_walk_folder_has_every_labelled_attribute() {
    let Ok(data) = std::env::var("MOTIONSMITH_DATA") else {
        println!("skipped: MOTIONSMITH_DATA is not set");
        return;
    };
    let walk = Path::new(&data).join("bandai-namco-2/walk");
    if !walk.is_dir() {
        println!("skipped: no {}", walk.display());
        return;
    }
    let out = run(&["analyze", path_str(&walk)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    assert_eq!(
        attributes(&out.stdout),
        ["age", "energy", "gender", "style"]
    );
}

#[tokio::test]
async fn variations_writes_the_endpoints_walks() {
    let dir = scratch("variations");
    let walk = walk_folder(&dir, 12, true);
    let model_path = dir.join("model.json");
    ok(&[
        "analyze",
        "--components",
        "8",
        "--output",
        path_str(&model_path),
        path_str(&walk),
    ]);
    let args = [
        "variations",
        "--model",
        path_str(&model_path),
        "--count",
        "3",
        "--seed",
        "5",
        "--cycles",
        "2",
        "--features",
        "gender:female:1:0.5",
    ];
    let cli = ok(&args);
    let model: Value = serde_json::from_slice(&std::fs::read(&model_path).unwrap()).unwrap();
    let body = json!({
        "model": model,
        "count": 3,
        "seed": 5,
        "cycles": 2,
        "features": [{"attribute": "gender", "toward": "female", "amount": 1, "spread": 0.5}],
    });
    let api = post_json(&app(), "/v1/variations", &body).await;
    assert_eq!(api.status, StatusCode::OK, "{}", api.text());
    assert_eq!(cli, api.body);

    // Into a folder: one BVH file per walk, the answer's texts.
    let out = dir.join("walkers");
    let reports = dir.join("reports.json");
    let mut to_files = args.to_vec();
    to_files.extend(["--output", path_str(&out), "--report", path_str(&reports)]);
    assert!(ok(&to_files).is_empty());
    let answer: Value = api.json();
    let walks = answer["variations"].as_array().expect("variations");
    for (i, v) in walks.iter().enumerate() {
        let file = std::fs::read_to_string(out.join(format!("variation-{i:03}.bvh"))).unwrap();
        assert_eq!(file, v["bvh"].as_str().expect("bvh"));
    }
    let written: Value = serde_json::from_slice(&std::fs::read(&reports).unwrap()).unwrap();
    let expected: Vec<&Value> = walks.iter().map(|v| &v["report"]).collect();
    assert_eq!(written, json!(expected));
    std::fs::remove_dir_all(dir).ok();
}
