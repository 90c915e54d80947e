//! Walks of sampled individuals (issue 16): each [`Individual`] of
//! [`super::sample`] becomes a seamless loop of whole cycles on the
//! model's reference skeleton, its kept joints rebuilt from its scores,
//! lasting its own cycle duration, starting at its own phase, the root's
//! travel, height and bob derived from its legs.
//!
//! No input clip is needed: the model's reference cycle (one cycle of the
//! most average training walk) gives the skeleton and the channels outside
//! the model, exactly as emphasis of the mean walk uses it. Foot locking
//! is the operations layer's (`ops::ground`), as for every edit; given the
//! lock it will run ([`WalkLock`]), a walk is drawn so that its locked
//! walk scores back its draw. Pinning the stance feet changes the legs'
//! rotations, which the model reads as style: on the 175 shared walks the
//! lock of edits (0.2 s release) moves component 10 of every walker by
//! about -1.0 standard deviations, spread over walkers by 0.6-0.8, which
//! took the written walks' variance to 1.23-1.46 of the model's on seeds
//! 1..=9. Walkers are released over [`WALK_RELEASE_S`] instead, and each
//! walk is made twice: a probe of [`PROBE_CYCLES`] cycles is locked and
//! scored, and the walk is drawn again with its scores moved by the draw
//! minus the probe's (one fixed-point step); the lock then takes the style
//! back to the draw, up to how differently it treats the two draws (RMS
//! 0.23-0.36 standard deviations on the worst component, variance
//! 0.84-1.26 of the model's on seeds 1..=9). A second step would halve
//! that again for another synthesis and lock per walker.

use crate::domain::bvh::Bvh;
use crate::domain::contact::{self, FeetSpec, Floors, FootLockOptions};
use crate::domain::interrupt::Never;

use super::cut::cycle_of;
use super::emphasize::{MAX_OUTPUT_FRAMES, RootFromLegs, synthesise};
use super::model::{CycleMode, GaitModel, TrainingError};
use super::sample::Individual;
use super::score::{ClipScore, EmphasisError, clip_score};
use super::vectorise::{best_phase, roll};

/// Most cycles in one walk.
pub const MAX_WALK_CYCLES: usize = 20;

/// Seconds over which a walker's foot returns to its own motion after
/// lift-off (the foot lock's `release_s`; 0.2 s for edits of captured
/// clips). A synthesised walker's root follows its legs, so its feet are
/// already nearly still in stance (0.1-0.3 cm of slide per contact frame
/// before locking) and the release only has to absorb a small offset; the
/// shorter release changes the swing less, which halves the lock's move of
/// the walker's style (component 10: -0.8 instead of -1.1 standard
/// deviations, spread 0.5 instead of 0.75) and lets one compensation step
/// bring the written walks' variance within 30% of the model's.
pub const WALK_RELEASE_S: f64 = 0.1;

/// Cycles of the locked probe of a walk: its second cycle, past the first
/// strike's pin, is the locked cycle every later one repeats.
pub const PROBE_CYCLES: usize = 2;

/// The foot lock a walk will be answered with (the operations layer runs
/// it on the walk [`WalkBase::walk`] gives): pins on `floors` (the
/// walk's own when `None`) with `options`.
#[derive(Debug, Clone, Copy)]
pub struct WalkLock<'a> {
    pub floors: Option<&'a Floors>,
    pub options: &'a FootLockOptions,
}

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

    /// The model vector of a draw's scores (the mean walk's residual added).
    fn vector(&self, scores: &[f64]) -> Result<Vec<f64>, EmphasisError> {
        let fit = self
            .model
            .pca
            .reconstruct(scores)
            .map_err(TrainingError::from)?;
        Ok(fit.iter().zip(&self.residual).map(|(a, b)| a + b).collect())
    }

    /// The scores (on the model's phase) of the second cycle of `x` (a
    /// draw's vector) synthesised as [`PROBE_CYCLES`] cycles
    /// of `frames` frames and locked as `lock` says; `None` when the lock
    /// finds no feet (the answer's own lock then says why).
    fn locked_scores(
        &self,
        x: &[f64],
        frames: usize,
        feet: &FeetSpec,
        lock: WalkLock<'_>,
    ) -> Result<Option<Vec<f64>>, EmphasisError> {
        let model = self.model;
        let x_reference_phase = roll(x, model.frames, -self.phase);
        let (probe, _) = synthesise(
            model,
            &self.cycle,
            &x_reference_phase,
            frames,
            PROBE_CYCLES,
            Some(feet),
        )?;
        let Ok((locked, _)) =
            contact::foot_lock(&probe, feet, lock.floors, Some(frames as f64), lock.options)
        else {
            return Ok(None);
        };
        let cycle = locked.slice_frames(frames, 2 * frames);
        let y = model.vectorise(&cycle, "walk")?;
        let (scores, _) = model.pca.decompose(&y).map_err(TrainingError::from)?;
        Ok(Some(scores))
    }

    /// The walk of `individual`: `cycles` cycles of its own duration, from
    /// its phase, the root following the legs found by `feet`; with
    /// `lock`, drawn so that the walk locked so scores back
    /// `individual`'s scores (see the module docs).
    pub fn walk(
        &self,
        individual: &Individual,
        cycles: usize,
        feet: &FeetSpec,
        lock: Option<WalkLock<'_>>,
    ) -> Result<Walk, EmphasisError> {
        let model = self.model;
        if cycles == 0 || cycles > MAX_WALK_CYCLES {
            return Err(EmphasisError::OutOfRange {
                field: "cycles",
                reason: format!("{cycles} is outside 1..={MAX_WALK_CYCLES}"),
            });
        }
        let x = self.vector(&individual.scores)?;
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
        let locked = match lock {
            Some(lock) => self.locked_scores(&x, frames, feet, lock)?,
            None => None,
        };
        // One fixed-point step: the draw moved by what the lock took off
        // (the scores as read on the model's phase minus the probe's).
        let x = match locked {
            Some(y) => {
                let moved: Vec<f64> = (individual.scores.iter().zip(&score.scores).zip(&y))
                    .map(|((s, want), got)| s + want - got)
                    .collect();
                self.vector(&moved)?
            }
            None => x,
        };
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
