//! Scoring a clip against a gait model (paper section 3.1, SPEC section 5):
//! its cycle's PCA scores, where it sits on each attribute axis, its
//! individuality residual and its speed.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::domain::bvh::Bvh;
use crate::domain::interrupt::Interrupt;

use super::cut::cycle_of;
use super::model::{CycleMode, GaitModel, TrainingError};

/// Why a clip could not be scored or emphasised with a model.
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

pub(super) fn clip_score(
    model: &GaitModel,
    x: &[f64],
    duration_s: f64,
) -> Result<ClipScore, TrainingError> {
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
/// model's space. The cycle search stops with `TrainingError::Interrupted`
/// when `interrupt` says so.
pub fn score(
    model: &GaitModel,
    bvh: &Bvh,
    mode: Option<CycleMode>,
    interrupt: &dyn Interrupt,
) -> Result<ClipScore, EmphasisError> {
    let cycle = cycle_of("input", bvh, mode.unwrap_or(model.options.cycle), interrupt)?;
    let x = model.vectorise(&cycle.bvh, "input")?;
    Ok(clip_score(model, &x, cycle.duration_s)?)
}
