//! Foot locking: pinning each stance foot where it struck (two-bone IK on
//! hip, knee and ankle) and releasing it smoothly at lift-off.
//!
//! INTERFACE STUB: the implementation lands with issue 12's foot-locking
//! branch; until then `foot_lock` returns the clip unchanged.

use crate::domain::bvh::Bvh;

use super::detect::foot_tracks;
use super::measure::GroundMeasures;
use super::{ContactError, ContactOptions, FeetSpec, Floors, ground_report_of};

/// How to lock the feet.
#[derive(Debug, Clone, PartialEq)]
pub struct FootLockOptions {
    pub contact: ContactOptions,
    /// Seconds over which a released foot returns to the clip's own motion
    /// after lift-off (and eases onto its pin before a strike).
    pub release_s: f64,
}

impl Default for FootLockOptions {
    /// Default contacts, 0.2 s release.
    fn default() -> Self {
        FootLockOptions {
            contact: ContactOptions::default(),
            release_s: 0.2,
        }
    }
}

/// What foot locking did.
#[derive(Debug, Clone, PartialEq)]
pub struct FootLockReport {
    /// The measures of the clip as it came in and as it goes out (against
    /// the same floors).
    pub before: GroundMeasures,
    pub after: GroundMeasures,
    /// Point-frames pinned (ankle and toe, both feet).
    pub pinned_frames: usize,
    /// Frames where a pin was out of the leg's reach (the leg is stretched
    /// toward it instead).
    pub unreachable_frames: usize,
    /// Largest distance an ankle was moved (clip units).
    pub largest_correction: f64,
}

/// `bvh` with its stance feet pinned. Contacts are detected against
/// `floors` (the clip's own when `None`: pass one floor for several clips
/// joined or blended, or an edit's input floor); no toe ends below them.
/// `cycle_frames` is the cycle length for the per-cycle plant measure.
pub fn foot_lock(
    bvh: &Bvh,
    spec: &FeetSpec,
    floors: Option<&Floors>,
    cycle_frames: Option<f64>,
    o: &FootLockOptions,
) -> Result<(Bvh, FootLockReport), ContactError> {
    let tracks = foot_tracks(bvh, spec)?;
    let before = ground_report_of(&tracks, &o.contact, floors, floors, cycle_frames)?;
    Ok((
        bvh.clone(),
        FootLockReport {
            after: before.measures.clone(),
            before: before.measures,
            pinned_frames: 0,
            unreachable_frames: 0,
            largest_correction: 0.0,
        },
    ))
}
