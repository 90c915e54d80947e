//! Tests of the gait module over a synthetic training set with planted
//! style directions.

use crate::domain::bvh::Axis;
use crate::domain::synth::{self, SkeletonKind, StyleShift, WalkerParams};

use super::TrainingClip;

/// The planted gender and age style shifts (degrees).
pub(crate) fn planted() -> (Vec<StyleShift>, Vec<StyleShift>) {
    let gender = vec![
        StyleShift::new("UpperArm_L", Axis::Z, 7.0),
        StyleShift::new("UpperArm_R", Axis::Z, -7.0),
        StyleShift::new("LowerArm_L", Axis::X, 6.0),
        StyleShift::new("LowerLeg_L", Axis::X, 5.0),
    ];
    let age = vec![
        StyleShift::new("Spine", Axis::X, 6.0),
        StyleShift::new("LowerLeg_R", Axis::X, 6.0),
        StyleShift::new("Neck", Axis::X, 5.0),
        StyleShift::new("UpperLeg_L", Axis::Y, -5.0),
    ];
    (gender, age)
}

/// 40 synthetic walkers: gender (female gets the gender shift) crossed
/// with age (old gets the age shift), each with its own small constant
/// offsets on every rotation channel, amplitude, period and frame noise.
pub(crate) fn synthetic_set() -> Vec<TrainingClip> {
    let (gender, age) = planted();
    let spec = synth::LabelledWalkers {
        base: WalkerParams {
            period_frames: 30.0,
            frames: 130,
            amplitude_scale: 0.9,
            noise_deg: 0.2,
            seed: 1000,
            ..WalkerParams::default()
        },
        attributes: vec![
            synth::PlantedAttribute::new("gender", "female", gender, "male"),
            synth::PlantedAttribute::new("age", "old", age, "young"),
        ],
        variation: synth::WalkerVariation {
            seed: 40,
            offsets: synth::every_rotation_channel(SkeletonKind::Bandai, 1.0),
            period_spread_frames: 4.0,
            amplitude_spread: 0.2,
            phase_spread_cycles: 1.0,
        },
    };
    synth::labelled_walkers(40, &spec)
        .expect("walkers")
        .into_iter()
        .enumerate()
        .map(|(i, w)| TrainingClip {
            name: format!("walker-{i:02}.bvh"),
            bvh: w.clip,
            labels: w.labels,
        })
        .collect()
}

/// A model of `clips` with the default options, without an interrupt.
fn trained_with_defaults(clips: &[TrainingClip]) -> super::GaitModel {
    super::train(
        clips,
        &super::TrainingOptions::default(),
        &super::FeatureParams::default(),
        &crate::domain::interrupt::Never,
    )
    .expect("train")
}

/// Training: the planted directions are found, typed errors, interrupts.
mod train {
    use crate::domain::gait::{
        FeatureParams, GaitModel, Representation, TrainingError, TrainingOptions, default_joints,
        train,
    };
    use crate::domain::interrupt::{Interrupt, Interrupted, Never};
    use crate::domain::motion::rotation_channels;
    use crate::domain::synth::{self, SkeletonKind, StyleShift, WalkerParams};

    use super::{planted, synthetic_set, trained_with_defaults};

    /// The planted direction in the model's vector layout (Euler), unit length.
    fn planted_direction(model: &GaitModel, styles: &[StyleShift]) -> Vec<f64> {
        let per_channel = synth::style_vector(SkeletonKind::Bandai, styles).expect("style vector");
        let layout = synth::skeleton(SkeletonKind::Bandai);
        let rot = rotation_channels(&layout);
        let mut v = Vec::new();
        for var in &model.variables {
            let j = layout.joint_index(&var.joint).expect("joint");
            let c = layout.joints[j]
                .channels
                .iter()
                .position(|c| c.name() == var.axis)
                .expect("channel");
            let idx = rot
                .iter()
                .position(|&r| r == layout.channel_offsets()[j] + c)
                .expect("rot");
            v.extend(std::iter::repeat_n(per_channel[idx], model.frames));
        }
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter().map(|x| x / n).collect()
    }

