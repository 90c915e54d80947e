//! Scoring a clip against a gait model, and emphasising its features
//! (paper section 3.1, SPEC section 5).
//!
//! A clip's vector is `x = mean + sum_k s_k v_k + r`, with `r` (the
//! individuality) outside the kept components. Emphasis changes the scores
//! `s` and keeps `r`:
//! - `shift`: move along an attribute axis (or a component) by `amount`
//!   standard deviations of the training projections, toward a named group;
//! - `scale`: the paper's `s_k -> amount * s_k` (on the attribute's named
//!   component for an attribute);
//! - `speed`: the cycle lasts `1 / speed` of the input's duration.
//!
//! The output is the input clip's skeleton and non-feature channels with the
//! kept joints' rotations rebuilt, one cycle repeated `cycles` times, the
//! body's horizontal position advancing by the cycle's own displacement
//! each time (a plain repeat: no seam smoothing is needed because the cycle
//! is resampled as a periodic signal).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::domain::bvh::{Axis, Bvh};
use crate::domain::features::AttributeFeature;
use crate::domain::interrupt::{Interrupt, Never};
use crate::domain::motion::rotation::joint_rotation_order;
use crate::domain::motion::{clip_from_columns, root_position_channels, unwrapped_columns};
use crate::domain::training::{
    CycleMode, GaitModel, TrainingError, cycle_of, cycle_of_with, resample_cycle_column, roll,
    to_euler,
};

/// Most looped cycles in one output.
pub const MAX_CYCLES: usize = 100;
/// Largest |amount| of one shift, in standard deviations (or scale factor).
pub const MAX_AMOUNT: f64 = 100.0;
/// Most frames in one output clip (all cycles).
pub const MAX_OUTPUT_FRAMES: usize = 100_000;
/// Speed factors allowed.
pub const SPEED_RANGE: (f64, f64) = (0.1, 10.0);

/// Move toward a group of a labelled attribute.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureShift {
    pub attribute: String,
    pub toward: String,
    pub amount: f64,
}

/// Move along (or scale) one component, numbered from 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComponentShift {
    pub index: usize,
    pub amount: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum EmphasisMode {
    #[default]
    Shift,
    Scale,
}

/// What to change.
#[derive(Debug, Clone, PartialEq)]
pub struct EmphasisRequest {
    pub features: Vec<FeatureShift>,
    pub components: Vec<ComponentShift>,
    /// Cycle duration factor: 1.25 makes the cycle 1/1.25 as long.
    pub speed: f64,
    pub mode: EmphasisMode,
    pub cycles: usize,
    /// How to cut the input (default: the model's training setting).
    pub cycle: Option<CycleMode>,
}

impl Default for EmphasisRequest {
    fn default() -> Self {
        EmphasisRequest {
            features: Vec::new(),
            components: Vec::new(),
            speed: 1.0,
            mode: EmphasisMode::Shift,
            cycles: 1,
            cycle: None,
        }
    }
}

/// Where a clip sits on one attribute axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureScore {
    /// Standard deviations of the training projections from their mean,
    /// positive toward `toward`.
    pub value: f64,
    pub toward: String,
    /// The group whose mean on the axis is nearest.
    pub group: String,
}

/// A clip scored against a model.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipScore {
    pub scores: Vec<f64>,
    pub features: BTreeMap<String, FeatureScore>,
    /// The individuality residual (outside the kept components).
    pub residual: Vec<f64>,
    /// Its norm (vector units).
    pub residual_norm: f64,
    /// Duration of the scored cycle, seconds.
    pub duration_s: f64,
    /// The duration in standard deviations of the training durations.
    pub speed_value: f64,
}

