//! One-cycle extraction by autocorrelation (paper section 4.2, SPEC section 2).
//!
//! 1. Channels: every rotation channel, unwrapped and free of Euler twin
//!    flips; keep those whose range is at least `epsilon` of the largest.
//!    Position channels are not used.
//! 2. For a start frame S, each kept channel's Pearson autocorrelation of
//!    the clip from S on, averaged over channels: A(tau).
//! 3. The first peak of A in `[min_period_s, max_period_s]`, found by a
//!    Savitzky-Golay smoothed derivative; a clearly higher peak near twice
//!    its lag wins (half a stride is a step, a walk cycle is a stride).
//! 4. The S with the highest first peak (by default discounted where the
//!    cycle at S is not as large as the next, see
//!    [`CycleOptions::balanced_start`]) is the start; the cycle is frames
//!    `[S, S + T)`. With `refine_cut` (on by default) the cut then moves by
//!    up to `max_cut_shift` frames in start and one in length where that
//!    closes the loop better at almost the same score.
//! 5. Where the cut still does not close (seam ratio above
//!    [`CycleOptions::seam_ratio_limit`]), a wider search over starts
//!    within two periods and lengths within a sixteenth of the period takes
//!    the best closing cut whose score stays near the best peak
//!    ([`ClosingSearch`]); a cut that still does not close is reported
//!    ([`OpenSeam`]).
//!
//! A clip needs two cycles of the shortest period to be searched at all,
//! and shows a period of T frames from 2 (T - w) frames on (w the
//! derivative's half window), so two strides are enough.
//!
//! Cost: prefix sums for window means and variances, lagged products by
//! block FFT, and a coarse-to-fine search over S on long clips keep it near
//! linear in the number of frames for a given period range.
//!
//! ```
//! use motionsmith::domain::cycle::{self, CycleOptions};
//! // Two channels with a period of 20 frames at 30 fps, after a still lead-in.
//! let cols: Vec<Vec<f64>> = (0..2)
//!     .map(|k| {
//!         (0..200)
//!             .map(|f| if f < 30 { 0.0 } else { 30.0 * ((f - 30) as f64 * std::f64::consts::TAU / 20.0 + k as f64).sin() })
//!             .collect()
//!     })
//!     .collect();
//! let report = cycle::find_cycle_in_columns(&cols, 1.0 / 30.0, &CycleOptions::default()).unwrap();
//! assert_eq!(report.period_frames, 20);
//! assert!(report.start_frame >= 30);
//! ```

mod autocorr;
mod channels;
mod savgol;
pub(crate) mod seam;
mod search;

use crate::domain::bvh::Bvh;
use crate::domain::interrupt::{Interrupt, Interrupted, Never};
use autocorr::{LagSums, Signals};
use savgol::{PeakRule, parabolic_offset};
use search::{Plan, Strategy, Windows};

/// Longest period searched, in frames (20 s at 120 fps): bounds memory and time.
pub const MAX_PERIOD_FRAMES: usize = 2400;

/// Default of [`CycleOptions::energy_share`].
pub const ENERGY_SHARE_DEFAULT: f64 = 1.0;

/// Default of [`CycleOptions::seam_ratio_limit`].
pub const SEAM_RATIO_LIMIT_DEFAULT: f64 = 3.0;

/// The wider search for a closing cut looks at starts within this many
/// periods of the cut either side.
const CLOSING_START_PERIODS: usize = 2;
/// ... and at lengths within this fraction of the period (at least 2 frames).
const CLOSING_LENGTH_SHARE: f64 = 1.0 / 16.0;
/// An [`OpenSeam`] names at most this many channels.
const OPEN_SEAM_CHANNELS: usize = 10;

