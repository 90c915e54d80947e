//! Walks of sampled individuals (issue 16): each [`Individual`] of
//! [`super::sample`] becomes a seamless loop of whole cycles on the
//! model's reference skeleton, its kept joints rebuilt from its scores,
//! lasting its own cycle duration, starting at its own phase, the root's
//! travel, height and bob derived from its legs.
//!
//! No input clip is needed: the model's reference cycle (one cycle of the
//! most average training walk) gives the skeleton and the channels outside
//! the model, exactly as emphasis of the mean walk uses it. Foot locking
//! is the operations layer's (`ops::ground`), as for every edit.

use crate::domain::bvh::Bvh;
use crate::domain::contact::FeetSpec;
use crate::domain::interrupt::Never;

use super::cut::cycle_of;
use super::emphasize::{MAX_OUTPUT_FRAMES, RootFromLegs, synthesise};
use super::model::{CycleMode, GaitModel, TrainingError};
use super::sample::Individual;
use super::score::{ClipScore, EmphasisError, clip_score};
use super::vectorise::{best_phase, roll};

/// Most cycles in one walk.
pub const MAX_WALK_CYCLES: usize = 20;

/// The reference cycle of a model, prepared once for many walks.
#[derive(Debug, Clone)]
pub struct WalkBase<'m> {
    model: &'m GaitModel,
    /// The reference cycle (skeleton, channels outside the model).
    cycle: Bvh,
    /// The reference cycle's phase against the model's, to the nearest
    /// whole frame of F.
    phase: f64,
    /// The mean walk's part outside the kept components (zero with mean
    /// centring), kept so that zero deviation gives the mean walk.
    residual: Vec<f64>,
}

/// One individual's walk.
#[derive(Debug, Clone, PartialEq)]
pub struct Walk {
    /// `cycles` whole cycles, the body advancing; its last frame runs on
    /// into its first shifted by the travel of `cycles` cycles.
    pub bvh: Bvh,
    /// Frames of one cycle.
    pub cycle_frames: usize,
    /// Frames of its cycle skipped at the start (its phase offset).
    pub phase_offset_frames: usize,
    /// The individual in the model: its scores, features and speed, on
    /// the model's phase (as [`super::score`] reads the walk back).
    pub score: ClipScore,
    /// What the legs gave the root (`None` when no legs were found).
    pub root_from_legs: Option<RootFromLegs>,
}

impl<'m> WalkBase<'m> {
    /// Parses and phases the model's reference cycle.
    pub fn new(model: &'m GaitModel) -> Result<Self, EmphasisError> {
        let reference = model.reference()?;
        let cycle = cycle_of("reference", &reference, CycleMode::Whole, &Never)?.bvh;
        // Rounded to whole frames of F: the walk's kept joints are then
        // the draw's own samples (a walk of F frames reads back its report
        // exactly), and the reference's other channels (toes, fingers) are
        // less than half a frame of F off them.
        let (_, phase) = model.vectorise_with_phase(&cycle, "reference")?;
        let phase = phase.round() % model.frames as f64;
        let (_, residual) = model
            .pca
            .decompose(&model.mean_vector)
            .map_err(TrainingError::from)?;
        Ok(WalkBase {
            model,
            cycle,
            phase,
            residual,
        })
    }

    /// The reference cycle: its floor is the floor every walk stands on.
    pub fn reference_cycle(&self) -> &Bvh {
        &self.cycle
    }

    /// The walk of `individual`: `cycles` cycles of its own duration, from
    /// its phase, the root following the legs found by `feet`.
    pub fn walk(
        &self,
        individual: &Individual,
        cycles: usize,
        feet: &FeetSpec,
    ) -> Result<Walk, EmphasisError> {
        let model = self.model;
        if cycles == 0 || cycles > MAX_WALK_CYCLES {
            return Err(EmphasisError::OutOfRange {
                field: "cycles",
                reason: format!("{cycles} is outside 1..={MAX_WALK_CYCLES}"),
            });
        }
        let fit = model
            .pca
            .reconstruct(&individual.scores)
            .map_err(TrainingError::from)?;
        let x: Vec<f64> = fit.iter().zip(&self.residual).map(|(a, b)| a + b).collect();
        let frame_time = self.cycle.frame_time;
        let frames = (individual.duration_s / frame_time).round().max(2.0) as usize;
        if frames.saturating_mul(cycles + 1) > MAX_OUTPUT_FRAMES {
            return Err(EmphasisError::OutOfRange {
                field: "cycles",
                reason: format!(
                    "{cycles} cycles of {frames} frames exceed the limit of {MAX_OUTPUT_FRAMES} frames"
                ),
            });
        }
        let f = model.frames;
        // The walk scored as score reads it back: on the model's phase (see
        // `vectorise::series_phase`). Draws from the components of rows on
        // that phase are on it too, up to the alignment's tolerance.
        let on_phase = roll(&x, f, best_phase(&x, &model.mean_vector, f));
        let score = clip_score(model, &on_phase, frames as f64 * frame_time)?;
        let x_reference_phase = roll(&x, f, -self.phase);
        let offset = ((individual.phase.clamp(0.0, 1.0) * frames as f64) as usize) % frames;
        // One cycle more than asked, cut at the offset: still whole cycles.
        let extra = usize::from(offset > 0);
        let (looped, root_from_legs) = synthesise(
            model,
            &self.cycle,
            &x_reference_phase,
            frames,
            cycles + extra,
            Some(feet),
        )?;
        Ok(Walk {
            bvh: looped.slice_frames(offset, offset + cycles * frames),
            cycle_frames: frames,
            phase_offset_frames: offset,
            score,
            root_from_legs,
        })
    }
}
