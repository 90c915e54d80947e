//! Every plot is well-formed XML with one `g.series` per series, both axes
//! labelled with units and only finite coordinates; the model plots are
//! checked against a synthetic training set with a planted style shift.

use super::*;
use crate::domain::bvh::Axis;
use crate::domain::cycle::{self, CycleOptions};
use crate::domain::edit::{ConnectOptions, LoopOptions, connect, loop_clip};
use crate::domain::gait::{
    self, CycleMode, FeatureParams, GaitModel, Representation, TrainingClip, TrainingOptions,
};
use crate::domain::interrupt::Never;
use crate::domain::synth::{self, StyleShift, WalkerParams};

/// What a test reads back from an SVG document.
struct Parsed {
    series: Vec<(String, String)>,
    axis_labels: Vec<String>,
    markers: usize,
    title: String,
}

fn parse(svg: &str) -> Parsed {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML ({e}):\n{svg}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    let class = |n: &roxmltree::Node| n.attribute("class").unwrap_or("").to_string();
    let series = root
        .descendants()
        .filter(|n| n.has_tag_name("g") && class(n).split(' ').next() == Some("series"))
        .map(|n| {
            (
                n.attribute("data-name").unwrap_or("").to_string(),
                class(&n),
            )
        })
        .collect();
    let axis_labels = root
        .descendants()
        .filter(|n| n.has_tag_name("text") && class(n) == "axis-label")
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    let markers = root
        .descendants()
        .filter(|n| n.has_tag_name("line") && class(n) == "marker")
        .count();
    let title = root
        .children()
        .find(|n| n.has_tag_name("title"))
        .and_then(|n| n.text())
        .unwrap_or("")
        .to_string();
    // Every numeric attribute is a finite number.
    for n in root.descendants().filter(|n| n.is_element()) {
        for a in n.attributes() {
            if matches!(
                a.name(),
                "x" | "y" | "x1" | "x2" | "y1" | "y2" | "cx" | "cy" | "width" | "height"
            ) {
                let v: f64 = a.value().parse().unwrap_or(f64::NAN);
                assert!(v.is_finite(), "{}={} is not finite", a.name(), a.value());
            }
            if a.name() == "d" {
                for token in a.value().split([' ', 'M', 'L']).filter(|t| !t.is_empty()) {
                    let v: f64 = token.parse().unwrap_or(f64::NAN);
                    assert!(v.is_finite(), "path token {token}");
                }
            }
        }
    }
    Parsed {
        series,
        axis_labels,
        markers,
        title,
    }
}

#[test]
fn a_chart_has_one_series_group_per_series_and_both_axis_labels() {
    let chart = Chart {
        title: "t".into(),
        x_label: "frame".into(),
        y_label: "degrees".into(),
        series: vec![
            Series {
                name: "a".into(),
                kind: SeriesKind::Line,
                points: vec![[0.0, 1.0], [1.0, 2.0]],
            },
            Series {
                name: "b".into(),
                kind: SeriesKind::Points,
                points: vec![[0.5, -1.0]],
            },
        ],
        markers: vec![Marker {
            x: 0.5,
            label: "seam".into(),
        }],
        ..Chart::default()
    };
    let p = parse(&render(&chart));
    assert_eq!(p.series.len(), 2);
    assert_eq!(p.series[0].0, "a");
    assert_eq!(p.axis_labels, vec!["degrees", "frame"]);
    assert_eq!(p.markers, 1);
}