/// Settings of the extraction. Periods are in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleOptions {
    /// Keep channels whose range is at least this fraction of the largest
    /// range, in (0, 1]. Default 0.1 (the paper's value).
    pub epsilon: f64,
    /// Of the channels `epsilon` keeps, keep the fewest largest whose
    /// squared ranges make up this share of their sum, in (0, 1]; 1 keeps
    /// them all (the paper, and the default). Beyond the paper, so that a
    /// motion of one limb (a wave) is measured on that limb and not on the
    /// body's small sway: at 0.9, 74 of the 98 channels used on the 14 real
    /// right-hand waves are the right arm's (121 of 226 at 1). Not the
    /// default: on walks it leaves out small channels that then jump at the
    /// seam of a looped cycle.
    pub energy_share: f64,
    /// Shortest period considered, seconds. Default 0.25.
    pub min_period_s: f64,
    /// Longest period considered, seconds. Default 3.0.
    pub max_period_s: f64,
    /// Below this best first-peak height the clip is not periodic. Default 0.5.
    pub threshold: f64,
    /// A peak must rise this far above the lowest A before it. Default 0.1.
    pub min_prominence: f64,
    /// The peak near twice the first replaces it when higher by at least
    /// this much. Default 0.15 (on the real walks a true stride's second
    /// peak is up to 0.06 higher than its first when the start is late).
    pub stride_margin: f64,
    /// Rank start frames by the first-peak height times the spread ratio of
    /// the cycle at S and the next one (square root of the smaller over the
    /// larger variance, summed over channels) instead of the height alone.
    /// Equal on a steady motion, lower while it still grows from a stand or
    /// fades, which the height alone barely sees. Beyond the paper; default
    /// on. The reported score is the Pearson height either way.
    pub balanced_start: bool,
    /// Also search the end of the periodic stretch (the same search on the
    /// time-reversed clip), so that a motion that stops before the clip
    /// ends (a wave and then lowering the arm) is not scored against its
    /// ending; kept only where it raises the score. Beyond the paper (which
    /// always correlates up to the last frame); default on. Triples the cost.
    pub trim_end: bool,
    /// Move the cut to close the loop better (see the module docs). Default on.
    pub refine_cut: bool,
    /// Largest move of the start frame by `refine_cut`, frames. Default 2.
    pub max_cut_shift: usize,
    /// Score the moved cut may lose against the found one. Default 0.02.
    pub cut_score_tolerance: f64,
    /// A cut whose seam ratio is above this does not close: with
    /// `refine_cut` the search widens (see [`ClosingSearch`]), and a cut
    /// still above it carries an [`OpenSeam`] in the report. Default 3
    /// (the paper's method gives about 1.5 on real walks).
    pub seam_ratio_limit: f64,
    /// Score a cut of the wider search may lose against the search's best
    /// peak. Default 0.05.
    pub closing_score_tolerance: f64,
    /// Return A(tau) at the chosen start in the report. Default off.
    pub include_curve: bool,
}

impl Default for CycleOptions {
    fn default() -> Self {
        CycleOptions {
            epsilon: 0.1,
            energy_share: ENERGY_SHARE_DEFAULT,
            min_period_s: 0.25,
            max_period_s: 3.0,
            threshold: 0.5,
            min_prominence: 0.1,
            stride_margin: 0.15,
            balanced_start: true,
            trim_end: true,
            refine_cut: true,
            max_cut_shift: 2,
            cut_score_tolerance: 0.02,
            seam_ratio_limit: SEAM_RATIO_LIMIT_DEFAULT,
            closing_score_tolerance: 0.05,
            include_curve: false,
        }
    }
}

/// What the extraction found.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleReport {
    /// First frame of the cycle (0-based).
    pub start_frame: usize,
    /// End (exclusive) of the stretch the autocorrelation was computed on:
    /// the clip's end, or earlier where `trim_end` cut off a non-periodic
    /// ending.
    pub end_frame: usize,
    /// Length of the cut cycle, frames.
    pub period_frames: usize,
    /// Period from a parabola through the peak of A, frames (sub-frame).
    pub period_frames_refined: f64,
    /// `period_frames_refined` in seconds.
    pub period_s: f64,
    /// A at the cut's start and length: the mean autocorrelation, in [-1, 1].
    pub score: f64,
    /// Labels (`Joint.Channel`) of the channels used.
    pub channels_used: Vec<String>,
    /// Their frame-row indices in the clip (column indices for
    /// [`find_cycle_in_columns`]).
    pub channel_indices: Vec<usize>,
    /// Median over the moving channels (range at least `epsilon` of the
    /// largest, whether or not `energy_share` kept them) of the step from
    /// the cycle's last frame
    /// back to its first, over the channel's median frame-to-frame step
    /// (about 1 to 1.5 for a loop that closes; large for a jump).
    pub seam_ratio: f64,
    /// The start and length the search found, before `refine_cut`.
    pub search_start_frame: usize,
    pub search_period_frames: usize,
    /// Seam ratio of the cut the search found.
    pub search_seam_ratio: f64,
    /// What the wider search for a closing cut tried; `None` when the
    /// cut closed without it (or `refine_cut` is off).
    pub closing_search: Option<ClosingSearch>,
    /// Set when the cut still does not close: the seam ratio is above
    /// [`CycleOptions::seam_ratio_limit`]. Loop repair smooths such a seam.
    pub open_seam: Option<OpenSeam>,
    /// A(tau) for tau = 0, 1, ... frames at `start_frame`, when asked for.
    pub curve: Option<Vec<f64>>,
}

