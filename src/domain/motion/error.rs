//! Errors of the motion model.

/// Why a motion operation refused its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MotionError {
    #[error("the clip has no frames")]
    EmptyClip,
    #[error("cannot resample to {frames} frames: must be between 1 and {limit}")]
    BadFrameCount { frames: usize, limit: usize },
}