#[test]
fn non_finite_values_are_skipped_and_break_the_line() {
    let chart = Chart {
        title: "gaps".into(),
        x_label: "frame".into(),
        y_label: "degrees".into(),
        series: vec![Series {
            name: "s".into(),
            kind: SeriesKind::Line,
            points: vec![
                [0.0, 1.0],
                [1.0, f64::NAN],
                [2.0, 3.0],
                [3.0, f64::INFINITY],
                [4.0, 2.0],
                [5.0, 1.0],
            ],
        }],
        markers: vec![Marker {
            x: f64::NAN,
            label: "nowhere".into(),
        }],
        ..Chart::default()
    };
    let svg = render(&chart);
    let p = parse(&svg);
    assert_eq!(p.markers, 0);
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    // Three finite stretches: three pen-down moves.
    let d = svg
        .split(" d=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert_eq!(d.matches('M').count(), 3);
    assert_eq!(d.matches('L').count(), 1);
}

#[test]
fn a_chart_of_only_non_finite_or_empty_data_is_still_valid() {
    let empty = render(&Chart::default());
    parse(&empty);
    let all_nan = autocorrelation(&[f64::NAN, f64::NAN], f64::NAN, None);
    assert_eq!(parse(&all_nan).series.len(), 1);
    let huge = scree(&[f64::MAX, -f64::MAX, 1e-300]);
    parse(&huge);
}

#[test]
fn text_is_escaped_and_reads_back_unchanged() {
    let name = "Joint<&>\"'\u{7}";
    let svg = importance(&[name.to_string()], &[1.0], 2);
    let p = parse(&svg);
    assert_eq!(p.series.len(), 1);
    assert!(svg.contains("Joint&lt;&amp;&gt;&quot;&apos; "));
    assert_eq!(p.title, "Joint-axis importance of component 2");
}

#[test]
fn rendering_is_deterministic() {
    let pts: Vec<ScorePoint> = (0..9)
        .map(|i| ScorePoint {
            name: format!("c{i}"),
            x: i as f64,
            y: (i * i) as f64,
            group: Some(["b", "a", "c"][i % 3].into()),
        })
        .collect();
    assert_eq!(scores(&pts, 1, 2, Some("g")), scores(&pts, 1, 2, Some("g")));
}

#[test]
fn scree_shows_bars_and_the_cumulative_line_in_percent() {
    let p = parse(&scree(&[0.5, 0.3, 0.2]));
    assert_eq!(p.series.len(), 2);
    assert_eq!(p.series[0].1, "series bars");
    assert_eq!(p.series[1].1, "series line");
    assert!(
        p.axis_labels
            .contains(&"explained variance (%)".to_string())
    );
}

#[test]
fn scores_have_one_series_per_group_with_unlabelled_clips_last() {
    let mut pts: Vec<ScorePoint> = (0..7)
        .map(|i| ScorePoint {
            name: format!("c{i}"),
            x: i as f64,
            y: -(i as f64),
            group: Some(if i % 2 == 0 { "male" } else { "female" }.into()),
        })
        .collect();
    pts[6].group = None;
    let svg = scores(&pts, 2, 3, Some("gender"));
    let p = parse(&svg);
    let names: Vec<&str> = p.series.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(names, vec!["female", "male", UNLABELLED]);
    assert_eq!(svg.matches("<circle").count(), 7);
    assert_eq!(
        p.axis_labels,
        vec!["component 3 score (degrees)", "component 2 score (degrees)"]
    );
    let plain = parse(&scores(&pts, 1, 2, None));
    assert_eq!(plain.series.len(), 3);
}

#[test]
fn autocorrelation_marks_the_period_in_frames_and_seconds() {
    let svg = autocorrelation(&[1.0, 0.2, -0.5, 0.1, 0.8], 4.0, Some(0.25));
    let p = parse(&svg);
    assert_eq!(p.markers, 1);
    assert!(svg.contains("period 4.0 frames (1.000 s)"));
    assert_eq!(p.axis_labels, vec!["autocorrelation", "lag (frames)"]);
}

/// Twelve one-cycle walkers; the `female` half has a planted shift of
/// `SHIFT` degrees on UpperArm_L.Zrotation.
const SHIFT: f64 = 8.0;

fn trained(components: Option<usize>) -> GaitModel {
    let spec = synth::LabelledWalkers {
        base: WalkerParams {
            frames: 32,
            period_frames: 32.0,
            amplitude_scale: 0.9,
            seed: 0,
            ..WalkerParams::default()
        },
        attributes: vec![synth::PlantedAttribute::new(
            "gender",
            "female",
            vec![StyleShift::new("UpperArm_L", Axis::Z, SHIFT)],
            "male",
        )],
        variation: synth::WalkerVariation {
            seed: 7,
            offsets: vec![
                StyleShift::new("Spine", Axis::X, 2.0),
                StyleShift::new("LowerLeg_R", Axis::X, 2.0),
            ],
            amplitude_spread: 0.2,
            ..synth::WalkerVariation::default()
        },
    };
    let clips: Vec<TrainingClip> = synth::labelled_walkers(12, &spec)
        .expect("walkers")
        .into_iter()
        .enumerate()
        .map(|(i, w)| TrainingClip {
            name: format!("w{i}"),
            bvh: w.clip,
            labels: w.labels,
        })
        .collect();
    let options = TrainingOptions {
        cycle: CycleMode::Whole,
        representation: Representation::Euler,
        components,
        ..TrainingOptions::default()
    };
    gait::train(&clips, &options, &FeatureParams::default(), &Never).expect("trains")
}

#[test]
fn model_plots_have_the_expected_series_and_reject_bad_parameters() {
    let model = trained(None);
    let k = model.pca.n_components();
    assert_eq!(parse(&model::scree(&model)).series.len(), 2);
    let groups: Vec<Option<String>> = (0..12)
        .map(|i| Some(if i % 2 == 0 { "female" } else { "male" }.to_string()))
        .collect();
    let svg = model::scores(&model, 1, 2, Some(("gender", &groups))).expect("scores");
    assert_eq!(parse(&svg).series.len(), 2);
    assert_eq!(svg.matches("<circle").count(), 12);
    let imp = model::importance(&model, 2).expect("importance");
    assert_eq!(imp.matches("<rect x").count() - 1, model.variables.len());
    assert_eq!(
        model::importance(&model, k + 1),
        Err(PlotError::NoComponent {
            component: k + 1,
            available: k
        })
    );
    assert!(matches!(
        model::scores(&model, 0, 1, None),
        Err(PlotError::NoComponent { .. })
    ));
    assert!(matches!(
        model::scores(&model, 1, 2, Some(("age", &groups))),
        Err(PlotError::NoAttribute { .. })
    ));
    assert!(matches!(
        model::group_means(&model, "gender", Some("Nope.Xrotation")),
        Err(PlotError::NoChannel { .. })
    ));
}

#[test]
fn group_means_recover_the_planted_shift_between_groups() {
    // All components kept: the curves are the exact group means.
    let model = trained(Some(11));
    let (label, curves) =
        model::group_mean_curves(&model, "gender", Some("UpperArm_L.Zrotation")).expect("curves");
    assert_eq!(label, "UpperArm_L.Zrotation");
    assert_eq!(curves.len(), 2);
    assert_eq!(
        (curves[0].group.as_str(), curves[1].group.as_str()),
        ("female", "male")
    );
    let mean_gap = curves[0]
        .values
        .iter()
        .zip(&curves[1].values)
        .map(|(f, m)| f - m)
        .sum::<f64>()
        / model.frames as f64;
    // The planted shift, up to the random amplitude spread of the arm swing.
    assert!((mean_gap - SHIFT).abs() < 1.0, "gap {mean_gap}");
    // Without a channel the plot picks the variable whose groups differ
    // most: the planted one.
    let (default_label, _) = model::group_mean_curves(&model, "gender", None).expect("curves");
    assert_eq!(default_label, "UpperArm_L.Zrotation");
    let p = parse(&model::group_means(&model, "gender", None).unwrap());
    assert_eq!(p.series.len(), 2);
    assert_eq!(
        p.axis_labels,
        vec!["UpperArm_L.Zrotation (degrees)", "cycle (%)"]
    );
}

#[test]
fn cycle_plot_marks_the_extracted_period() {
    let clip = synth::walker(&WalkerParams {
        frames: 200,
        lead_in_frames: 20,
        ..WalkerParams::default()
    })
    .expect("walker");
    let (_, report) = cycle::extract_cycle(
        &clip,
        &CycleOptions {
            include_curve: true,
            ..CycleOptions::default()
        },
        &Never,
    )
    .expect("cycle");
    let svg = cycle_plot(&report, clip.frame_time).expect("curve present");
    let p = parse(&svg);
    assert_eq!((p.series.len(), p.markers), (1, 1));
    assert!(svg.contains(&format!(
        "period {:.1} frames",
        report.period_frames_refined
    )));
    assert!((report.period_frames_refined - 32.0).abs() < 1.0);
    let (_, no_curve) = cycle::extract_cycle(&clip, &CycleOptions::default(), &Never).unwrap();
    assert_eq!(cycle_plot(&no_curve, clip.frame_time), None);
}

#[test]
fn loop_and_connect_plots_show_before_and_after_with_every_seam() {
    let one = synth::walker(&WalkerParams {
        frames: 32,
        phase: 0.1,
        ..WalkerParams::default()
    })
    .expect("walker");
    let (looped, report) = loop_clip(
        &one,
        &LoopOptions {
            cycles: 3,
            ..LoopOptions::default()
        },
    )
    .expect("loop");
    let svg = loop_plot(&one, &looped, &report.seam_frames, "lagrange", None).expect("plot");
    let p = parse(&svg);
    assert_eq!(p.series.len(), 2);
    assert_eq!(p.markers, report.seam_frames.len());
    assert!(p.markers >= 2);
    assert_eq!(p.axis_labels[1], "frame");
    assert!(p.axis_labels[0].ends_with("(degrees)"));

    let second = synth::walker(&WalkerParams {
        frames: 60,
        phase: 0.6,
        ..WalkerParams::default()
    })
    .expect("walker");
    let (joined, creport) = connect(&looped, &second, &ConnectOptions::default()).expect("connect");
    let svg = connect_plot(
        &looped,
        &second,
        &joined,
        creport.seam_frame,
        "spline",
        Some("Spine.Xrotation"),
    )
    .expect("plot");
    let p = parse(&svg);
    assert_eq!((p.series.len(), p.markers), (2, 1));
    assert_eq!(p.axis_labels[0], "Spine.Xrotation (degrees)");
    assert!(matches!(
        loop_plot(&one, &looped, &[], "none", Some("Spine.Wrotation")),
        Err(PlotError::NoChannel { .. })
    ));
}

#[test]
fn the_default_channel_is_a_moving_rotation_off_the_root() {
    let clip = synth::walker(&WalkerParams::default()).expect("walker");
    let c = pick_channel(&clip, None).expect("channel");
    let layout = clip.channel_layout();
    assert!(layout[c].1.is_rotation());
    assert_ne!(layout[c].0, crate::domain::motion::motion_root(&clip));
    let col: Vec<f64> = (0..clip.frames)
        .map(|f| clip.values[f * clip.channel_count() + c])
        .collect();
    let range =
        col.iter().copied().fold(f64::MIN, f64::max) - col.iter().copied().fold(f64::MAX, f64::min);
    assert!(range > 10.0, "range {range}");
}