    fn axis_in_variables(model: &GaitModel, attribute: &str) -> Vec<f64> {
        let f = model
            .features
            .iter()
            .find(|f| f.attribute == attribute)
            .expect("feature");
        let d = &f.axes[0].direction;
        let sign = if f.axes[0].toward == "female" || f.axes[0].toward == "old" {
            1.0
        } else {
            -1.0
        };
        let mut u = vec![0.0; model.pca.variables()];
        for (dk, v) in d.iter().zip(&model.pca.components) {
            for (ui, vi) in u.iter_mut().zip(v) {
                *ui += sign * dk * vi;
            }
        }
        u
    }

    #[test]
    fn fitted_axes_match_the_planted_style_directions_of_forty_synthetic_walkers() {
        let clips = synthetic_set();
        let options = TrainingOptions {
            representation: Representation::Euler,
            ..TrainingOptions::default()
        };
        let model = train(&clips, &options, &FeatureParams::default(), &Never).expect("train");
        let (gender, age) = planted();
        for (attribute, styles) in [("gender", &gender), ("age", &age)] {
            let g = planted_direction(&model, styles);
            let u = axis_in_variables(&model, attribute);
            let cos = u.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>();
            let f = model
                .features
                .iter()
                .find(|f| f.attribute == attribute)
                .expect("named");
            let auc = f.axes[0].axis_auc.expect("cross-validated");
            eprintln!(
                "{attribute}: cos {cos:.4}, axis_auc {auc:.4}, single {:.4} (component {})",
                f.strength(f.component),
                f.component + 1
            );
            assert!(cos >= 0.95, "{attribute}: cos {cos}");
            assert!(auc >= 0.95, "{attribute}: axis_auc {auc}");
            assert!(
                f.strength(f.component) > 0.8,
                "{attribute}: single component"
            );
        }
        assert_eq!(model.frames, 32);
        assert_eq!(model.variables.len(), 18 * 3);
    }

    #[test]
    fn the_rotation_vector_representation_names_the_same_features() {
        let clips = synthetic_set();
        let model = trained_with_defaults(&clips);
        for (attribute, positive) in [("gender", "female"), ("age", "old")] {
            let f = model
                .features
                .iter()
                .find(|f| f.attribute == attribute)
                .expect("named");
            eprintln!(
                "rotvec {attribute}: axis_auc {:?}, single {:.4} (component {})",
                f.axes[0].axis_auc,
                f.strength(f.component),
                f.component + 1
            );
            assert!(f.axes[0].axis_auc.expect("cv") >= 0.95, "{attribute}");
            let (axis, sign) = f.axis_toward(positive).expect("group");
            assert!(sign * axis.group_means[positive] > 0.5);
        }
    }

    #[test]
    fn default_joints_leave_out_the_roots_and_the_toes() {
        let layout = synth::skeleton(SkeletonKind::Bandai);
        let walk = synth::walker(&WalkerParams::default()).expect("walker");
        let joints = default_joints(&walk);
        assert_eq!(joints.len(), 18);
        for gone in ["joint_Root", "Hips", "Toes_L", "Toes_R"] {
            assert!(!joints.iter().any(|j| j == gone), "{gone}");
        }
        assert_eq!(layout.joints.len(), 22);
    }

    #[test]
    fn too_few_clips_and_missing_joints_are_typed_errors() {
        let clips = synthetic_set();
        assert!(matches!(
            train(
                &clips[..2],
                &TrainingOptions::default(),
                &FeatureParams::default(),
                &Never
            ),
            Err(TrainingError::TooFewClips {
                needed: 3,
                found: 2
            })
        ));
        let options = TrainingOptions {
            joints: Some(vec!["Tail".into()]),
            ..TrainingOptions::default()
        };
        assert!(matches!(
            train(&clips[..4], &options, &FeatureParams::default(), &Never),
            Err(TrainingError::MissingJoint { .. })
        ));
    }

