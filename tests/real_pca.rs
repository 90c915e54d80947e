//! Gait features on the 175 real walks (`$MOTIONSMITH_DATA`): attribute
//! axes, single-component AUCs, representations, the paper's uncentred PCA,
//! exact against randomized PCA, and emphasis of a held-out walk.
//!
//! Run with `--nocapture` to see the measured numbers.

#[allow(dead_code)]
mod common;

use std::collections::BTreeMap;

use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::domain::gait::{
    self, CycleMode, EmphasisRequest, FeatureParams, FeatureShift, GaitModel, Representation,
    TrainingOptions,
};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::motion::{root_position_channels, unwrapped_columns};
use motionsmith::domain::pca::{Centering, PcaParams, Solver};
use nalgebra::DMatrix;

use common::data::{data_dir, train_default, training_walks, walks_model};

fn top_axes(model: &GaitModel, c: usize, n: usize) -> Vec<(String, f64)> {
    let imp = model.joint_axis_importance(c).expect("component");
    let labels = model.variable_labels();
    let mut pairs: Vec<(String, f64)> = labels.into_iter().zip(imp).collect();
    pairs.sort_by(|a, b| b.1.total_cmp(&a.1));
    pairs.truncate(n);
    pairs
}

fn describe(model: &GaitModel, label: &str) {
    let evr: Vec<String> = model
        .pca
        .explained_variance_ratio
        .iter()
        .take(6)
        .map(|r| format!("{:.3}", r))
        .collect();
    eprintln!(
        "[{label}] F = {}, P = {}, ratios {}",
        model.frames,
        model.pca.variables(),
        evr.join(" ")
    );
    eprintln!(
        "[{label}] component 1 driven by {:?}",
        top_axes(model, 0, 4)
    );
    for f in &model.features {
        let axis = &f.axes[0];
        let single: Vec<String> = (0..model.pca.n_components().min(6))
            .map(|c| format!("c{}={:.3}", c + 1, f.strength(c)))
            .collect();
        eprintln!(
            "[{label}] {}: component {} toward {} single AUC {:.3}, axis toward {} axis_auc {:?}; per component {}",
            f.attribute,
            f.component + 1,
            f.positive,
            f.strength(f.component),
            axis.toward,
            axis.axis_auc,
            single.join(" ")
        );
        eprintln!(
            "[{label}]   top joint-axes of component {}: {:?}",
            f.component + 1,
            top_axes(model, f.component, 6)
        );
        let all = top_axes(model, f.component, model.variables.len());
        let knees: f64 = all
            .iter()
            .filter(|(n, _)| n.starts_with("LowerLeg"))
            .map(|(_, v)| v)
            .sum();
        eprintln!(
            "[{label}]   knees (LowerLeg) carry {knees:.3} of component {}",
            f.component + 1
        );
    }
}

fn feature_auc(model: &GaitModel, attribute: &str) -> f64 {
    let f = model
        .features
        .iter()
        .find(|f| f.attribute == attribute)
        .unwrap_or_else(|| panic!("feature {attribute} exists"));
    f.axes[0].axis_auc.expect("cross-validated")
}

#[test]
fn the_real_walks_give_gender_and_age_axes_with_held_out_auc_of_at_least_0_95() {
    let Some(root) = data_dir() else { return };
    let clips = training_walks(&root);
    assert_eq!(clips.len(), 175);
    for representation in [Representation::Rotvec, Representation::Euler] {
        let options = TrainingOptions {
            representation,
            ..TrainingOptions::default()
        };
        let model =
            gait::train(&clips, &options, &FeatureParams::default(), &Never).expect("train");
        describe(&model, &format!("{representation:?}"));
        for attribute in ["gender", "age"] {
            let auc = feature_auc(&model, attribute);
            assert!(
                auc >= 0.95,
                "{representation:?} {attribute}: axis_auc {auc}"
            );
        }
    }
}

#[test]
fn the_uncentred_euler_pca_makes_component_one_the_mean_walk() {
    let Some(root) = data_dir() else { return };
    let clips = training_walks(&root);
    let options = TrainingOptions {
        representation: Representation::Euler,
        centering: Centering::None,
        ..TrainingOptions::default()
    };
    let model = gait::train(&clips, &options, &FeatureParams::default(), &Never).expect("train");
    let v1 = &model.pca.components[0];
    let m = &model.mean_vector;
    let cos = v1.iter().zip(m).map(|(a, b)| a * b).sum::<f64>()
        / m.iter().map(|x| x * x).sum::<f64>().sqrt();
    let ratio = model.pca.explained_variance_ratio[0];
    eprintln!(
        "[euler, centering none] component 1 ratio {ratio:.4}, |cos| with the mean walk {:.5}",
        cos.abs()
    );
    describe(&model, "euler-none");
    assert!(cos.abs() > 0.95, "cos {cos}");
    assert!(ratio > 0.5, "ratio {ratio}");
}

