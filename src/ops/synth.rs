//! The synthetic walker as an operation (`GET /v1/synth`): a clip with an
//! exactly known stride period, speed and style.

use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::answer::ClipAnswer;
use super::problem::Problem;
use crate::domain::synth::{self, FootModel, SkeletonKind, SynthError, SynthMotion, WalkerParams};

/// Most frames one synth request makes (also bounded by the configured
/// frame limit): a GET should not build a gigabyte.
pub const SYNTH_MAX_FRAMES: usize = 100_000;

/// Skeleton of a synthetic clip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SynthSkeleton {
    /// 22 joints, 6 channels each, ZXY, 30 fps (like the Bandai Namco data).
    Bandai,
    /// Root 6 channels, 24 joints with 3, ZYX, 120 fps (like CMU).
    Cmu,
}

/// What the synthetic figure does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SynthAction {
    Walk,
    Run,
    WaveRightHand,
}

/// How the synthetic figure's feet move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SynthFeet {
    /// Each foot stays where it struck during its stance (legs from IK,
    /// root height from the legs).
    Planted,
    /// Every leg channel follows harmonics; the feet never stop (the
    /// walker before planted feet).
    Swinging,
}

/// Walker parameters; each one left out takes the skeleton's default
/// (Bandai: 120 frames at 30 fps, period 32 frames, 140 cm/s; CMU: 480
/// frames at 120 fps, period 128 frames, 25 units/s).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct SynthQuery {
    /// `bandai` (default) or `cmu`.
    pub skeleton: Option<SynthSkeleton>,
    /// `walk` (default), `run` or `wave-right-hand`.
    pub motion: Option<SynthAction>,
    /// Stride period (two steps), frames; need not be an integer.
    pub period_frames: Option<f64>,
    /// Total frames, lead-in included.
    pub frames: Option<usize>,
    /// Standing frames before the periodic part.
    pub lead_in_frames: Option<usize>,
    /// Frames per second.
    pub fps: Option<f64>,
    /// Root speed along the heading, length units per second.
    pub speed: Option<f64>,
    /// Heading about +Y, degrees (0 walks towards +Z).
    pub heading_deg: Option<f64>,
    /// Standard deviation of noise on every rotation channel, degrees.
    pub noise_deg: Option<f64>,
    /// Seed of the noise, any unsigned 64-bit integer (utoipa would call
    /// it `int64`, whose maximum is half of `u64::MAX`).
    #[param(format = "uint64")]
    pub seed: Option<u64>,
    /// Multiplies every harmonic amplitude.
    pub amplitude_scale: Option<f64>,
    /// Stride phase at the first periodic frame, cycles.
    pub phase: Option<f64>,
    /// `planted` (default) or `swinging`.
    pub feet: Option<SynthFeet>,
}

/// The parameters the clip was made with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SynthReport {
    pub skeleton: SynthSkeleton,
    pub motion: SynthAction,
    /// Stride period, frames.
    pub period_frames: f64,
    pub frames: usize,
    pub lead_in_frames: usize,
    pub fps: f64,
    /// Length units per second.
    pub speed: f64,
    /// Degrees.
    pub heading_deg: f64,
    /// Degrees.
    pub noise_deg: f64,
    pub seed: u64,
    pub amplitude_scale: f64,
    /// Cycles.
    pub phase: f64,
    pub feet: SynthFeet,
}

impl SynthQuery {
    /// The walker parameters: the skeleton's defaults overridden by the
    /// query.
    pub fn params(&self) -> WalkerParams {
        let mut p = match self.skeleton.unwrap_or(SynthSkeleton::Bandai) {
            SynthSkeleton::Bandai => WalkerParams::default(),
            SynthSkeleton::Cmu => WalkerParams::cmu(),
        };
        p.motion = match self.motion.unwrap_or(SynthAction::Walk) {
            SynthAction::Walk => SynthMotion::Walk,
            SynthAction::Run => SynthMotion::Run,
            SynthAction::WaveRightHand => SynthMotion::WaveRightHand,
        };
        p.period_frames = self.period_frames.unwrap_or(p.period_frames);
        p.frames = self.frames.unwrap_or(p.frames);
        p.lead_in_frames = self.lead_in_frames.unwrap_or(p.lead_in_frames);
        p.fps = self.fps.unwrap_or(p.fps);
        p.speed = self.speed.unwrap_or(p.speed);
        p.heading_deg = self.heading_deg.unwrap_or(p.heading_deg);
        p.noise_deg = self.noise_deg.unwrap_or(p.noise_deg);
        p.seed = self.seed.unwrap_or(p.seed);
        p.amplitude_scale = self.amplitude_scale.unwrap_or(p.amplitude_scale);
        p.phase = self.phase.unwrap_or(p.phase);
        if let Some(feet) = self.feet {
            p.feet = match feet {
                SynthFeet::Planted => FootModel::Planted,
                SynthFeet::Swinging => FootModel::Swinging,
            };
        }
        p
    }
}

fn report(p: &WalkerParams) -> SynthReport {
    SynthReport {
        skeleton: match p.skeleton {
            SkeletonKind::Bandai => SynthSkeleton::Bandai,
            SkeletonKind::Cmu => SynthSkeleton::Cmu,
        },
        motion: match p.motion {
            SynthMotion::Walk => SynthAction::Walk,
            SynthMotion::Run => SynthAction::Run,
            SynthMotion::WaveRightHand => SynthAction::WaveRightHand,
        },
        period_frames: p.period_frames,
        frames: p.frames,
        lead_in_frames: p.lead_in_frames,
        fps: p.fps,
        speed: p.speed,
        heading_deg: p.heading_deg,
        noise_deg: p.noise_deg,
        seed: p.seed,
        amplitude_scale: p.amplitude_scale,
        phase: p.phase,
        feet: match p.feet {
            FootModel::Planted => SynthFeet::Planted,
            FootModel::Swinging => SynthFeet::Swinging,
        },
    }
}

impl From<SynthError> for Problem {
    fn from(e: SynthError) -> Self {
        match e {
            SynthError::TooManyFrames { .. } => {
                Problem::too_large(e.to_string()).with_type("synth/too-many-frames")
            }
            _ => Problem::unprocessable(e.to_string()).with_type("synth/invalid-parameter"),
        }
    }
}

/// The operation behind `GET /v1/synth`: the walker the query describes,
/// with at most `max_frames` frames (and never more than
/// [`SYNTH_MAX_FRAMES`]).
pub fn synthesize(
    query: &SynthQuery,
    max_frames: usize,
) -> Result<ClipAnswer<SynthReport>, Problem> {
    let params = query.params();
    let limit = SYNTH_MAX_FRAMES.min(max_frames);
    if params.frames > limit {
        return Err(Problem::too_large(format!(
            "{} frames requested; the limit is {limit}",
            params.frames
        ))
        .with_type("synth/too-many-frames"));
    }
    Ok(ClipAnswer {
        clip: synth::walker(&params)?,
        report: report(&params),
        plot: None,
    })
}
