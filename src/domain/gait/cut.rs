//! Cutting a clip to the one cycle that training, scoring and emphasis
//! vectorise: all three must cut their input the same way.

use crate::domain::bvh::Bvh;
use crate::domain::cycle::{self, CycleError, CycleOptions};
use crate::domain::interrupt::{Interrupt, Interrupted};

use super::model::{CycleMode, TrainingError};

/// A clip reduced to one cycle (all channels, rotation channels unwrapped
/// along time) with the cycle's duration.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleClip {
    /// The cycle, values as in the file.
    pub bvh: Bvh,
    /// Duration of the cycle, seconds.
    pub duration_s: f64,
}

/// How training (and emphasis and scoring, which must cut their input the
/// same way) extracts a cycle: the defaults with the paper's window, which
/// correlates up to the clip's last frame (`trim_end: false`). Gait clips
/// walk to their end; trimming is for motions that stop early, costs 2.4
/// times as much per clip, and by scoring shorter stretches it moves the
/// cut of 8 in 10 real walks for no better closure.
pub fn training_cycle_options() -> CycleOptions {
    CycleOptions {
        trim_end: false,
        ..CycleOptions::default()
    }
}

/// Cuts one cycle out of a clip (or takes it whole); the cycle search stops
/// with [`TrainingError::Interrupted`] when `interrupt` says so.
pub fn cycle_of(
    name: &str,
    bvh: &Bvh,
    mode: CycleMode,
    interrupt: &dyn Interrupt,
) -> Result<CycleClip, TrainingError> {
    let cut = match mode {
        CycleMode::Whole => bvh.clone(),
        CycleMode::Auto => {
            cycle::extract_cycle(bvh, &training_cycle_options(), interrupt)
                .map_err(|source| match source {
                    CycleError::Interrupted => TrainingError::Interrupted(Interrupted),
                    source => TrainingError::Cycle {
                        clip: name.to_string(),
                        source,
                    },
                })?
                .0
        }
    };
    if cut.frames < 2 {
        return Err(TrainingError::TooShort {
            clip: name.to_string(),
            frames: cut.frames,
        });
    }
    Ok(CycleClip {
        duration_s: cut.frames as f64 * cut.frame_time,
        bvh: cut,
    })
}
