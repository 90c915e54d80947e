//! The gait operations on one clip and a model: emphasize and score
//! (`POST /v1/emphasize`, `POST /v1/score`, and the CLI subcommands).
//!
//! Both name the model by `model_id` (the service's cache) or carry the
//! exported `model` inline, so no replica needs sticky sessions.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::analyze::CycleModeDoc;
use super::answer::{ClipAnswer, OutputOptions};
use super::ground::{Ground, GroundOut, GroundParams};
use super::parse_clip;
use super::problem::Problem;
use super::retarget::{
    RetargetedInto, RetargetedOnto, TargetParams, into_skeleton_of, model_reference, parse_rest_of,
};
use crate::domain::bvh::BvhLimits;
use crate::domain::contact;
use crate::domain::gait::{
    self, ComponentShift, CycleMode, EmphasisMode, EmphasisRequest, FeatureScore, FeatureShift,
    GaitModel,
};
use crate::domain::interrupt::Interrupt;

/// Move toward a group: `{"attribute": "gender", "toward": "female", "amount": 3}`
/// is 3 standard deviations toward the female group.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct FeatureShiftIn {
    pub attribute: String,
    pub toward: String,
    pub amount: f64,
}

/// Move along (shift) or multiply (scale) a component, numbered from 1.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct ComponentShiftIn {
    pub index: usize,
    pub amount: f64,
}

/// `shift` or `scale` (mirrors the domain's `EmphasisMode`, which cannot
/// derive `ToSchema`; never constructed).
#[allow(dead_code)]
#[derive(ToSchema)]
#[schema(as = EmphasisMode, rename_all = "lowercase")]
pub enum EmphasisModeDoc {
    Shift,
    Scale,
}

/// The emphasize request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct EmphasizeBody {
    /// A model cached here (from `analyze` or `import`).
    #[serde(default)]
    pub model_id: Option<String>,
    /// Or the exported model itself.
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub model: Option<GaitModel>,
    /// The clip to emphasise; without it, the model's mean walk. A clip on
    /// another skeleton than the model's is retargeted into the model's
    /// first (see `retargeted` in the report).
    #[serde(default)]
    pub bvh: Option<String>,
    /// When `bvh` is on another skeleton: any clip on that skeleton whose
    /// first frame is its rest pose (default: `bvh`'s own first frame), as
    /// in `POST /v1/retarget`.
    #[serde(default)]
    pub bvh_rest: Option<String>,
    #[serde(default)]
    pub features: Vec<FeatureShiftIn>,
    #[serde(default)]
    pub components: Vec<ComponentShiftIn>,
    /// Cycle duration factor (default 1): 1.25 plays the cycle in 1/1.25 of
    /// its time.
    #[serde(default)]
    pub speed: Option<f64>,
    /// `shift` (default: standard deviations along an axis) or `scale`
    /// (the paper's s_k -> amount * s_k).
    #[serde(default)]
    #[schema(value_type = Option<EmphasisModeDoc>)]
    pub mode: Option<EmphasisMode>,
    /// Looped cycles in the output (default 1), the body advancing.
    #[serde(default)]
    pub cycles: Option<usize>,
    /// How to cut the input: `auto` (extract one cycle) or `whole`
    /// (default: the model's training setting).
    #[serde(default)]
    #[schema(value_type = Option<CycleModeDoc>)]
    pub cycle: Option<CycleMode>,
    #[serde(flatten)]
    pub ground: GroundParams,
    #[serde(flatten)]
    pub target: TargetParams,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// Where a clip sits on an attribute axis.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FeatureValue {
    /// Standard deviations of the training clips from their mean, toward `toward`.
    pub value: f64,
    pub toward: String,
    /// The group whose mean is nearest.
    pub group: String,
}

impl From<&FeatureScore> for FeatureValue {
    fn from(s: &FeatureScore) -> Self {
        FeatureValue {
            value: s.value,
            toward: s.toward.clone(),
            group: s.group.clone(),
        }
    }
}

/// The speed feature of a clip.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SpeedValue {
    /// Cycle duration, seconds.
    pub duration_s: f64,
    /// In standard deviations of the training durations.
    pub value: f64,
}

/// What emphasize did.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct EmphasizeReport {
    pub scores_before: Vec<f64>,
    pub scores_after: Vec<f64>,
    pub features_before: BTreeMap<String, FeatureValue>,
    pub features_after: BTreeMap<String, FeatureValue>,
    /// Frames of the input cycle and of one output cycle.
    pub input_cycle_frames: usize,
    pub output_cycle_frames: usize,
    pub cycles: usize,
    /// Foot contacts, measures and foot locking (on the input's floor, or
    /// on the target's own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
    /// Present when `bvh` was on another skeleton than the model's: it was
    /// retargeted into the model's skeleton (its reference clip's first
    /// frame the rest pose) before emphasis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retargeted: Option<RetargetedInto>,
    /// Present with `target`: the result was delivered on it, retargeted
    /// from the model's skeleton (its reference clip's first frame the
    /// rest pose).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_target: Option<RetargetedOnto>,
}