/// The wider search that runs when the cut's seam ratio is above
/// [`CycleOptions::seam_ratio_limit`]: every start within two periods of
/// the cut and every length within a sixteenth of the period (at least 2
/// frames), ranked by how well the cut closes (the pose after the cycle
/// against its first pose); in that order, the first whose score (the
/// autocorrelation from its start at its length: how alike one cycle is
/// to the next over the rest of the clip) is within
/// [`CycleOptions::closing_score_tolerance`] of the search's best peak and
/// whose seam ratio is within the limit wins, or else the best closing one
/// with that score. The cut moves only where its seam ratio is lower.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosingSearch {
    /// Seam ratio of the cut before the wider search.
    pub seam_ratio_before: f64,
    /// First and last start frame tried.
    pub start_frames: [usize; 2],
    /// Shortest and longest cycle tried, frames.
    pub period_frames: [usize; 2],
    /// Cuts that close better than the one before: the pose after the
    /// cycle nearer its first pose (in the median steps of the cut before).
    pub candidates: usize,
    /// Of those, the cuts whose score was computed, best closing first,
    /// until one reached `min_score` with a seam ratio within the limit
    /// (at most 64; else the best closing one that reached `min_score`).
    pub scored: usize,
    /// Lowest score a cut could have: the best peak minus the tolerance.
    pub min_score: f64,
    /// Whether a better closing cut was found (and taken).
    pub moved: bool,
}

/// A cut that does not close.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenSeam {
    /// The cut's seam ratio.
    pub seam_ratio: f64,
    /// The limit it is above ([`CycleOptions::seam_ratio_limit`]).
    pub limit: f64,
    /// The moving channels whose own seam step is above the limit times
    /// their median step, largest first (at most 10).
    pub jumps: Vec<ChannelJump>,
}

/// One channel's step across an open seam.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelJump {
    /// `Joint.Channel` (`column <c>` for [`find_cycle_in_columns`]).
    pub channel: String,
    /// Step from the cycle's last frame back to its first, degrees (signed:
    /// first minus last).
    pub step_deg: f64,
    /// That step over the channel's median frame-to-frame step in the cycle.
    pub ratio: f64,
}

/// Why no cycle was extracted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CycleError {
    #[error(
        "the clip is too short to hold two cycles: {frames} frames, at least {needed} needed for the minimum period"
    )]
    TooShort { frames: usize, needed: usize },
    #[error("no rotation channel moves: the clip is a still pose")]
    NoMovingChannels,
    #[error(
        "no autocorrelation peak between {min_period_s} s and {max_period_s} s: the motion does not repeat in that range"
    )]
    NoPeak {
        min_period_s: f64,
        max_period_s: f64,
    },
    #[error(
        "the motion is not periodic: best autocorrelation peak {score:.3} is below the threshold {threshold}"
    )]
    NotPeriodic { score: f64, threshold: f64 },
    #[error("invalid option `{field}`: {reason}")]
    InvalidOption { field: &'static str, reason: String },
    #[error("column {column} has {len} frames, column 0 has {expected}")]
    RaggedColumns {
        column: usize,
        len: usize,
        expected: usize,
    },
    #[error("column {column} holds a value that is not finite at frame {frame}")]
    NonFinite { column: usize, frame: usize },
    /// The caller's [`Interrupt`] stopped the search.
    #[error("the cycle search was interrupted before it finished")]
    Interrupted,
}

impl From<Interrupted> for CycleError {
    fn from(_: Interrupted) -> Self {
        CycleError::Interrupted
    }
}

/// Finds one cycle in a clip's rotation channels. Asks `interrupt` once
/// per start frame searched and stops with [`CycleError::Interrupted`] when
/// told to.
pub fn find_cycle(
    bvh: &Bvh,
    opts: &CycleOptions,
    interrupt: &dyn Interrupt,
) -> Result<CycleReport, CycleError> {
    let rot = channels::continuous_rotations(bvh);
    analyse(
        &rot.cols,
        &rot.labels,
        &rot.index,
        bvh.frame_time,
        opts,
        Strategy::Auto,
        interrupt,
    )
}

