//! Cycle extraction: one cycle of a periodic clip (SPEC section 2;
//! `POST /v1/extract-cycle`, `motionsmith extract-cycle`).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::{ClipAnswer, OutputOptions};
use super::problem::Problem;
use crate::domain::bvh::Bvh;
use crate::domain::cycle::{self, CycleError, CycleOptions, CycleReport};
use crate::domain::interrupt::Interrupt;
use crate::domain::plot;

impl From<CycleError> for Problem {
    fn from(e: CycleError) -> Self {
        let detail = e.to_string();
        match e {
            CycleError::TooShort { .. } => {
                Problem::unprocessable(detail).with_type("cycle/too-short")
            }
            CycleError::NotPeriodic { .. } | CycleError::NoPeak { .. } => {
                Problem::unprocessable(detail).with_type("cycle/not-periodic")
            }
            CycleError::NoMovingChannels => {
                Problem::unprocessable(detail).with_type("cycle/no-moving-channels")
            }
            CycleError::InvalidOption { field, .. } => Problem::unprocessable(detail)
                .with_type("cycle/invalid-option")
                .in_field(field),
            // Only the caller's time budget or a gone client interrupts.
            CycleError::Interrupted => Problem::unavailable(detail, 1).with_type("interrupted"),
            _ => Problem::unprocessable(detail).with_type("cycle/unusable-input"),
        }
    }
}

/// Options of `POST /v1/extract-cycle` (JSON fields next to `bvh`, or query
/// parameters for a raw BVH body). Unset fields take the domain defaults.
#[derive(Debug, Default, Deserialize, ToSchema)]
pub struct CycleParams {
    /// Keep channels whose range is at least this fraction of the largest (default 0.1).
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// Of those, keep the fewest largest channels whose squared ranges make
    /// up this share of their sum, in (0, 1] (default 1: keeps them all, as
    /// the paper does).
    #[serde(default)]
    pub energy_share: Option<f64>,
    /// Shortest period considered, seconds (default 0.25).
    #[serde(default)]
    pub min_period_s: Option<f64>,
    /// Longest period considered, seconds (default 3).
    #[serde(default)]
    pub max_period_s: Option<f64>,
    /// Best first-peak height below which the clip is not periodic (default 0.5).
    #[serde(default)]
    pub threshold: Option<f64>,
    /// Move the cut by a frame or two where the loop closes better (default true).
    #[serde(default)]
    pub refine_cut: Option<bool>,
    /// Cut off a non-periodic ending before correlating (default true).
    #[serde(default)]
    pub trim_end: Option<bool>,
    /// Rank starts by peak height times the cycle-to-cycle spread ratio (default true).
    #[serde(default)]
    pub balanced_start: Option<bool>,
    /// Add A(tau) at the chosen start to the report (default false).
    #[serde(default)]
    pub curve: Option<bool>,
    /// Add `plot` to the JSON answer: SVG of A(tau) over the lag (frames)
    /// with the period marked (paper fig. 6). Default false.
    #[serde(default)]
    pub plot: Option<bool>,
}

impl CycleParams {
    /// The domain options: unset fields take the domain defaults; `curve`
    /// adds the curve even when the field is unset.
    pub fn options(&self, curve: bool) -> CycleOptions {
        let d = CycleOptions::default();
        CycleOptions {
            epsilon: self.epsilon.unwrap_or(d.epsilon),
            energy_share: self.energy_share.unwrap_or(d.energy_share),
            min_period_s: self.min_period_s.unwrap_or(d.min_period_s),
            max_period_s: self.max_period_s.unwrap_or(d.max_period_s),
            threshold: self.threshold.unwrap_or(d.threshold),
            refine_cut: self.refine_cut.unwrap_or(d.refine_cut),
            trim_end: self.trim_end.unwrap_or(d.trim_end),
            balanced_start: self.balanced_start.unwrap_or(d.balanced_start),
            include_curve: curve || self.curve.unwrap_or(false),
            ..d
        }
    }

    /// The operation behind `POST /v1/extract-cycle` and `motionsmith
    /// extract-cycle`: `curve_query` is the query's `?curve=true`; the
    /// cycle search stops when `interrupt` says so (the service's time
    /// budget, a gone client).
    pub fn extract(
        &self,
        clip: &Bvh,
        curve_query: bool,
        interrupt: &dyn Interrupt,
    ) -> Result<ClipAnswer<CycleReportBody>, Problem> {
        let curve = curve_query || self.curve.unwrap_or(false);
        let plot = self.plot.unwrap_or(false);
        let (cycle, report) = cycle::extract_cycle(clip, &self.options(curve || plot), interrupt)?;
        let svg = plot
            .then(|| plot::cycle_plot(&report, clip.frame_time))
            .flatten();
        let mut body = CycleReportBody::from(report);
        if !curve {
            // Computed for the plot only.
            body.curve = None;
        }
        Ok(ClipAnswer {
            clip: cycle,
            report: body,
            plot: svg,
        })
    }
}

/// JSON request of `POST /v1/extract-cycle`.
#[derive(Debug, Deserialize, ToSchema)]
pub struct CycleRequest {
    /// The clip as BVH text.
    pub bvh: String,
    #[serde(flatten)]
    pub options: CycleParams,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// What the extraction found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CycleReportBody {
    /// First frame of the cycle in the input (0-based).
    pub start_frame: usize,
    /// End (exclusive) of the stretch that was correlated.
    pub end_frame: usize,
    /// Frames in the cut cycle.
    pub period_frames: usize,
    /// Sub-frame period from a parabola at the peak, frames.
    pub period_frames_refined: f64,
    /// The refined period in seconds.
    pub period_s: f64,
    /// Mean autocorrelation at the cut, in [-1, 1].
    pub score: f64,
    /// Channels used (`Joint.Channel`).
    pub channels_used: Vec<String>,
    /// Step from the cycle's last frame back to its first over the median
    /// frame-to-frame step (median over the channels used).
    pub seam_ratio: f64,
    /// Start and length the search found before the cut adjustment.
    pub search_start_frame: usize,
    pub search_period_frames: usize,
    pub search_seam_ratio: f64,
    /// A(tau) for tau = 0, 1, ... frames, with `curve=true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<Vec<f64>>,
}

impl From<CycleReport> for CycleReportBody {
    fn from(r: CycleReport) -> Self {
        CycleReportBody {
            start_frame: r.start_frame,
            end_frame: r.end_frame,
            period_frames: r.period_frames,
            period_frames_refined: r.period_frames_refined,
            period_s: r.period_s,
            score: r.score,
            channels_used: r.channels_used,
            seam_ratio: r.seam_ratio,
            search_start_frame: r.search_start_frame,
            search_period_frames: r.search_period_frames,
            search_seam_ratio: r.search_seam_ratio,
            curve: r.curve,
        }
    }
}