    /// Fires from its `fire_at`-th question on (counting from 0).
    struct FireAt {
        fire_at: usize,
        asked: std::sync::atomic::AtomicUsize,
    }

    impl FireAt {
        fn new(fire_at: usize) -> Self {
            FireAt {
                fire_at,
                asked: std::sync::atomic::AtomicUsize::new(0),
            }
        }
        fn asked(&self) -> usize {
            self.asked.load(std::sync::atomic::Ordering::SeqCst)
        }
    }

    impl Interrupt for FireAt {
        fn interrupted(&self) -> bool {
            self.asked.fetch_add(1, std::sync::atomic::Ordering::SeqCst) >= self.fire_at
        }
    }

    #[test]
    fn training_stops_at_any_check_and_an_interrupt_that_never_fires_changes_nothing() {
        let clips = &synthetic_set()[..6];
        let options = TrainingOptions::default();
        let params = FeatureParams::default();
        let silent = FireAt::new(usize::MAX);
        let model = train(clips, &options, &params, &silent).expect("trains");
        assert_eq!(
            model,
            train(clips, &options, &params, &Never).expect("trains")
        );
        // One question per clip before its cycle search, one per clip before
        // its vector, one between each pair of later stages, and the cycle
        // search's own, one per start frame.
        let checks = silent.asked();
        assert!(checks > 2 * clips.len() + 5 + clips.len(), "{checks}");

        for fire_at in [0, clips.len() - 1, clips.len(), checks - 1] {
            let stop = FireAt::new(fire_at);
            assert_eq!(
                train(clips, &options, &params, &stop),
                Err(TrainingError::Interrupted(Interrupted)),
                "fired at question {fire_at}"
            );
            // Each clip still asks before its search, and a running search
            // once more, before they stop.
            assert!(stop.asked() <= fire_at + 2 * clips.len(), "{fire_at}");
        }
    }
}

/// The model: its id, export and import, stored labels.
mod model {
    use crate::domain::gait::{GaitModel, Representation, TrainingOptions, model_id};

    use super::{synthetic_set, trained_with_defaults};

    #[test]
    fn the_same_inputs_give_the_same_model_id_and_other_options_another() {
        let clips = synthetic_set();
        let a = model_id(&clips[..5], &TrainingOptions::default());
        assert_eq!(a, model_id(&clips[..5], &TrainingOptions::default()));
        assert_eq!(a.len(), 64);
        let euler = TrainingOptions {
            representation: Representation::Euler,
            ..TrainingOptions::default()
        };
        assert_ne!(a, model_id(&clips[..5], &euler));
        assert_ne!(a, model_id(&clips[1..6], &TrainingOptions::default()));
    }

    #[test]
    fn a_model_survives_export_and_import_unchanged() {
        let clips = synthetic_set();
        let model = trained_with_defaults(&clips[..12]);
        model.validate().expect("valid");
        let text = serde_json::to_string(&model).expect("json");
        let back: GaitModel = serde_json::from_str(&text).expect("parse");
        assert_eq!(back, model);
        assert_eq!(serde_json::to_string(&back).expect("json"), text);
    }

    #[test]
    fn the_model_keeps_each_clips_labels_and_old_exports_still_import() {
        let mut clips = synthetic_set();
        clips.truncate(12);
        clips[3].labels.insert("gender".into(), String::new());
        let model = trained_with_defaults(&clips);
        let groups = model.clip_groups("gender").expect("labels are stored");
        let expected: Vec<Option<String>> = clips
            .iter()
            .map(|c| c.labels.get("gender").filter(|g| !g.is_empty()).cloned())
            .collect();
        assert_eq!(groups, expected);
        assert_eq!(groups[3], None);
        assert_eq!(
            model.clip_groups("shoe-size"),
            Some(vec![None; clips.len()])
        );
        // An export from before the field existed: it imports, is valid,
        // and says its clips' groups are unknown.
        let mut value = serde_json::to_value(&model).expect("json");
        value
            .as_object_mut()
            .expect("object")
            .remove("clip_labels")
            .expect("the field is exported");
        let old: GaitModel = serde_json::from_value(value).expect("old export imports");
        old.validate().expect("valid");
        assert!(old.clip_labels.is_empty());
        assert_eq!(old.clip_groups("gender"), None);
        let mut short = model.clone();
        short.clip_labels.pop();
        assert!(short.validate().is_err());
    }
}