/// Finds one cycle and cuts it out: frames `[start_frame, start_frame +
/// period_frames)` of `bvh`, values as in the file. `interrupt` as for
/// [`find_cycle`].
pub fn extract_cycle(
    bvh: &Bvh,
    opts: &CycleOptions,
    interrupt: &dyn Interrupt,
) -> Result<(Bvh, CycleReport), CycleError> {
    let report = find_cycle(bvh, opts, interrupt)?;
    let clip = bvh.slice_frames(
        report.start_frame,
        report.start_frame + report.period_frames,
    );
    Ok((clip, report))
}

/// Finds one cycle in plain angle columns (`columns[c][f]`, degrees, already
/// continuous along time) sampled every `frame_time_s` seconds. Labels in
/// the report are `column <c>`.
pub fn find_cycle_in_columns(
    columns: &[Vec<f64>],
    frame_time_s: f64,
    opts: &CycleOptions,
) -> Result<CycleReport, CycleError> {
    let expected = columns.first().map_or(0, Vec::len);
    for (c, col) in columns.iter().enumerate() {
        if col.len() != expected {
            return Err(CycleError::RaggedColumns {
                column: c,
                len: col.len(),
                expected,
            });
        }
        if let Some(frame) = col.iter().position(|v| !v.is_finite()) {
            return Err(CycleError::NonFinite { column: c, frame });
        }
    }
    let labels: Vec<String> = (0..columns.len()).map(|c| format!("column {c}")).collect();
    let index: Vec<usize> = (0..columns.len()).collect();
    analyse(
        columns,
        &labels,
        &index,
        frame_time_s,
        opts,
        Strategy::Auto,
        &Never,
    )
}

fn invalid(field: &'static str, reason: &str) -> CycleError {
    CycleError::InvalidOption {
        field,
        reason: reason.to_string(),
    }
}

/// Checks the options and turns the period range into a peak rule in frames.
fn peak_rule(opts: &CycleOptions, frame_time_s: f64) -> Result<PeakRule, CycleError> {
    if !(opts.epsilon.is_finite() && opts.epsilon > 0.0 && opts.epsilon <= 1.0) {
        return Err(invalid("epsilon", "must be in (0, 1]"));
    }
    if !(opts.energy_share.is_finite() && opts.energy_share > 0.0 && opts.energy_share <= 1.0) {
        return Err(invalid("energy_share", "must be in (0, 1]"));
    }
    if !(opts.min_period_s.is_finite() && opts.min_period_s > 0.0) {
        return Err(invalid(
            "min_period_s",
            "must be a positive number of seconds",
        ));
    }
    if !(opts.max_period_s.is_finite() && opts.max_period_s >= opts.min_period_s) {
        return Err(invalid("max_period_s", "must be at least min_period_s"));
    }
    if !(opts.threshold.is_finite() && (-1.0..=1.0).contains(&opts.threshold)) {
        return Err(invalid("threshold", "must be in [-1, 1]"));
    }
    for (field, v) in [
        ("min_prominence", opts.min_prominence),
        ("stride_margin", opts.stride_margin),
        ("cut_score_tolerance", opts.cut_score_tolerance),
        ("closing_score_tolerance", opts.closing_score_tolerance),
    ] {
        if !(v.is_finite() && (0.0..=2.0).contains(&v)) {
            return Err(invalid(field, "must be in [0, 2]"));
        }
    }
    if !(opts.seam_ratio_limit.is_finite() && opts.seam_ratio_limit > 0.0) {
        return Err(invalid("seam_ratio_limit", "must be a positive number"));
    }
    if opts.max_cut_shift > 10 {
        return Err(invalid("max_cut_shift", "must be at most 10 frames"));
    }
    if !(frame_time_s.is_finite() && frame_time_s > 0.0) {
        return Err(invalid(
            "frame_time",
            "must be a positive number of seconds",
        ));
    }
    // The small slack keeps 0.25 s at 1/120 s from rounding to 31 frames.
    let min_period = ((opts.min_period_s / frame_time_s) - 1e-6).ceil().max(2.0);
    let max_period = ((opts.max_period_s / frame_time_s) + 1e-6).floor();
    if min_period > MAX_PERIOD_FRAMES as f64 {
        return Err(invalid(
            "min_period_s",
            &format!("is more than {MAX_PERIOD_FRAMES} frames at this frame time"),
        ));
    }
    let (min_period, max_period) = (
        min_period as usize,
        (max_period.min(MAX_PERIOD_FRAMES as f64)) as usize,
    );
    if max_period < min_period {
        return Err(invalid(
            "max_period_s",
            "the period range holds no whole number of frames",
        ));
    }
    Ok(PeakRule {
        min_period,
        max_period,
        // About a sixth of the shortest period: smooths noise, keeps peaks.
        half_window: (min_period as f64 / 6.0).round().clamp(2.0, 16.0) as usize,
        prominence: opts.min_prominence,
        stride_margin: opts.stride_margin,
    })
}