#[test]
fn exact_and_randomized_pca_agree_on_the_real_walks() {
    let Some(root) = data_dir() else { return };
    let (clips, model) = walks_model(&root);
    let rows: Vec<Vec<f64>> = clips
        .iter()
        .map(|c| {
            let cycle = gait::cycle_of(&c.name, &c.bvh, CycleMode::Auto, &Never).expect("cycle");
            model.vectorise(&cycle.bvh, &c.name).expect("vector")
        })
        .collect();
    let data = DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j]);
    let exact = PcaParams::new(10)
        .solver(Solver::Exact)
        .fit(&data)
        .expect("exact");
    let fast = PcaParams::new(10)
        .solver(Solver::Randomized)
        .fit(&data)
        .expect("randomized");
    for c in 0..10 {
        let cos: f64 = exact.components[c]
            .iter()
            .zip(&fast.components[c])
            .map(|(a, b)| a * b)
            .sum();
        let rel = (exact.explained_variance[c] - fast.explained_variance[c]).abs()
            / exact.explained_variance[c];
        eprintln!(
            "component {}: cos {cos:.9}, relative variance difference {rel:.2e}",
            c + 1
        );
        assert!(cos > 0.9999, "component {}: cos {cos}", c + 1);
        assert!(rel < 1e-4, "component {}: {rel}", c + 1);
    }
    // The model's own fit is the exact path and matches the training scores.
    assert_eq!(model.pca.scores.len(), 175);
}

#[test]
fn a_held_out_normal_walk_moves_three_deviations_toward_female_and_keeps_its_individuality() {
    let Some(root) = data_dir() else { return };
    let mut clips = training_walks(&root);
    let held = clips
        .iter()
        .position(|c| c.labels.get("style").is_some_and(|s| s == "normal"))
        .expect("a normal walk");
    let held = clips.remove(held);
    let model = train_default(&clips);
    let req = EmphasisRequest {
        features: vec![FeatureShift {
            attribute: "gender".into(),
            toward: "female".into(),
            amount: 3.0,
        }],
        ..EmphasisRequest::default()
    };
    let out = gait::emphasize(&model, Some(&held.bvh), &req, &Never).expect("emphasize");
    let toward_female = |s: &BTreeMap<String, gait::FeatureScore>| {
        let g = &s["gender"];
        if g.toward == "female" {
            g.value
        } else {
            -g.value
        }
    };
    let moved = toward_female(&out.after.features) - toward_female(&out.before.features);
    assert!((moved - 3.0).abs() < 1e-6, "moved {moved}");
    let drift: f64 = out
        .before
        .residual
        .iter()
        .zip(&out.after.residual)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-6, "residual changed by {drift}");
    // Written, parsed and scored again as a clip.
    let text = bvh::write(&out.bvh);
    let back = bvh::parse(&text, &BvhLimits::default()).expect("output parses");
    assert!(back.same_skeleton(&held.bvh));
    let again = gait::score(&model, &back, Some(CycleMode::Whole), &Never).expect("score");
    let moved_again = toward_female(&again.features) - toward_female(&out.before.features);
    eprintln!(
        "held-out normal walk: +3 toward female moved {moved:.9} in model space, {moved_again:.3} after writing"
    );
    assert!(
        (moved_again - 3.0).abs() < 0.5,
        "re-scored move {moved_again}"
    );

    // Four cycles travel four strides; speed 1.25 shortens the cycle.
    let four = gait::emphasize(
        &model,
        Some(&held.bvh),
        &EmphasisRequest {
            cycles: 4,
            ..req.clone()
        },
        &Never,
    )
    .expect("four");
    let root = root_position_channels(&four.bvh);
    let cols = unwrapped_columns(&four.bvh);
    let t = four.output_cycle_frames;
    let travel = |a: usize, b: usize| {
        let dx = cols[root[0]][b] - cols[root[0]][a];
        let dz = cols[root[2]][b] - cols[root[2]][a];
        dx.hypot(dz)
    };
    let one = travel(0, t);
    let all = travel(0, 4 * t - 1) * (4 * t) as f64 / (4 * t - 1) as f64;
    eprintln!("one cycle travels {one:.1}, four {all:.1}");
    assert!(
        (all / one - 4.0).abs() < 0.2,
        "four cycles travel {all} vs one {one}"
    );
    // No seam jump: across each cycle boundary every rotation channel steps
    // no more than its largest step inside the cycle (plus a little).
    for c in motionsmith::domain::motion::rotation_channels(&four.bvh) {
        let col = &cols[c];
        let inside = (1..t)
            .map(|f| (col[f] - col[f - 1]).abs())
            .fold(0.0, f64::max);
        for k in 1..4 {
            let seam = (col[k * t] - col[k * t - 1]).abs();
            assert!(
                seam <= 1.5 * inside + 0.5,
                "channel {c}: seam step {seam}, inside {inside}"
            );
        }
    }
    let fast = gait::emphasize(
        &model,
        Some(&held.bvh),
        &EmphasisRequest {
            speed: 1.25,
            ..req.clone()
        },
        &Never,
    )
    .expect("fast");
    let expected = fast.input_cycle_frames as f64 / 1.25;
    assert!((fast.output_cycle_frames as f64 - expected).abs() <= 1.0);
}

#[test]
fn an_old_plus_two_walk_comes_back_without_an_input_clip() {
    let Some(root) = data_dir() else { return };
    let (_, model) = walks_model(&root);
    let req = EmphasisRequest {
        features: vec![FeatureShift {
            attribute: "age".into(),
            toward: "old".into(),
            amount: 2.0,
        }],
        cycles: 2,
        ..EmphasisRequest::default()
    };
    let out = gait::emphasize(model, None, &req, &Never).expect("emphasize");
    let age = &out.after.features["age"];
    let value = if age.toward == "old" {
        age.value
    } else {
        -age.value
    };
    assert!((value - 2.0).abs() < 1e-6, "old value {value}");
    assert_eq!(out.bvh.frames, 2 * out.output_cycle_frames);
    let back = bvh::parse(&bvh::write(&out.bvh), &BvhLimits::default()).expect("parses");
    assert_eq!(back.frames, out.bvh.frames);
}
