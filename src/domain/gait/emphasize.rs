//! Emphasising the features of a clip with a gait model (paper section 3.1,
//! SPEC section 5).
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

use serde::{Deserialize, Serialize};

use crate::domain::bvh::{Axis, Bvh};
use crate::domain::contact::FeetSpec;
use crate::domain::interrupt::{Interrupt, Never};
use crate::domain::motion::rotation::joint_rotation_order;
use crate::domain::motion::{
    clip_from_columns, resample_cycle_linear, root_position_channels, unwrapped_columns,
};

use super::cut::cycle_of;
use super::features::{AttributeFeature, GroupAxis};
use super::legs_root::legs_root;
use super::model::{CycleMode, GaitModel, TrainingError};
use super::score::{ClipScore, EmphasisError, clip_score};
use super::vectorise::{phased, roll, series_phase, to_euler};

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
    /// Derive the root's travel, height and bob from the synthesised legs
    /// (the feet found by these names; see [`super::legs_root`]) instead of
    /// keeping the input's. Default off: the input's root channels.
    pub root_from_legs: Option<FeetSpec>,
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
            root_from_legs: None,
        }
    }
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
    /// What the legs gave the root, when asked and the clip has legs.
    pub root_from_legs: Option<RootFromLegs>,
}

/// The root motion derived from the legs. Lengths in clip units
/// (centimetres for the Bandai clips).
#[derive(Debug, Clone, PartialEq)]
pub struct RootFromLegs {
    /// Horizontal travel per output cycle.
    pub travel_per_cycle: f64,
    /// The input cycle's own horizontal travel.
    pub input_travel_per_cycle: f64,
    /// Output cycle frames with no foot on the ground (bridged).
    pub flight_frames: usize,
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

/// The attribute's feature and its axis toward `toward` with the axis's
/// sign (see [`AttributeFeature::axis_toward`]).
pub(super) fn feature_axis<'a>(
    model: &'a GaitModel,
    attribute: &str,
    toward: &str,
) -> Result<(&'a AttributeFeature, &'a GroupAxis, f64), EmphasisError> {
    let feat = feature(model, attribute)?;
    let (axis, sign) = feat
        .axis_toward(toward)
        .ok_or_else(|| EmphasisError::UnknownGroup {
            attribute: attribute.to_string(),
            group: toward.to_string(),
            known: feat.groups.keys().cloned().collect::<Vec<_>>().join(", "),
        })?;
    Ok((feat, axis, sign))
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
        let (feat, axis, sign) = feature_axis(model, &f.attribute, &f.toward)?;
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

/// Emphasises a clip (or, with `input: None`, the model's mean walk). The
/// cycle search on the input stops with `TrainingError::Interrupted` when
/// `interrupt` says so.
pub fn emphasize(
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
    let f = model.frames;
    // The input's own vector on its own phase (None for the mean walk),
    // its vector on the model's phase and that phase (frames of F).
    let (cycle, own, x, phase) = match input {
        Some(bvh) => {
            let mode = req.cycle.unwrap_or(model.options.cycle);
            let c = cycle_of("input", bvh, mode, interrupt)?;
            let series = model.cycle_series(&c.bvh, "input")?;
            let phase = series_phase(&series, &model.mean_vector, f);
            let own = phased(&series, f, 0.0);
            (c, Some(own), phased(&series, f, phase), phase)
        }
        None => {
            let reference = model.reference()?;
            let mut c = cycle_of("reference", &reference, CycleMode::Whole, &Never)?;
            // The mean walk lasts the mean training cycle and is played on
            // the reference clip's phase.
            c.duration_s = model.speed.mean_s;
            let (_, phase) = model.vectorise_with_phase(&c.bvh, "reference")?;
            (c, None, model.mean_vector.clone(), phase)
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
    // Back from the model's phase to the input's: the change, un-rolled by
    // the same (fractional) phase, on the input's own vector, so that an
    // input left unchanged keeps its own samples.
    let x_input_phase = match own {
        Some(own) => {
            let change: Vec<f64> = x_new.iter().zip(&x).map(|(a, b)| a - b).collect();
            let change = roll(&change, f, -phase);
            own.iter().zip(&change).map(|(a, b)| a + b).collect()
        }
        None => roll(&x_new, f, -phase),
    };
    let (bvh, root_from_legs) = synthesise(
        model,
        &cycle.bvh,
        &x_input_phase,
        out_frames,
        req.cycles,
        req.root_from_legs.as_ref(),
    )?;
    Ok(Emphasis {
        bvh,
        before,
        after,
        input_cycle_frames: cycle.bvh.frames,
        output_cycle_frames: out_frames,
        root_from_legs,
    })
}

/// Builds the output clip from the input cycle and the new vector, the
/// root's translation from the legs when `legs` names them.
pub(super) fn synthesise(
    model: &GaitModel,
    cycle: &Bvh,
    x: &[f64],
    out_frames: usize,
    cycles: usize,
    legs: Option<&FeetSpec>,
) -> Result<(Bvh, Option<RootFromLegs>), EmphasisError> {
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
        *col = resample_cycle_linear(col, out_frames, drifts[c]);
    }
    let f = model.frames;
    let offsets = cycle.channel_offsets();
    for (ji, basis) in model.joints.iter().enumerate() {
        let coords: Vec<[f64; 3]> = {
            let axes: Vec<Vec<f64>> = (0..3)
                .map(|a| {
                    let start = (ji * 3 + a) * f;
                    resample_cycle_linear(&x[start..start + f], out_frames, 0.0)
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
    let mut root_from_legs = None;
    if let Some(spec) = legs {
        let one = clip_from_columns(cycle, cols.clone());
        if let Some(derived) = legs_root(cycle, &one, spec) {
            let input_travel = horizontal
                .iter()
                .map(|&c| drifts[c] * drifts[c])
                .sum::<f64>()
                .sqrt();
            for (c, values, drift) in derived.channels {
                cols[c] = values;
                drifts[c] = drift;
            }
            root_from_legs = Some(RootFromLegs {
                travel_per_cycle: derived.travel,
                input_travel_per_cycle: input_travel,
                flight_frames: derived.flight_frames,
            });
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
    Ok((clip_from_columns(cycle, looped), root_from_legs))
}