/// The whole method on continuous columns.
fn analyse(
    columns: &[Vec<f64>],
    labels: &[String],
    index: &[usize],
    frame_time_s: f64,
    opts: &CycleOptions,
    strategy: Strategy,
    interrupt: &dyn Interrupt,
) -> Result<CycleReport, CycleError> {
    let rule = peak_rule(opts, frame_time_s)?;
    let frames = columns.first().map_or(0, Vec::len);
    let whole = Plan::new(rule, Windows::Whole, opts.balanced_start);
    let short = Plan::new(rule, Windows::Short, opts.balanced_start);
    if frames < short.min_remaining() {
        return Err(CycleError::TooShort {
            frames,
            needed: short.min_remaining(),
        });
    }
    let kept = channels::select_by_range(columns, opts.epsilon, opts.energy_share);
    // The seam is judged on every moving channel, not only the ones that
    // carry the period: a small channel that jumps at the seam still shows.
    let moving = channels::select_by_range(columns, opts.epsilon, 1.0);
    let pose: Vec<Vec<f64>> = moving.iter().map(|&c| columns[c].clone()).collect();
    if kept.is_empty() {
        return Err(CycleError::NoMovingChannels);
    }
    let kept_cols: Vec<Vec<f64>> = kept.iter().map(|&c| columns[c].clone()).collect();
    // Windows of whole cycles first; windows a little short of a cycle
    // only where those show no period (a clip of about two cycles): short
    // windows correlate higher by chance, and on the shared waves late
    // starts with them won over better cuts.
    let mut result = if frames >= whole.min_remaining() {
        search_stretch(&kept_cols, whole, opts.trim_end, strategy, interrupt)?
    } else {
        None
    };
    if result
        .as_ref()
        .is_none_or(|r| r.found.peak.height < opts.threshold)
        && let Some(r) = search_stretch(&kept_cols, short, opts.trim_end, strategy, interrupt)?
        && result
            .as_ref()
            .is_none_or(|b| r.found.peak.height > b.found.peak.height)
    {
        result = Some(r);
    }
    let no_peak = || CycleError::NoPeak {
        min_period_s: opts.min_period_s,
        max_period_s: opts.max_period_s,
    };
    let Searched {
        found,
        mut state,
        sig,
        plan,
    } = result.ok_or_else(no_peak)?;
    if found.peak.height < opts.threshold {
        return Err(CycleError::NotPeriodic {
            score: found.peak.height,
            threshold: opts.threshold,
        });
    }
    let upto = plan.usable_lags(sig.frames, found.start);
    let curve = state.mean_curve(&sig, upto);
    let period_refined = found.peak.lag as f64 + parabolic_offset(&curve, found.peak.lag);
    let searched = seam::Cut {
        start: found.start,
        len: found.peak.lag,
        score: found.peak.height,
    };
    let mut cut = if opts.refine_cut {
        seam::adjust_cut(
            &sig,
            &pose,
            searched,
            opts.max_cut_shift,
            rule.min_period,
            rule.max_period,
            opts.cut_score_tolerance,
        )
    } else {
        searched
    };
    let mut seam_ratio = seam::seam_ratio(&pose, cut.start, cut.len);
    let mut closing_search = None;
    if opts.refine_cut && seam_ratio > opts.seam_ratio_limit {
        let reach = seam::Reach {
            starts: CLOSING_START_PERIODS * cut.len,
            lengths: ((cut.len as f64 * CLOSING_LENGTH_SHARE).round() as usize).max(2),
            min_len: rule.min_period,
            max_len: rule.max_period,
            min_score: searched.score - opts.closing_score_tolerance,
            seam_limit: opts.seam_ratio_limit,
        };
        let (closed, tried) = seam::close_cut(&sig, &pose, cut, reach);
        let closed_ratio = seam::seam_ratio(&pose, closed.start, closed.len);
        // Judged on the fixed scale, a cut can still close worse on its own.
        let moved = closed != cut && closed_ratio < seam_ratio;
        closing_search = Some(ClosingSearch {
            seam_ratio_before: seam_ratio,
            start_frames: tried.starts,
            period_frames: tried.lengths,
            candidates: tried.candidates,
            scored: tried.scored,
            min_score: reach.min_score,
            moved,
        });
        if moved {
            cut = closed;
            seam_ratio = closed_ratio;
        }
    }
    let open_seam = (seam_ratio > opts.seam_ratio_limit).then(|| {
        let mut jumps: Vec<ChannelJump> = seam::channel_seams(&pose, cut.start, cut.len)
            .into_iter()
            .zip(&moving)
            .filter_map(|(ratio, &c)| {
                let ratio = ratio.filter(|r| *r > opts.seam_ratio_limit)?;
                Some(ChannelJump {
                    channel: labels[c].clone(),
                    step_deg: columns[c][cut.start] - columns[c][cut.start + cut.len - 1],
                    ratio,
                })
            })
            .collect();
        jumps.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
        jumps.truncate(OPEN_SEAM_CHANNELS);
        OpenSeam {
            seam_ratio,
            limit: opts.seam_ratio_limit,
            jumps,
        }
    });
    let curve = opts
        .include_curve
        .then(|| curve_at(&sig, &plan, &mut state, cut.start));
    Ok(CycleReport {
        start_frame: cut.start,
        end_frame: sig.frames,
        period_frames: cut.len,
        period_frames_refined: period_refined,
        period_s: period_refined * frame_time_s,
        score: cut.score,
        channels_used: kept.iter().map(|&c| labels[c].clone()).collect(),
        channel_indices: kept.iter().map(|&c| index[c]).collect(),
        seam_ratio,
        search_start_frame: searched.start,
        search_period_frames: searched.len,
        search_seam_ratio: seam::seam_ratio(&pose, searched.start, searched.len),
        closing_search,
        open_seam,
        curve,
    })
}

