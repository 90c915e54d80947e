//! The editor's operations (paper section 4.3): loop a one-cycle clip,
//! connect two clips, blend several; seams repaired by a Lagrange
//! polynomial, a cubic spline or inertialization, each scored with the
//! periodicity index C and smoothness index D ([`crate::domain::evaluate`]).
//!
//! Every operation works on unwrapped rotation channels (degrees) and
//! writes them back in the file convention; time is in frames.
//!
//! ```
//! use motionsmith::domain::edit::{loop_clip, LoopOptions, SeamMethod};
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let cycle = walker(&WalkerParams { frames: 32, ..WalkerParams::default() }).unwrap();
//! let (looped, report) = loop_clip(&cycle, &LoopOptions { cycles: 3, ..LoopOptions::default() }).unwrap();
//! assert_eq!(looped.frames, 96);
//! assert!(report.scores.lagrange.d >= 0.0);
//! assert_ne!(report.method, SeamMethod::Auto);
//! ```

mod align;
mod blend;
mod connect;
mod floor;
pub(crate) mod inertialize;
pub mod interpolate;
mod looping;
mod seam;
#[cfg(test)]
mod tests;

pub use align::{BlendAlign, CYCLIC_SEAM_RATIO, ClipAlignment, DTW_BAND, DTW_MAX_CELLS};
pub use blend::{BlendOptions, BlendReport, BlendRotation, blend};
pub use connect::{ConnectOptions, ConnectReport, connect};
pub use floor::{FloorReport, LIFT_HALF_WIDTH_S};
pub use looping::AUTO_WIDER;
pub use looping::{LoopOptions, LoopReport, loop_clip};
pub use seam::{
    CALM_FACTOR, CALM_SHARE, CALM_SLACK_DEG, MethodScore, SeamMethod, SeamScores, choose_method,
};

use crate::domain::edit::interpolate::InterpolateError;
use crate::domain::evaluate::EvaluateError;

/// Why an edit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EditError {
    #[error("the clip has {frames} frames; this edit needs at least {needed}")]
    TooShort { frames: usize, needed: usize },
    #[error("clip {index} has another skeleton than the first clip: {detail}")]
    DifferentSkeletons { index: usize, detail: String },
    #[error("invalid option `{field}`: {reason}")]
    InvalidOption { field: &'static str, reason: String },
    #[error("the result would have {frames} frames, more than the limit of {limit}")]
    TooManyFrames { frames: usize, limit: usize },
    #[error("blend needs at least two clips, got {got}")]
    TooFewClips { got: usize },
    #[error("weight {index} is {weight}; weights must be finite, non-negative and not all zero")]
    BadWeight { index: usize, weight: f64 },
    #[error("seam repair failed: {0}")]
    Interpolate(#[from] InterpolateError),
    #[error("scoring failed: {0}")]
    Evaluate(#[from] EvaluateError),
}

/// Default frames on each side of a seam over which inertialization decays
/// its offset (RESULTS.md shows the sweep behind it); loops use at most half
/// the cycle, connects at most the shorter clip.
pub const INERTIALIZATION_FRAMES: usize = 8;

/// Largest output by default, in frames (about 9 hours at 30 fps); callers
/// with their own limits pass them in the options.
pub const DEFAULT_MAX_FRAMES: usize = 1_000_000;