/// Scoring and emphasis on a model of 39 walkers.
mod emphasize {
    use std::collections::BTreeMap;

    use crate::domain::bvh;
    use crate::domain::gait::{
        ComponentShift, CycleMode, Emphasis, EmphasisError, EmphasisMode, EmphasisRequest,
        FeatureScore, FeatureShift, GaitModel, TrainingClip, emphasize, score,
    };
    use crate::domain::interrupt::Never;
    use crate::domain::motion::{root_position_channels, rotation_channels};

    use super::{synthetic_set, trained_with_defaults};

    /// A model of 39 walkers and the held-out 40th (a young male).
    fn model_and_held_out() -> (GaitModel, TrainingClip) {
        let mut clips = synthetic_set();
        let held = clips.remove(clips.len() - 1);
        let model = trained_with_defaults(&clips);
        (model, held)
    }

    /// The held-out clip emphasised as `req` asks, without an interrupt.
    fn held_out_emphasized(req: &EmphasisRequest) -> Emphasis {
        let (model, held) = model_and_held_out();
        emphasize(&model, Some(&held.bvh), req, &Never).expect("emphasize")
    }

    fn toward(scores: &BTreeMap<String, FeatureScore>, attribute: &str, group: &str) -> f64 {
        let s = &scores[attribute];
        if s.toward == group { s.value } else { -s.value }
    }

    fn female(amount: f64) -> EmphasisRequest {
        EmphasisRequest {
            features: vec![FeatureShift {
                attribute: "gender".into(),
                toward: "female".into(),
                amount,
            }],
            ..EmphasisRequest::default()
        }
    }

    #[test]
    fn a_shift_of_three_moves_the_feature_by_exactly_three_and_keeps_the_residual() {
        let (model, held) = model_and_held_out();
        let out = emphasize(&model, Some(&held.bvh), &female(3.0), &Never).expect("emphasize");
        let moved = toward(&out.after.features, "gender", "female")
            - toward(&out.before.features, "gender", "female");
        assert!((moved - 3.0).abs() < 1e-9, "moved {moved}");
        let change = out
            .before
            .residual
            .iter()
            .zip(&out.after.residual)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(change < 1e-9, "residual changed by {change}");
        // The age position is untouched up to the axes' overlap.
        assert!(out.before.residual_norm > 0.0);
        let text = bvh::write(&out.bvh);
        let back = bvh::parse(&text, &bvh::BvhLimits::default()).expect("parses");
        assert!(back.same_skeleton(&held.bvh));
        let again = score(&model, &back, Some(CycleMode::Whole), &Never).expect("score");
        let moved_again = toward(&again.features, "gender", "female")
            - toward(&out.before.features, "gender", "female");
        assert!(
            (moved_again - 3.0).abs() < 0.5,
            "re-scored move {moved_again}"
        );
    }

    #[test]
    fn scale_mode_multiplies_the_named_components() {
        let req = EmphasisRequest {
            components: vec![ComponentShift {
                index: 2,
                amount: 2.0,
            }],
            mode: EmphasisMode::Scale,
            ..EmphasisRequest::default()
        };
        let out = held_out_emphasized(&req);
        assert!((out.after.scores[1] - 2.0 * out.before.scores[1]).abs() < 1e-9);
        assert!((out.after.scores[0] - out.before.scores[0]).abs() < 1e-9);
    }

