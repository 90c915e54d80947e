//! Cycle extraction: one cycle of a periodic clip (SPEC section 2;
//! `POST /v1/extract-cycle`, `motionsmith extract-cycle`).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::{ClipAnswer, OutputOptions};
use super::ground::{self, ContactParams, Ground, GroundOut};
use super::problem::Problem;
use crate::domain::bvh::Bvh;
use crate::domain::contact;
use crate::domain::cycle::{
    self, ChannelJump, ClosingSearch, CycleError, CycleOptions, CycleReport, OpenSeam,
};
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
    /// Seam ratio above which the cut does not close (default 3): with
    /// `refine_cut` the search then widens to nearby starts and periods,
    /// and a cut still above it gets a warning in the report.
    #[serde(default)]
    pub seam_ratio_limit: Option<f64>,
    /// Score a cut of that wider search may lose against the best
    /// autocorrelation peak (default 0.05).
    #[serde(default)]
    pub closing_score_tolerance: Option<f64>,
    /// Add A(tau) at the chosen start to the report (default false).
    #[serde(default)]
    pub curve: Option<bool>,
    /// Add `plot` to the JSON answer: SVG of A(tau) over the lag (frames)
    /// with the period marked (paper fig. 6). Default false.
    #[serde(default)]
    pub plot: Option<bool>,
    #[serde(flatten)]
    pub contacts: ContactParams,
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
            seam_ratio_limit: self.seam_ratio_limit.unwrap_or(d.seam_ratio_limit),
            closing_score_tolerance: self
                .closing_score_tolerance
                .unwrap_or(d.closing_score_tolerance),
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
        let plan = self.contacts.plan();
        if plan.contacts {
            // The cut cycle's contacts, on the whole input's floor.
            let floor = contact::common_floor(&[clip], &plan.feet);
            let at = Ground {
                floors: floor.as_ref(),
                cycle_frames: Some(cycle.frames as f64),
            };
            body.ground = ground::report(&cycle, &plan, at)?;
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
    /// What the wider search for a closing cut tried; present only when it
    /// ran (the cut's seam ratio was above `seam_ratio_limit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closing_search: Option<ClosingSearchBody>,
    /// Present only when the cut still does not close: a pipeline can
    /// route such a cycle to loop repair (`POST /v1/loop`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<CycleWarning>,
    /// A(tau) for tau = 0, 1, ... frames, with `curve=true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<Vec<f64>>,
    /// The cut cycle's foot contacts, stance phases and measures (on the
    /// input's floor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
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
            closing_search: r.closing_search.map(ClosingSearchBody::from),
            warnings: r.open_seam.into_iter().map(CycleWarning::from).collect(),
            curve: r.curve,
            ground: None,
        }
    }
}

/// The wider search for a closing cut: every start within two periods of
/// the cut and every cycle length within a sixteenth of the period (at
/// least 2 frames), ranked by how well each cut closes (the pose after the
/// cycle against its first pose); in that order, the first cut whose score
/// is at least `min_score` and whose seam ratio is within the limit is
/// taken, or else the best closing one with that score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ClosingSearchBody {
    /// Seam ratio of the cut before this search.
    pub seam_ratio_before: f64,
    /// First and last start frame tried.
    pub start_frames: [usize; 2],
    /// Shortest and longest cycle tried, frames.
    pub period_frames: [usize; 2],
    /// Cuts that close better than the one before.
    pub candidates: usize,
    /// Of those, the cuts whose score was computed (best closing first,
    /// at most 64) until one reached `min_score` with a seam ratio within
    /// the limit (else the best closing one that reached `min_score`).
    pub scored: usize,
    /// Lowest score a cut could have: the best autocorrelation peak minus
    /// `closing_score_tolerance`.
    pub min_score: f64,
    /// Whether a better closing cut was found and taken.
    pub moved: bool,
}

impl From<ClosingSearch> for ClosingSearchBody {
    fn from(c: ClosingSearch) -> Self {
        ClosingSearchBody {
            seam_ratio_before: c.seam_ratio_before,
            start_frames: c.start_frames,
            period_frames: c.period_frames,
            candidates: c.candidates,
            scored: c.scored,
            min_score: c.min_score,
            moved: c.moved,
        }
    }
}

/// Something about the cut a caller should know.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CycleWarning {
    /// What kind: `seam-does-not-close` (the only kind so far).
    pub code: String,
    /// The warning in words.
    pub message: String,
    /// The cut's seam ratio.
    pub seam_ratio: f64,
    /// The `seam_ratio_limit` it is above.
    pub limit: f64,
    /// The moving channels that jump at the seam (own seam step over their
    /// median step above the limit), largest first, at most 10.
    pub channels: Vec<ChannelJumpBody>,
}

/// One channel's step across a seam that does not close.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ChannelJumpBody {
    /// `Joint.Channel`.
    pub channel: String,
    /// First frame minus last frame of the cycle, degrees.
    pub step_deg: f64,
    /// That step over the channel's median frame-to-frame step.
    pub ratio: f64,
}

impl From<OpenSeam> for CycleWarning {
    fn from(o: OpenSeam) -> Self {
        let names: Vec<&str> = o.jumps.iter().take(3).map(|j| j.channel.as_str()).collect();
        CycleWarning {
            code: "seam-does-not-close".into(),
            message: format!(
                "the cut does not close: seam ratio {:.2} is above {}; jumping most: {}",
                o.seam_ratio,
                o.limit,
                if names.is_empty() {
                    "no single channel".to_string()
                } else {
                    names.join(", ")
                }
            ),
            seam_ratio: o.seam_ratio,
            limit: o.limit,
            channels: o.jumps.into_iter().map(ChannelJumpBody::from).collect(),
        }
    }
}

impl From<ChannelJump> for ChannelJumpBody {
    fn from(j: ChannelJump) -> Self {
        ChannelJumpBody {
            channel: j.channel,
            step_deg: j.step_deg,
            ratio: j.ratio,
        }
    }
}