/// The score request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct ScoreBody {
    #[serde(default)]
    pub model_id: Option<String>,
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub model: Option<GaitModel>,
    pub bvh: String,
    /// When `bvh` is on another skeleton: any clip on that skeleton whose
    /// first frame is its rest pose (default: `bvh`'s own first frame), as
    /// in `POST /v1/retarget`. Give the `target` an emphasis was delivered
    /// on to score it as the model's skeleton had it.
    #[serde(default)]
    pub bvh_rest: Option<String>,
    /// `auto` or `whole` (default: the model's training setting).
    #[serde(default)]
    #[schema(value_type = Option<CycleModeDoc>)]
    pub cycle: Option<CycleMode>,
}

/// Where a clip sits in the model.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ScoreResponse {
    /// Scores on each component (numbered from 1).
    pub scores: Vec<f64>,
    pub features: BTreeMap<String, FeatureValue>,
    pub speed: SpeedValue,
    /// Norm of the part of the clip outside the kept components.
    pub residual_norm: f64,
    /// Present when the clip was on another skeleton than the model's: it
    /// was retargeted into the model's skeleton (its reference clip's first
    /// frame the rest pose) before scoring.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retargeted: Option<RetargetedInto>,
}

impl EmphasizeBody {
    /// The operation behind `POST /v1/emphasize` and `motionsmith
    /// emphasize` once the model is resolved: parses `bvh` if given and
    /// emphasises it (or the model's mean walk); the cycle search stops
    /// when `interrupt` says so.
    pub fn emphasize(
        &self,
        model: &GaitModel,
        limits: &BvhLimits,
        interrupt: &dyn Interrupt,
    ) -> Result<ClipAnswer<EmphasizeReport>, Problem> {
        let (input, retargeted) = match &self.bvh {
            Some(text) => {
                let clip = parse_clip(text, limits).map_err(|e| e.in_field("bvh"))?;
                let rest = parse_rest_of(self.bvh_rest.as_deref(), &clip, "bvh_rest", limits)?;
                let (clip, retargeted) = into_skeleton_of(clip, model, rest.as_ref())?;
                (Some(clip), retargeted)
            }
            None => (None, None),
        };
        let target = self.target.parse(limits)?;
        let model_rest = target
            .as_ref()
            .map(|_| model_reference(model))
            .transpose()?;
        let plan = self.ground.plan();
        let d = EmphasisRequest::default();
        let req = EmphasisRequest {
            // With foot locking, the body travels over the planted feet.
            root_from_legs: plan.foot_lock.then(|| plan.feet.clone()),
            features: self
                .features
                .iter()
                .map(|f| FeatureShift {
                    attribute: f.attribute.clone(),
                    toward: f.toward.clone(),
                    amount: f.amount,
                })
                .collect(),
            components: self
                .components
                .iter()
                .map(|c| ComponentShift {
                    index: c.index,
                    amount: c.amount,
                })
                .collect(),
            speed: self.speed.unwrap_or(d.speed),
            mode: self.mode.unwrap_or(d.mode),
            cycles: self.cycles.unwrap_or(d.cycles),
            cycle: self.cycle,
        };
        let out = gait::emphasize(model, input.as_ref(), &req, interrupt)?;
        let floor = match (&input, plan.wants_feet()) {
            (Some(clip), true) => contact::common_floor(&[clip], &plan.feet),
            _ => None,
        };
        let at = Ground {
            floors: floor.as_ref(),
            cycle_frames: Some(out.output_cycle_frames as f64),
        };
        let (clip, ground, on_target) =
            self.target
                .deliver(target.as_ref(), out.bvh, model_rest.as_ref(), &plan, at)?;
        let report = EmphasizeReport {
            ground,
            retargeted,
            on_target,
            features_before: values(&out.before.features),
            features_after: values(&out.after.features),
            scores_before: out.before.scores,
            scores_after: out.after.scores,
            input_cycle_frames: out.input_cycle_frames,
            output_cycle_frames: out.output_cycle_frames,
            cycles: req.cycles,
        };
        Ok(ClipAnswer {
            clip,
            report,
            plot: None,
        })
    }
}

impl ScoreBody {
    /// The operation behind `POST /v1/score` and `motionsmith score` once
    /// the model is resolved; the cycle search stops when `interrupt` says
    /// so.
    pub fn score(
        &self,
        model: &GaitModel,
        limits: &BvhLimits,
        interrupt: &dyn Interrupt,
    ) -> Result<ScoreResponse, Problem> {
        let clip = parse_clip(&self.bvh, limits).map_err(|e| e.in_field("bvh"))?;
        let rest = parse_rest_of(self.bvh_rest.as_deref(), &clip, "bvh_rest", limits)?;
        let (clip, retargeted) = into_skeleton_of(clip, model, rest.as_ref())?;
        let s = gait::score(model, &clip, self.cycle, interrupt)?;
        Ok(ScoreResponse {
            retargeted,
            features: values(&s.features),
            scores: s.scores,
            speed: SpeedValue {
                duration_s: s.duration_s,
                value: s.speed_value,
            },
            residual_norm: s.residual_norm,
        })
    }
}

fn values(m: &BTreeMap<String, FeatureScore>) -> BTreeMap<String, FeatureValue> {
    m.iter().map(|(k, v)| (k.clone(), v.into())).collect()
}
