//! Many sampled individuals from a gait model (`POST /v1/variations`,
//! `motionsmith variations`; issue 16): each one's walk as a seamless,
//! foot-locked loop with its scores and features.
//!
//! The answer is JSON only, `{"variations": [{"bvh", "report"}]}`: `bvh`
//! and `gltf`/`glb` hold one clip, so asking for them is a 422
//! (`variations/format`); `bvh_form` picks the BVH text of every walk.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::{ClipFormat, Output, OutputOptions};
use super::gait::{FeatureValue, SpeedValue};
use super::ground::{self, Ground, GroundOut, GroundParams};
use super::problem::Problem;
use crate::domain::contact;
use crate::domain::gait::{
    self, FeatureCondition, FeatureScore, GaitModel, MAX_COUNT, MAX_WALK_CYCLES, Pace,
    SampleRequest, SpeedCondition, WALK_RELEASE_S, WalkBase, WalkLock,
};
use crate::domain::interrupt::{self, Interrupt};

/// Cycles of each walk unless asked otherwise.
pub const DEFAULT_CYCLES: usize = 4;
/// Seed unless asked otherwise.
pub const DEFAULT_SEED: u64 = 0;
/// Spread of a condition unless asked otherwise (standard deviations):
/// every individual at `amount`.
pub const DEFAULT_SPREAD: f64 = 0.0;
/// Most frames of all walks of one answer together (about 1.3 kB of BVH
/// text each for a Bandai skeleton: about 40 MB).
pub const MAX_TOTAL_FRAMES: usize = 30_000;

/// Condition one attribute: `{"attribute": "gender", "toward": "female",
/// "amount": 1.5, "spread": 0.5}` puts the individuals' positions on the
/// gender axis around 1.5 standard deviations toward female, with a
/// standard deviation of 0.5.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct FeatureConditionIn {
    pub attribute: String,
    pub toward: String,
    /// Mean position, standard deviations of the training clips on the axis.
    pub amount: f64,
    /// Standard deviation of the positions (default 0: all at `amount`).
    #[serde(default)]
    pub spread: Option<f64>,
}

/// `fast` (shorter cycles than the training mean) or `slow`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum PaceIn {
    Fast,
    Slow,
}

/// Condition the cycle duration: `{"toward": "fast", "amount": 1}` is one
/// standard deviation of the training cycle durations shorter than their
/// mean.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct SpeedConditionIn {
    pub toward: PaceIn,
    pub amount: f64,
    /// Standard deviation (default 0).
    #[serde(default)]
    pub spread: Option<f64>,
}

/// The variations request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct VariationsBody {
    /// A model cached here (from `analyze` or `import`).
    #[serde(default)]
    pub model_id: Option<String>,
    /// Or the exported model itself.
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub model: Option<GaitModel>,
    /// How many individuals (1..=100).
    pub count: usize,
    /// Seed of the draw (default 0): the same seed and request give the
    /// same bytes. The whole batch is drawn together (its draws spread
    /// evenly over the distribution), so individual `i` depends on `count`.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Cycles of each walk (default 4, at most 20).
    #[serde(default)]
    pub cycles: Option<usize>,
    /// Conditions on attribute axes (each attribute once).
    #[serde(default)]
    pub features: Vec<FeatureConditionIn>,
    /// A condition on the cycle duration.
    #[serde(default)]
    pub speed: Option<SpeedConditionIn>,
    #[serde(flatten)]
    pub ground: GroundParams,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// One individual.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct VariationReport {
    /// Its place in the batch, from 0.
    pub index: usize,
    /// Its scores on each component (numbered from 1): the drawn ones on
    /// the model's phase, as `POST /v1/score` reads its walk back (the
    /// walk is drawn so that, foot-locked, it scores back these, to about
    /// 0.3 standard deviations of a component).
    pub scores: Vec<f64>,
    /// Where it sits on each attribute axis (scored on the model).
    pub features: BTreeMap<String, FeatureValue>,
    /// Its cycle duration (`value`: standard deviations of the training
    /// durations, positive slower).
    pub speed: SpeedValue,
    pub cycles: usize,
    /// Frames of one cycle.
    pub cycle_frames: usize,
    /// Frames of its cycle skipped at the start, so walkers side by side
    /// do not step in unison.
    pub phase_offset_frames: usize,
    /// Horizontal travel per cycle from its legs (clip units, centimetres
    /// for the Bandai clips); absent when no legs were found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub travel_per_cycle: Option<f64>,
    /// Foot contacts, measures and foot locking (on the reference clip's
    /// floor, the same for every walker).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
}

/// One individual's walk and report.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct Variation {
    pub bvh: String,
    pub report: VariationReport,
}

