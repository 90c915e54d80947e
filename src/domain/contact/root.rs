//! Root motion for engines: taking the horizontal travel out of a clip.
//!
//! INTERFACE STUB: the implementation lands with issue 12's root-motion
//! branch; until then `in_place` returns the clip unchanged with zero
//! velocities.

use crate::domain::bvh::Bvh;

/// Whether the clip keeps its horizontal travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RootMotion {
    /// The root travels as captured.
    #[default]
    Keep,
    /// The horizontal travel is taken out (a treadmill walk); the travel
    /// comes back as a velocity per frame.
    InPlace,
}

/// The horizontal travel taken out of a clip.
#[derive(Debug, Clone, PartialEq)]
pub struct RootVelocity {
    /// Per frame, the removed travel's horizontal velocity `[x, z]` (clip
    /// units per second): summing `velocity[f] * frame_time` over frames
    /// `0..k` gives the travel removed between frame 0 and frame `k`.
    pub velocity: Vec<[f64; 2]>,
}

/// `bvh` with the motion root's horizontal travel removed, and the travel
/// as a velocity per frame.
pub fn in_place(bvh: &Bvh) -> (Bvh, RootVelocity) {
    (
        bvh.clone(),
        RootVelocity {
            velocity: vec![[0.0, 0.0]; bvh.frames],
        },
    )
}