/// The best start of one search: the peak, the lagged sums there, and the
/// stretch and plan it was found with.
struct Searched {
    found: search::Found,
    state: LagSums,
    sig: Signals,
    plan: Plan,
}

/// The search over the whole clip and, with `trim_end`, over the periodic
/// stretch the reversed search finds; the better ranked of the two.
fn search_stretch(
    kept_cols: &[Vec<f64>],
    plan: Plan,
    trim_end: bool,
    strategy: Strategy,
    interrupt: &dyn Interrupt,
) -> Result<Option<Searched>, Interrupted> {
    let frames = kept_cols.first().map_or(0, Vec::len);
    let mut plan = plan;
    plan.lags = plan.usable_lags(frames, 0);
    let sig = Signals::new(kept_cols);
    let mut result =
        search::search(&sig, &plan, strategy, interrupt)?.map(|(found, state)| Searched {
            found,
            state,
            sig,
            plan,
        });
    if trim_end
        && let Some(end) = trimmed_end(kept_cols, &plan, strategy, interrupt)?
        && end < frames
        && end >= plan.min_remaining()
    {
        let cols: Vec<Vec<f64>> = kept_cols.iter().map(|c| c[..end].to_vec()).collect();
        let trimmed = Signals::new(&cols);
        let mut trimmed_plan = plan;
        trimmed_plan.lags = plan.usable_lags(end, 0);
        if let Some((found, state)) = search::search(&trimmed, &trimmed_plan, strategy, interrupt)?
            && result.as_ref().is_none_or(|b| found.rank > b.found.rank)
        {
            result = Some(Searched {
                found,
                state,
                sig: trimmed,
                plan: trimmed_plan,
            });
        }
    }
    Ok(result)
}

/// The end of the periodic stretch: the start the search finds on the
/// time-reversed columns, counted from the end (Pearson coefficients do not
/// change under time reversal).
fn trimmed_end(
    cols: &[Vec<f64>],
    plan: &Plan,
    strategy: Strategy,
    interrupt: &dyn Interrupt,
) -> Result<Option<usize>, Interrupted> {
    let reversed: Vec<Vec<f64>> = cols
        .iter()
        .map(|c| c.iter().rev().copied().collect())
        .collect();
    let sig = Signals::new(&reversed);
    Ok(search::search(&sig, plan, strategy, interrupt)?.map(|(found, _)| sig.frames - found.start))
}

/// A(tau) at `start`, moving the search's state there (a few frames).
fn curve_at(sig: &Signals, plan: &Plan, state: &mut LagSums, start: usize) -> Vec<f64> {
    while state.start > start {
        state.step_down(sig);
    }
    while state.start < start {
        state.step_up(sig);
    }
    state.mean_curve(sig, plan.usable_lags(sig.frames, start))
}

#[cfg(test)]
mod tests;