/// The variations answer.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct VariationsResponse {
    pub variations: Vec<Variation>,
}

fn values(m: &BTreeMap<String, FeatureScore>) -> BTreeMap<String, FeatureValue> {
    m.iter().map(|(k, v)| (k.clone(), v.into())).collect()
}

impl VariationsBody {
    /// The domain's sampling request.
    pub fn sample_request(&self) -> SampleRequest {
        SampleRequest {
            count: self.count,
            seed: self.seed.unwrap_or(DEFAULT_SEED),
            features: self
                .features
                .iter()
                .map(|f| FeatureCondition {
                    attribute: f.attribute.clone(),
                    toward: f.toward.clone(),
                    amount: f.amount,
                    spread: f.spread.unwrap_or(DEFAULT_SPREAD),
                })
                .collect(),
            speed: self.speed.as_ref().map(|s| SpeedCondition {
                toward: match s.toward {
                    PaceIn::Fast => Pace::Fast,
                    PaceIn::Slow => Pace::Slow,
                },
                amount: s.amount,
                spread: s.spread.unwrap_or(DEFAULT_SPREAD),
            }),
        }
    }

    /// The operation behind `POST /v1/variations` and `motionsmith
    /// variations` once the model is resolved and the output decided;
    /// stops between walks when `interrupt` says so.
    pub fn variations(
        &self,
        model: &GaitModel,
        output: &Output,
        interrupt: &dyn Interrupt,
    ) -> Result<VariationsResponse, Problem> {
        if output.format != ClipFormat::Json {
            return Err(Problem::unprocessable(
                "variations answers JSON only (`{\"variations\": [{\"bvh\", \"report\"}]}`): \
                 bvh, gltf and glb hold one clip; leave `format` out or ask for `json` \
                 (`bvh_form` picks the BVH text)",
            )
            .with_type("variations/format")
            .in_field("format"));
        }
        output.check()?;
        let cycles = self.cycles.unwrap_or(DEFAULT_CYCLES);
        if cycles == 0 || cycles > MAX_WALK_CYCLES {
            return Err(Problem::unprocessable(format!(
                "`cycles` is {cycles}, outside 1..={MAX_WALK_CYCLES}"
            ))
            .with_type("variations/invalid")
            .in_field("cycles"));
        }
        if self.count == 0 || self.count > MAX_COUNT {
            return Err(Problem::unprocessable(format!(
                "`count` is {}, outside 1..={MAX_COUNT}",
                self.count
            ))
            .with_type("variations/invalid")
            .in_field("count"));
        }
        let individuals = gait::sample(model, &self.sample_request())?;
        let base = WalkBase::new(model)?;
        let frame_time = base.reference_cycle().frame_time;
        let total: f64 = individuals
            .iter()
            .map(|i| (i.duration_s / frame_time).round().max(2.0) * cycles as f64)
            .sum();
        if total > MAX_TOTAL_FRAMES as f64 {
            return Err(Problem::unprocessable(format!(
                "{} walks of {cycles} cycles make {total} frames, above the limit of \
                 {MAX_TOTAL_FRAMES}: ask for fewer walks or cycles",
                self.count
            ))
            .with_type("variations/invalid")
            .in_field("count"));
        }
        let mut plan = self.ground.plan();
        plan.release_s = WALK_RELEASE_S;
        let floor = plan
            .wants_feet()
            .then(|| contact::common_floor(&[base.reference_cycle()], &plan.feet))
            .flatten();
        let lock_options = plan.lock_options();
        let lock = plan.foot_lock.then_some(WalkLock {
            floors: floor.as_ref(),
            options: &lock_options,
        });
        let mut variations = Vec::with_capacity(individuals.len());
        for (index, individual) in individuals.iter().enumerate() {
            interrupt::check(interrupt)?;
            let walk = base.walk(individual, cycles, &plan.feet, lock)?;
            let at = Ground {
                floors: floor.as_ref(),
                cycle_frames: Some(walk.cycle_frames as f64),
            };
            let (clip, ground) = ground::apply(walk.bvh, &plan, at)?;
            let s = &walk.score;
            variations.push(Variation {
                bvh: output.bvh_text(&clip),
                report: VariationReport {
                    index,
                    scores: s.scores.clone(),
                    features: values(&s.features),
                    speed: SpeedValue {
                        duration_s: s.duration_s,
                        value: s.speed_value,
                    },
                    cycles,
                    cycle_frames: walk.cycle_frames,
                    phase_offset_frames: walk.phase_offset_frames,
                    travel_per_cycle: walk.root_from_legs.map(|r| r.travel_per_cycle),
                    ground,
                },
            });
        }
        Ok(VariationsResponse { variations })
    }
}
