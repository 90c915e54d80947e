//! `GET /v1/models/{id}/plots/*.svg` and the `plot` option of
//! extract-cycle, loop and connect through the router: valid SVG with the
//! expected series, markers and labelled axes (for a model trained on
//! synthetic walkers, and for synthetic clips), 404 for unknown models and
//! plot kinds, 4xx for parameters that cannot be satisfied. With
//! `WRITE_PLOTS=1` the examples under `docs/plots/` are rewritten; without,
//! the committed ones must be exactly what the code draws.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use axum::Router;
use motionsmith::api::{self, AppState};
use motionsmith::config::Config;
use motionsmith::domain::bvh::{Axis, Bvh};
use motionsmith::domain::cycle::{self, CycleOptions, CycleReport};
use motionsmith::domain::edit::{ConnectOptions, LoopOptions, connect, loop_clip};
use motionsmith::domain::gait::{
    self, CycleMode, FeatureParams, GaitModel, Representation, TrainingClip, TrainingOptions,
};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::plot;
use motionsmith::domain::synth::{
    self, FootModel, LabelledWalkers, PlantedAttribute, StyleShift, SynthMotion, WalkerParams,
    WalkerVariation,
};

use crate::helpers::get;

const CLIPS: usize = 16;

/// Sixteen one-cycle walkers, half of them `female` with a planted arm
/// shift, half of them `old` with a planted spine lean.
fn model() -> &'static (String, Arc<GaitModel>) {
    static MODEL: OnceLock<(String, Arc<GaitModel>)> = OnceLock::new();
    MODEL.get_or_init(|| {
        let spec = LabelledWalkers {
            base: WalkerParams {
                frames: 32,
                period_frames: 32.0,
                amplitude_scale: 0.9,
                seed: 0,
                // The committed examples were drawn from the swinging walker.
                feet: FootModel::Swinging,
                ..WalkerParams::default()
            },
            attributes: vec![
                PlantedAttribute::new(
                    "gender",
                    "female",
                    vec![StyleShift::new("UpperArm_L", Axis::Z, 8.0)],
                    "male",
                ),
                PlantedAttribute::new(
                    "age",
                    "old",
                    vec![StyleShift::new("Spine", Axis::X, 6.0)],
                    "young",
                ),
            ],
            variation: WalkerVariation {
                seed: 11,
                offsets: vec![StyleShift::new("LowerLeg_R", Axis::X, 2.0)],
                amplitude_spread: 0.2,
                ..WalkerVariation::default()
            },
        };
        let clips: Vec<TrainingClip> = synth::labelled_walkers(CLIPS, &spec)
            .expect("walkers")
            .into_iter()
            .enumerate()
            .map(|(i, w)| TrainingClip {
                name: format!("walker-{i:02}"),
                bvh: w.clip,
                labels: w.labels,
            })
            .collect();
        let options = TrainingOptions {
            cycle: CycleMode::Whole,
            representation: Representation::Euler,
            ..TrainingOptions::default()
        };
        let id = gait::model_id(&clips, &options);
        let model =
            gait::train(&clips, &options, &FeatureParams::default(), &Never).expect("trains");
        (id, Arc::new(model))
    })
}

fn app_with_model() -> (Router, String, Arc<GaitModel>) {
    let (id, model) = model().clone();
    let state = AppState::new(Config::default());
    state
        .models
        .insert(&id, model.clone())
        .expect("fits the cache");
    (api::router(state), id, model)
}