/// An emphasised clip and the scores around the change.
#[derive(Debug, Clone, PartialEq)]
pub struct Emphasis {
    pub bvh: Bvh,
    pub before: ClipScore,
    pub after: ClipScore,
    /// Frames of the input cycle and of one output cycle.
    pub input_cycle_frames: usize,
    pub output_cycle_frames: usize,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EmphasisError {
    #[error(transparent)]
    Training(#[from] TrainingError),
    #[error("the model has no attribute `{attribute}` (known: {known})")]
    UnknownAttribute { attribute: String, known: String },
    #[error("attribute `{attribute}` has no group `{group}` (known: {known})")]
    UnknownGroup {
        attribute: String,
        group: String,
        known: String,
    },
    #[error("component {index} does not exist; the model has {count} (numbered from 1)")]
    UnknownComponent { index: usize, count: usize },
    #[error("`{field}` is out of range: {reason}")]
    OutOfRange { field: &'static str, reason: String },
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The feature values of a score vector on every attribute of the model.
pub fn feature_scores(model: &GaitModel, scores: &[f64]) -> BTreeMap<String, FeatureScore> {
    model
        .features
        .iter()
        .filter_map(|f| {
            // Several groups: report the axis the clip leans toward most.
            let (axis, value) = f
                .axes
                .iter()
                .map(|a| (a, a.value(scores)))
                .max_by(|a, b| a.1.total_cmp(&b.1))?;
            let group = if f.groups.len() == 2 {
                axis.nearest_group(value)?.to_string()
            } else {
                axis.toward.clone()
            };
            Some((
                f.attribute.clone(),
                FeatureScore {
                    value,
                    toward: axis.toward.clone(),
                    group,
                },
            ))
        })
        .collect()
}

fn clip_score(model: &GaitModel, x: &[f64], duration_s: f64) -> Result<ClipScore, TrainingError> {
    let (scores, residual) = model.pca.decompose(x)?;
    let sd = if model.speed.sd_s > 0.0 {
        model.speed.sd_s
    } else {
        1.0
    };
    Ok(ClipScore {
        features: feature_scores(model, &scores),
        residual_norm: norm(&residual),
        residual,
        scores,
        duration_s,
        speed_value: (duration_s - model.speed.mean_s) / sd,
    })
}

/// Scores a clip: its cycle (cut as `mode` says, default the model's) in the
/// model's space.
pub fn score(
    model: &GaitModel,
    bvh: &Bvh,
    mode: Option<CycleMode>,
) -> Result<ClipScore, EmphasisError> {
    score_with(model, bvh, mode, &Never)
}

/// [`score`] whose cycle search stops when `interrupt` says so
/// (`TrainingError::Interrupted`).
pub fn score_with(
    model: &GaitModel,
    bvh: &Bvh,
    mode: Option<CycleMode>,
    interrupt: &dyn Interrupt,
) -> Result<ClipScore, EmphasisError> {
    let cycle = cycle_of_with("input", bvh, mode.unwrap_or(model.options.cycle), interrupt)?;
    let x = model.vectorise(&cycle.bvh, "input")?;
    Ok(clip_score(model, &x, cycle.duration_s)?)
}

fn feature<'a>(
    model: &'a GaitModel,
    attribute: &str,
) -> Result<&'a AttributeFeature, EmphasisError> {
    model
        .features
        .iter()
        .find(|f| f.attribute == attribute)
        .ok_or_else(|| EmphasisError::UnknownAttribute {
            attribute: attribute.to_string(),
            known: model
                .features
                .iter()
                .map(|f| f.attribute.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// Applies the requested changes to a score vector.
pub fn shifted_scores(
    model: &GaitModel,
    scores: &[f64],
    req: &EmphasisRequest,
) -> Result<Vec<f64>, EmphasisError> {
    let k = scores.len();
    let mut out = scores.to_vec();
    let check_amount = |a: f64| {
        if a.is_finite() && a.abs() <= MAX_AMOUNT {
            Ok(())
        } else {
            Err(EmphasisError::OutOfRange {
                field: "amount",
                reason: format!("{a} is not a finite number within +-{MAX_AMOUNT}"),
            })
        }
    };
    for f in &req.features {
        check_amount(f.amount)?;
        let feat = feature(model, &f.attribute)?;
        let (axis, sign) =
            feat.axis_toward(&f.toward)
                .ok_or_else(|| EmphasisError::UnknownGroup {
                    attribute: f.attribute.clone(),
                    group: f.toward.clone(),
                    known: feat.groups.keys().cloned().collect::<Vec<_>>().join(", "),
                })?;
        match req.mode {
            EmphasisMode::Shift => {
                for (o, d) in out.iter_mut().zip(&axis.direction) {
                    *o += sign * f.amount * axis.scale * d;
                }
            }
            EmphasisMode::Scale => out[feat.component] *= f.amount,
        }
    }
    for c in &req.components {
        check_amount(c.amount)?;
        if c.index == 0 || c.index > k {
            return Err(EmphasisError::UnknownComponent {
                index: c.index,
                count: k,
            });
        }
        let i = c.index - 1;
        match req.mode {
            EmphasisMode::Shift => out[i] += c.amount * model.pca.explained_variance[i].sqrt(),
            EmphasisMode::Scale => out[i] *= c.amount,
        }
    }
    Ok(out)
}

/// Emphasises a clip (or, with `input: None`, the model's mean walk).
pub fn emphasize(
    model: &GaitModel,
    input: Option<&Bvh>,
    req: &EmphasisRequest,
) -> Result<Emphasis, EmphasisError> {
    emphasize_with(model, input, req, &Never)
}

/// [`emphasize`] whose cycle search on the input stops when `interrupt`
/// says so (`TrainingError::Interrupted`).
pub fn emphasize_with(
    model: &GaitModel,
    input: Option<&Bvh>,
    req: &EmphasisRequest,
    interrupt: &dyn Interrupt,
) -> Result<Emphasis, EmphasisError> {
    if !(req.speed.is_finite() && req.speed >= SPEED_RANGE.0 && req.speed <= SPEED_RANGE.1) {
        return Err(EmphasisError::OutOfRange {
            field: "speed",
            reason: format!(
                "{} is outside {}..={}",
                req.speed, SPEED_RANGE.0, SPEED_RANGE.1
            ),
        });
    }
    if req.cycles == 0 || req.cycles > MAX_CYCLES {
        return Err(EmphasisError::OutOfRange {
            field: "cycles",
            reason: format!("{} is outside 1..={MAX_CYCLES}", req.cycles),
        });
    }
    let (cycle, x, shift) = match input {
        Some(bvh) => {
            let mode = req.cycle.unwrap_or(model.options.cycle);
            let c = cycle_of_with("input", bvh, mode, interrupt)?;
            let (x, shift) = model.vectorise_with_phase(&c.bvh, "input")?;
            (c, x, shift)
        }
        None => {
            let reference = model.reference()?;
            let mut c = cycle_of("reference", &reference, CycleMode::Whole)?;
            // The mean walk lasts the mean training cycle and is played on
            // the reference clip's phase.
            c.duration_s = model.speed.mean_s;
            let (_, shift) = model.vectorise_with_phase(&c.bvh, "reference")?;
            (c, model.mean_vector.clone(), shift)
        }
    };
    let before = clip_score(model, &x, cycle.duration_s)?;
    let (_, residual) = model.pca.decompose(&x).map_err(TrainingError::from)?;
    let target = shifted_scores(model, &before.scores, req)?;
    let fit = model
        .pca
        .reconstruct(&target)
        .map_err(TrainingError::from)?;
    let x_new: Vec<f64> = fit.iter().zip(&residual).map(|(a, b)| a + b).collect();
    let frame_time = cycle.bvh.frame_time;
    let out_frames = ((cycle.duration_s / req.speed) / frame_time)
        .round()
        .max(2.0) as usize;
    if out_frames.saturating_mul(req.cycles) > MAX_OUTPUT_FRAMES {
        return Err(EmphasisError::OutOfRange {
            field: "cycles",
            reason: format!(
                "{} cycles of {out_frames} frames exceed the limit of {MAX_OUTPUT_FRAMES} output frames",
                req.cycles
            ),
        });
    }
    let after = clip_score(model, &x_new, out_frames as f64 * frame_time)?;
    // Back from the model's phase to the input's.
    let f = model.frames;
    let x_input_phase = roll(&x_new, f, (f - shift % f) % f);
    let bvh = synthesise(model, &cycle.bvh, &x_input_phase, out_frames, req.cycles)?;
    Ok(Emphasis {
        bvh,
        before,
        after,
        input_cycle_frames: cycle.bvh.frames,
        output_cycle_frames: out_frames,
    })
}

/// Builds the output clip from the input cycle and the new vector.
fn synthesise(
    model: &GaitModel,
    cycle: &Bvh,
    x: &[f64],
    out_frames: usize,
    cycles: usize,
) -> Result<Bvh, EmphasisError> {
    let t_in = cycle.frames;
    let mut cols = unwrapped_columns(cycle);
    // The body's horizontal position advances by one stride per cycle.
    let horizontal: Vec<usize> = root_position_channels(cycle)
        .into_iter()
        .filter(|&c| matches!(cycle.channel_layout()[c].1.axis, Axis::X | Axis::Z))
        .collect();
    let mut drifts = vec![0.0; cols.len()];
    for &c in &horizontal {
        let col = &cols[c];
        drifts[c] = (col[t_in - 1] - col[0]) * t_in as f64 / (t_in - 1) as f64;
    }
    for (c, col) in cols.iter_mut().enumerate() {
        *col = resample_cycle_column(col, out_frames, drifts[c]);
    }
    let f = model.frames;
    let offsets = cycle.channel_offsets();
    for (ji, basis) in model.joints.iter().enumerate() {
        let coords: Vec<[f64; 3]> = {
            let axes: Vec<Vec<f64>> = (0..3)
                .map(|a| {
                    let start = (ji * 3 + a) * f;
                    resample_cycle_column(&x[start..start + f], out_frames, 0.0)
                })
                .collect();
            (0..out_frames)
                .map(|i| [axes[0][i], axes[1][i], axes[2][i]])
                .collect()
        };
        let j = cycle
            .joint_index(&basis.joint)
            .ok_or_else(|| TrainingError::MissingJoint {
                clip: "input".into(),
                joint: basis.joint.clone(),
            })?;
        let (_, slots) =
            joint_rotation_order(&cycle.joints[j]).ok_or_else(|| TrainingError::MissingJoint {
                clip: "input".into(),
                joint: basis.joint.clone(),
            })?;
        let near = slots.map(|s| cols[offsets[j] + s][0]);
        let triples = to_euler(basis, model.options.representation, &coords, near)?;
        for (a, &s) in slots.iter().enumerate() {
            cols[offsets[j] + s] = triples.iter().map(|t| t[a]).collect();
        }
    }
    let looped: Vec<Vec<f64>> = cols
        .iter()
        .enumerate()
        .map(|(c, col)| {
            let drift = drifts[c];
            (0..cycles)
                .flat_map(|k| col.iter().map(move |v| v + k as f64 * drift))
                .collect()
        })
        .collect();
    Ok(clip_from_columns(cycle, looped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::bvh;
    use crate::domain::features::FeatureParams;
    use crate::domain::motion::rotation_channels;
    use crate::domain::training::tests::synthetic_set;
    use crate::domain::training::{TrainingClip, TrainingOptions, train};

    /// A model of 39 walkers and the held-out 40th (a young male).
    fn model_and_held_out() -> (GaitModel, TrainingClip) {
        let mut clips = synthetic_set();
        let held = clips.remove(clips.len() - 1);
        let model = train(
            &clips,
            &TrainingOptions::default(),
            &FeatureParams::default(),
        )
        .expect("train");
        (model, held)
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
        let out = emphasize(&model, Some(&held.bvh), &female(3.0)).expect("emphasize");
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
        let again = score(&model, &back, Some(CycleMode::Whole)).expect("score");
        let moved_again = toward(&again.features, "gender", "female")
            - toward(&out.before.features, "gender", "female");
        assert!(
            (moved_again - 3.0).abs() < 0.5,
            "re-scored move {moved_again}"
        );
    }

    #[test]
    fn scale_mode_multiplies_the_named_components() {
        let (model, held) = model_and_held_out();
        let req = EmphasisRequest {
            components: vec![ComponentShift {
                index: 2,
                amount: 2.0,
            }],
            mode: EmphasisMode::Scale,
            ..EmphasisRequest::default()
        };
        let out = emphasize(&model, Some(&held.bvh), &req).expect("emphasize");
        assert!((out.after.scores[1] - 2.0 * out.before.scores[1]).abs() < 1e-9);
        assert!((out.after.scores[0] - out.before.scores[0]).abs() < 1e-9);
    }

    #[test]
    fn four_cycles_travel_four_strides_and_the_loop_has_no_seam_jump() {
        let (model, held) = model_and_held_out();
        let out = emphasize(
            &model,
            Some(&held.bvh),
            &EmphasisRequest {
                cycles: 4,
                ..female(2.0)
            },
        )
        .expect("emphasize");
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
        let (model, held) = model_and_held_out();
        let out = emphasize(
            &model,
            Some(&held.bvh),
            &EmphasisRequest {
                speed: 1.25,
                ..EmphasisRequest::default()
            },
        )
        .expect("emphasize");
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
        let out = emphasize(&model, None, &req).expect("emphasize");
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
            emphasize(&model, Some(&held.bvh), &req),
            Err(EmphasisError::UnknownAttribute { .. })
        ));
        let mut req = female(1.0);
        req.features[0].toward = "robot".into();
        assert!(matches!(
            emphasize(&model, Some(&held.bvh), &req),
            Err(EmphasisError::UnknownGroup { .. })
        ));
        assert!(matches!(
            emphasize(&model, Some(&held.bvh), &female(f64::NAN)),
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
            emphasize(&model, None, &req),
            Err(EmphasisError::UnknownComponent { index: 0, .. })
        ));
        let req = EmphasisRequest {
            cycles: 0,
            ..EmphasisRequest::default()
        };
        assert!(matches!(
            emphasize(&model, None, &req),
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
            emphasize(&model, None, &req),
            Err(EmphasisError::OutOfRange { field: "speed", .. })
        ));
    }
}