    #[test]
    fn four_cycles_travel_four_strides_and_the_loop_has_no_seam_jump() {
        let out = held_out_emphasized(&EmphasisRequest {
            cycles: 4,
            ..female(2.0)
        });
        let t = out.output_cycle_frames;
        assert_eq!(out.bvh.frames, 4 * t);
        let cols = crate::domain::motion::unwrapped_columns(&out.bvh);
        let root = root_position_channels(&out.bvh);
        let z = &cols[root[2]];
        let one = z[t] - z[0];
        let four = (z[4 * t - 1] - z[0]) * (4 * t) as f64 / (4 * t - 1) as f64;
        assert!(
            one > 0.0 && (four / one - 4.0).abs() < 0.05,
            "one {one}, four {four}"
        );
        // Across the seam every rotation channel steps no more than the
        // largest step inside the cycle (plus a little).
        for c in rotation_channels(&out.bvh) {
            let col = &cols[c];
            let inside = (1..t)
                .map(|f| (col[f] - col[f - 1]).abs())
                .fold(0.0, f64::max);
            let seam = (col[t] - col[t - 1]).abs();
            assert!(
                seam <= 1.5 * inside + 0.5,
                "channel {c}: seam {seam}, inside {inside}"
            );
        }
    }

    #[test]
    fn speed_one_and_a_quarter_shortens_the_cycle_to_four_fifths() {
        let out = held_out_emphasized(&EmphasisRequest {
            speed: 1.25,
            ..EmphasisRequest::default()
        });
        let expected = out.input_cycle_frames as f64 / 1.25;
        assert!((out.output_cycle_frames as f64 - expected).abs() <= 1.0);
        assert!(out.after.duration_s < out.before.duration_s);
    }

    #[test]
    fn without_an_input_the_mean_walk_is_emphasised() {
        let (model, _) = model_and_held_out();
        let req = EmphasisRequest {
            features: vec![FeatureShift {
                attribute: "age".into(),
                toward: "old".into(),
                amount: 2.0,
            }],
            ..EmphasisRequest::default()
        };
        let out = emphasize(&model, None, &req, &Never).expect("emphasize");
        assert!(toward(&out.before.features, "age", "old").abs() < 1e-9);
        assert!((toward(&out.after.features, "age", "old") - 2.0).abs() < 1e-9);
        assert!(out.before.scores.iter().all(|s| s.abs() < 1e-9));
        assert_eq!(out.bvh.joints.len(), 22);
    }

    #[test]
    fn unknown_names_and_bad_amounts_are_typed_errors() {
        let (model, held) = model_and_held_out();
        let mut req = female(1.0);
        req.features[0].attribute = "mood".into();
        assert!(matches!(
            emphasize(&model, Some(&held.bvh), &req, &Never),
            Err(EmphasisError::UnknownAttribute { .. })
        ));
        let mut req = female(1.0);
        req.features[0].toward = "robot".into();
        assert!(matches!(
            emphasize(&model, Some(&held.bvh), &req, &Never),
            Err(EmphasisError::UnknownGroup { .. })
        ));
        assert!(matches!(
            emphasize(&model, Some(&held.bvh), &female(f64::NAN), &Never),
            Err(EmphasisError::OutOfRange {
                field: "amount",
                ..
            })
        ));
        let req = EmphasisRequest {
            components: vec![ComponentShift {
                index: 0,
                amount: 1.0,
            }],
            ..EmphasisRequest::default()
        };
        assert!(matches!(
            emphasize(&model, None, &req, &Never),
            Err(EmphasisError::UnknownComponent { index: 0, .. })
        ));
        let req = EmphasisRequest {
            cycles: 0,
            ..EmphasisRequest::default()
        };
        assert!(matches!(
            emphasize(&model, None, &req, &Never),
            Err(EmphasisError::OutOfRange {
                field: "cycles",
                ..
            })
        ));
        let req = EmphasisRequest {
            speed: 0.0,
            ..EmphasisRequest::default()
        };
        assert!(matches!(
            emphasize(&model, None, &req, &Never),
            Err(EmphasisError::OutOfRange { field: "speed", .. })
        ));
    }
}