/// Series names and axis labels of an SVG answer, after checking that it
/// is XML with an `svg` root.
fn read_svg(text: &str) -> (Vec<String>, Vec<String>) {
    let doc = roxmltree::Document::parse(text).expect("the answer is XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let class = |n: &roxmltree::Node| n.attribute("class").unwrap_or("").to_string();
    let series = root
        .descendants()
        .filter(|n| n.has_tag_name("g") && class(n).starts_with("series"))
        .map(|n| n.attribute("data-name").unwrap_or("").to_string())
        .collect();
    let axes = root
        .descendants()
        .filter(|n| n.has_tag_name("text") && class(n) == "axis-label")
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    (series, axes)
}

/// The SVG text of `plot` (file name and query) of model `id`, checked to
/// be a 200 SVG answer.
async fn model_plot(app: &Router, id: &str, plot: &str) -> String {
    let a = get(app, &format!("/v1/models/{id}/plots/{plot}")).await;
    assert_eq!(a.status, 200, "{plot}: {}", a.text());
    assert_eq!(a.content_type(), "image/svg+xml");
    a.text()
}

#[tokio::test]
async fn scree_plot_is_svg_with_bars_and_a_cumulative_line() {
    let (app, id, _) = app_with_model();
    let (series, axes) = read_svg(&model_plot(&app, &id, "scree.svg").await);
    assert_eq!(series, vec!["per component", "cumulative"]);
    assert_eq!(axes, vec!["explained variance (%)", "principal component"]);
}

#[tokio::test]
async fn scores_plot_has_one_point_per_training_clip() {
    let (app, id, _) = app_with_model();
    let text = model_plot(&app, &id, "scores.svg?x=2&y=3").await;
    let (series, axes) = read_svg(&text);
    assert_eq!(series.len(), 1);
    assert_eq!(text.matches("<circle").count(), CLIPS);
    assert_eq!(
        axes,
        vec!["component 3 score (degrees)", "component 2 score (degrees)"]
    );
}

/// Legend entries (text next to each swatch) of an SVG answer.
fn legend(text: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(text).expect("the answer is XML");
    doc.descendants()
        .filter(|n| n.has_tag_name("g") && n.attribute("class") == Some("legend"))
        .flat_map(|g| g.children().filter(|n| n.has_tag_name("text")))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect()
}

/// `count` of each series group of an SVG chart, by series name.
fn per_series(text: &str, count: impl Fn(roxmltree::Node) -> usize) -> BTreeMap<String, usize> {
    let doc = roxmltree::Document::parse(text).expect("the answer is XML");
    doc.descendants()
        .filter(|n| {
            n.has_tag_name("g")
                && n.attribute("class")
                    .is_some_and(|c| c.starts_with("series"))
        })
        .map(|g| (g.attribute("data-name").unwrap_or("").to_string(), count(g)))
        .collect()
}

/// Points drawn in each series, by series name.
fn points_per_series(text: &str) -> BTreeMap<String, usize> {
    per_series(text, |g| {
        g.children().filter(|n| n.has_tag_name("circle")).count()
    })
}

#[tokio::test]
async fn scores_plot_is_coloured_by_the_stored_clip_labels() {
    let (app, id, _) = app_with_model();
    let text = model_plot(&app, &id, "scores.svg?attribute=gender").await;
    let (series, _) = read_svg(&text);
    assert_eq!(series, vec!["female", "male"]);
    assert_eq!(legend(&text), vec!["female", "male"]);
    // Even-numbered walkers are female: half the clips in each group.
    let counts = points_per_series(&text);
    assert_eq!(counts["female"], CLIPS / 2);
    assert_eq!(counts["male"], CLIPS / 2);
    // The same chart drawn from the labels this test trained with: the
    // stored labels follow the clips, not just their count.
    let (_, model) = model();
    let gender: Vec<Option<String>> = (0..CLIPS)
        .map(|i| Some(if i % 2 == 0 { "female" } else { "male" }.to_string()))
        .collect();
    let expected = plot::model::scores(model, 1, 2, Some(("gender", &gender))).expect("scores");
    assert_eq!(text, expected);
}

#[tokio::test]
async fn scores_plot_puts_clips_without_the_label_last_and_old_models_refuse() {
    let (_, model) = model();
    // Clip 0 loses its gender label: a third, unlabelled series.
    let mut partly = (**model).clone();
    partly.clip_labels[0].remove("gender");
    let mut old = (**model).clone();
    old.clip_labels.clear();
    let state = AppState::new(Config::default());
    state
        .models
        .insert("partly", Arc::new(partly))
        .expect("fits");
    state.models.insert("old", Arc::new(old)).expect("fits");
    let app = api::router(state);
    let a = get(&app, "/v1/models/partly/plots/scores.svg?attribute=gender").await;
    assert_eq!(a.status, 200, "{}", a.text());
    let text = a.text();
    assert_eq!(legend(&text), vec!["female", "male", plot::UNLABELLED]);
    let counts = points_per_series(&text);
    assert_eq!(counts["female"], CLIPS / 2 - 1);
    assert_eq!(counts[plot::UNLABELLED], 1);
    let a = get(&app, "/v1/models/old/plots/scores.svg?attribute=gender").await;
    assert_eq!(a.status, 422);
    assert_eq!(a.problem().type_, "/problems/plots/no-clip-labels");
    // Without `attribute` the old model still plots.
    let a = get(&app, "/v1/models/old/plots/scores.svg").await;
    assert_eq!(a.status, 200);
}

#[tokio::test]
async fn importance_plot_has_one_bar_per_joint_axis() {
    let (app, id, model) = app_with_model();
    let text = model_plot(&app, &id, "importance.svg?component=2").await;
    let (series, axes) = read_svg(&text);
    assert_eq!(series, vec!["component 2"]);
    assert_eq!(axes, vec!["share of the component (%)", "joint axis"]);
    // One bar per variable plus the legend swatch.
    assert_eq!(text.matches("<rect x").count(), model.variables.len() + 1);
}

#[tokio::test]
async fn group_means_plot_has_one_curve_per_group() {
    let (app, id, _) = app_with_model();
    let plot = "group-means.svg?attribute=gender&channel=UpperArm_L.Zrotation";
    let (series, axes) = read_svg(&model_plot(&app, &id, plot).await);
    assert_eq!(series, vec!["female", "male"]);
    assert_eq!(axes, vec!["UpperArm_L.Zrotation (degrees)", "cycle (%)"]);
    let age = model_plot(&app, &id, "group-means.svg?attribute=age").await;
    assert_eq!(read_svg(&age).0, vec!["old", "young"]);
}

#[tokio::test]
async fn unknown_models_and_plot_kinds_are_404_problems() {
    let (app, id, _) = app_with_model();
    let a = get(&app, "/v1/models/0123abcd/plots/scree.svg").await;
    assert_eq!(a.status, 404);
    assert_eq!(a.problem().type_, "/problems/models/unknown");
    let a = get(&app, &format!("/v1/models/{id}/plots/violin.svg")).await;
    assert_eq!(a.status, 404);
    a.problem();
}

#[tokio::test]
async fn parameters_the_model_cannot_satisfy_are_422_and_malformed_ones_400() {
    let (app, id, model) = app_with_model();
    let k = model.pca.n_components();
    let cases = [
        (
            format!("importance.svg?component={}", k + 1),
            422,
            "plots/no-component",
        ),
        (
            "importance.svg?component=0".to_string(),
            422,
            "plots/no-component",
        ),
        ("scores.svg?x=1&y=99".to_string(), 422, "plots/no-component"),
        (
            "scores.svg?attribute=shoe-size".to_string(),
            422,
            "plots/no-attribute",
        ),
        (
            "group-means.svg?attribute=shoe-size".to_string(),
            422,
            "plots/no-attribute",
        ),
        (
            "group-means.svg?channel=Nose.Xrotation".to_string(),
            422,
            "plots/no-channel",
        ),
        ("importance.svg?component=two".to_string(), 400, "query"),
        ("scores.svg?x=-1".to_string(), 400, "query"),
    ];
    for (path, status, slug) in cases {
        let a = get(&app, &format!("/v1/models/{id}/plots/{path}")).await;
        assert_eq!(a.status.as_u16(), status, "{path}: {}", a.text());
        assert_eq!(a.problem().type_, format!("/problems/{slug}"), "{path}");
    }
}

/// Writes one example of each plot kind under `docs/plots/` (for the
/// README) when `WRITE_PLOTS=1`; otherwise checks that the committed ones
/// are exactly what the code draws now.
#[tokio::test]
async fn documentation_examples_are_valid_svg() {
    let (app, id, _) = app_with_model();
    let mut files: Vec<(&str, String)> = Vec::new();
    for (name, query) in [
        ("scree", ""),
        ("importance", "?component=2"),
        ("group-means", "?attribute=gender"),
        ("scores", "?attribute=gender"),
    ] {
        let a = get(&app, &format!("/v1/models/{id}/plots/{name}.svg{query}")).await;
        assert_eq!(a.status, 200);
        files.push((name, a.text()));
    }
    files.extend(edit_examples());
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/plots");
    let write = std::env::var_os("WRITE_PLOTS").is_some_and(|v| v == "1");
    for (name, text) in &files {
        let path = dir.join(format!("{name}.svg"));
        if write {
            std::fs::create_dir_all(&dir).expect("docs/plots is writable");
            std::fs::write(&path, text).expect("writes the example");
        }
        let committed = std::fs::read_to_string(&path)
            .unwrap_or_else(|_| panic!("{} is missing: run with WRITE_PLOTS=1", path.display()));
        assert!(!read_svg(&committed).0.is_empty(), "{name} has no series");
        assert!(
            committed == *text,
            "{} is out of date: rerun with WRITE_PLOTS=1",
            path.display()
        );
    }
}

/// A 240-frame walk after a 40-frame standing lead-in, with noise.
fn walk_from_a_stand() -> Bvh {
    synth::walker(&WalkerParams {
        frames: 240,
        lead_in_frames: 40,
        noise_deg: 0.3,
        // The committed examples were drawn from the swinging walker.
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    })
    .expect("walker")
}

/// The cycle of `walk` and its report with the autocorrelation curve.
fn cycle_with_curve(walk: &Bvh) -> (Bvh, CycleReport) {
    let options = CycleOptions {
        include_curve: true,
        ..CycleOptions::default()
    };
    cycle::extract_cycle(walk, &options, &Never).expect("a cycle")
}

/// The autocorrelation of a walk from a stand, and a loop and a connect of
/// synthetic walks, the way the clip endpoints' `plot` option draws them.
fn edit_examples() -> Vec<(&'static str, String)> {
    let walk = walk_from_a_stand();
    let (one, report) = cycle_with_curve(&walk);
    let autocorrelation = plot::cycle_plot(&report, walk.frame_time).expect("curve");
    let (looped, loop_report) = loop_clip(
        &one,
        &LoopOptions {
            cycles: 2,
            ..LoopOptions::default()
        },
    )
    .expect("loop");
    let loop_svg = plot::loop_plot(
        &one,
        &looped,
        &loop_report.seam_frames,
        loop_report.method.name(),
        Some("Spine.Xrotation"),
    )
    .expect("loop plot");
    let run = synth::walker(&WalkerParams {
        motion: SynthMotion::Run,
        period_frames: 20.0,
        frames: 60,
        phase: 0.4,
        // The committed examples were drawn from the swinging walker.
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    })
    .expect("run");
    let (joined, c) = connect(&run, &looped, &ConnectOptions::default()).expect("connect");
    let connect_svg = plot::connect_plot(
        &run,
        &looped,
        &joined,
        c.seam_frame,
        c.method.name(),
        Some("Spine.Xrotation"),
    )
    .expect("connect plot");
    vec![
        ("autocorrelation", autocorrelation),
        ("loop", loop_svg),
        ("connect", connect_svg),
    ]
}

/// Markers (seams, the period) of an SVG chart.
fn markers(text: &str) -> usize {
    let doc = roxmltree::Document::parse(text).expect("the answer is XML");
    doc.descendants()
        .filter(|n| n.has_tag_name("line") && n.attribute("class") == Some("marker"))
        .count()
}

/// Vertices of each line series, by name.
fn vertices_per_series(text: &str) -> BTreeMap<String, usize> {
    per_series(text, |g| {
        g.children()
            .find(|n| n.has_tag_name("path"))
            .and_then(|p| p.attribute("d"))
            .unwrap_or("")
            .matches(['M', 'L'])
            .count()
    })
}

fn one_cycle() -> Bvh {
    synth::walker(&WalkerParams {
        frames: 32,
        phase: 0.1,
        // The committed examples were drawn from the swinging walker.
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    })
    .expect("walker")
}

/// The clip as the endpoint reads it (written and parsed back), so that a
/// domain call in the test sees exactly the endpoint's input.
fn as_sent(clip: &Bvh) -> (String, Bvh) {
    use motionsmith::domain::bvh::{self, BvhLimits};
    let text = bvh::write(clip);
    let back = bvh::parse(&text, &BvhLimits::default()).expect("round trip");
    (text, back)
}

/// The JSON answer of an edit asked for a plot, and its chart.
fn plotted(answer: &crate::helpers::Answer) -> (serde_json::Value, String) {
    assert_eq!(answer.status, 200, "{}", answer.text());
    let body: serde_json::Value = answer.json();
    let svg = body["plot"].as_str().expect("a plot string").to_string();
    (body, svg)
}

/// A chart of one channel before and after an edit, over frames.
fn assert_before_and_after(svg: &str, channel: &str) {
    let (series, axes) = read_svg(svg);
    assert_eq!(series, vec!["before", "after"]);
    assert_eq!(
        axes,
        vec![format!("{channel} (degrees)"), "frame".to_string()]
    );
}

#[tokio::test]
async fn loop_plot_shows_before_and_after_with_every_seam() {
    let (text, cycle) = as_sent(&one_cycle());
    let app = crate::helpers::app();
    let answer = crate::helpers::post_json(
        &app,
        "/v1/loop",
        &serde_json::json!({
            "bvh": text, "cycles": 3, "method": "lagrange",
            "plot": true, "plot_channel": "Spine.Xrotation"
        }),
    )
    .await;
    let (_, svg) = plotted(&answer);
    let svg = svg.as_str();
    assert_before_and_after(svg, "Spine.Xrotation");
    assert_eq!(markers(svg), 2, "seams at frames 32 and 64");
    let vertices = vertices_per_series(svg);
    assert_eq!((vertices["before"], vertices["after"]), (96, 96));
    // Exactly the domain's chart of the same loop.
    let options = LoopOptions {
        cycles: 3,
        method: motionsmith::domain::edit::SeamMethod::Lagrange,
        ..LoopOptions::default()
    };
    let (looped, r) = loop_clip(&cycle, &options).expect("loop");
    let expected = plot::loop_plot(
        &cycle,
        &looped,
        &r.seam_frames,
        r.method.name(),
        Some("Spine.Xrotation"),
    )
    .expect("plot");
    assert_eq!(svg, expected);
    // The same with `plot` in the query beside a JSON body.
    let answer = crate::helpers::post_json(
        &app,
        "/v1/loop?plot=true&plot_channel=Spine.Xrotation",
        &serde_json::json!({ "bvh": text, "cycles": 3, "method": "lagrange" }),
    )
    .await;
    let body: serde_json::Value = answer.json();
    assert_eq!(body["plot"].as_str(), Some(expected.as_str()));

    // Raw BVH with the options in the query; the default channel.
    let answer = crate::helpers::post_raw(&app, "/v1/loop?cycles=2&plot=true", text.clone()).await;
    let (_, svg) = plotted(&answer);
    let svg = svg.as_str();
    assert_eq!(markers(svg), 1);
    assert!(read_svg(svg).1[0].ends_with("(degrees)"));
    // Without `plot` there is no field.
    let answer = crate::helpers::post_raw(&app, "/v1/loop?cycles=2", text).await;
    let body: serde_json::Value = answer.json();
    assert!(body.get("plot").is_none());
}

#[tokio::test]
async fn connect_plot_marks_the_seam_between_the_concatenated_clips() {
    let (first_text, first) = as_sent(
        &synth::walker(&WalkerParams {
            motion: SynthMotion::Run,
            period_frames: 20.0,
            frames: 60,
            phase: 0.4,
            // The committed examples were drawn from the swinging walker.
            feet: FootModel::Swinging,
            ..WalkerParams::default()
        })
        .expect("run"),
    );
    let (second_text, second) = as_sent(
        &synth::walker(&WalkerParams {
            frames: 50,
            phase: 0.6,
            // The committed examples were drawn from the swinging walker.
            feet: FootModel::Swinging,
            ..WalkerParams::default()
        })
        .expect("walk"),
    );
    let answer = crate::helpers::post_json(
        &crate::helpers::app(),
        "/v1/connect",
        &serde_json::json!({
            "first": first_text, "second": second_text,
            "plot": true, "plot_channel": "UpperLeg_L.Xrotation",
            // The chart of the connect itself, as the domain draws it.
            "foot_lock": false
        }),
    )
    .await;
    let (body, svg) = plotted(&answer);
    let svg = svg.as_str();
    assert_before_and_after(svg, "UpperLeg_L.Xrotation");
    assert_eq!(markers(svg), 1);
    let frames = body["report"]["seam_frame"].as_u64().expect("seam") as usize;
    assert_eq!(frames, 60);
    let (joined, c) = connect(&first, &second, &ConnectOptions::default()).expect("connect");
    let expected = plot::connect_plot(
        &first,
        &second,
        &joined,
        c.seam_frame,
        c.method.name(),
        Some("UpperLeg_L.Xrotation"),
    )
    .expect("plot");
    assert_eq!(svg, expected);
    let answer = crate::helpers::post_json(
        &crate::helpers::app(),
        "/v1/connect?plot=true&plot_channel=UpperLeg_L.Xrotation",
        &serde_json::json!({ "first": first_text, "second": second_text, "foot_lock": false }),
    )
    .await;
    let body: serde_json::Value = answer.json();
    assert_eq!(body["plot"].as_str(), Some(expected.as_str()));
}

#[tokio::test]
async fn extract_cycle_plot_is_the_autocorrelation_with_the_period_marked() {
    let walk = walk_from_a_stand();
    let (text, walk) = as_sent(&walk);
    let app = crate::helpers::app();
    let answer = crate::helpers::post_raw(&app, "/v1/extract-cycle?plot=true", text.clone()).await;
    let (body, svg) = plotted(&answer);
    let svg = svg.as_str();
    let (series, axes) = read_svg(svg);
    assert_eq!(series, vec!["A(tau)"]);
    assert_eq!(axes, vec!["autocorrelation", "lag (frames)"]);
    assert_eq!(markers(svg), 1);
    // The curve was computed for the plot, not asked for in the report.
    assert!(body["report"].get("curve").is_none());
    let (_, report) = cycle_with_curve(&walk);
    let curve = report.curve.as_ref().expect("curve");
    assert_eq!(vertices_per_series(svg)["A(tau)"], curve.len());
    assert_eq!(
        svg,
        plot::cycle_plot(&report, walk.frame_time).expect("curve")
    );
    // Both: the curve in the report and the plot (here asked in the query
    // beside a JSON body).
    let answer = crate::helpers::post_json(
        &app,
        "/v1/extract-cycle?plot=true",
        &serde_json::json!({ "bvh": text, "curve": true }),
    )
    .await;
    let body: serde_json::Value = answer.json();
    assert_eq!(
        body["report"]["curve"].as_array().map(Vec::len),
        Some(curve.len())
    );
    assert!(body["plot"].is_string());
}

#[tokio::test]
async fn plot_with_a_bvh_answer_or_an_unknown_channel_is_refused() {
    let (text, _) = as_sent(&one_cycle());
    let app = crate::helpers::app();
    for uri in [
        "/v1/loop?plot=true&format=bvh",
        "/v1/extract-cycle?plot=true&format=bvh",
    ] {
        let a = crate::helpers::post_raw(&app, uri, text.clone()).await;
        assert_eq!(a.status, 400, "{uri}: {}", a.text());
        assert_eq!(a.problem().type_, "/problems/plots/needs-json", "{uri}");
    }
    let a = crate::helpers::post_json(
        &app,
        "/v1/connect?format=bvh",
        &serde_json::json!({ "first": text, "second": text, "plot": true }),
    )
    .await;
    assert_eq!(a.status, 400, "{}", a.text());
    assert_eq!(a.problem().type_, "/problems/plots/needs-json");
    let a = crate::helpers::post_raw(
        &app,
        "/v1/loop?plot=true&plot_channel=Nose.Xrotation",
        text.clone(),
    )
    .await;
    assert_eq!(a.status, 422, "{}", a.text());
    assert_eq!(a.problem().type_, "/problems/plots/no-channel");
    let a = crate::helpers::post_raw(&app, "/v1/loop?plot=maybe", text).await;
    assert_eq!(a.status, 400, "{}", a.text());
}
