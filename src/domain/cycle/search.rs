//! The search over start frames S for the largest first-peak height.
//!
//! Short clips are searched exhaustively (every S). Long ones coarse to
//! fine: a grid of S one FFT block apart, then every few frames around the
//! best three grid points, then every frame around the best of those. The
//! score moves by O(1 / (M - S)) per frame of S, so the coarse levels see
//! the same landscape as the fine one.

use super::autocorr::{BlockFft, LagSums, Signals};
#[cfg(test)]
use super::savgol::first_peak;
use super::savgol::{Peak, PeakRule, first_peak_reach};
use crate::domain::interrupt::{Interrupt, Interrupted, check};

/// Above this many lag products per start frame times frames, the search is
/// coarse to fine instead of exhaustive.
const EXHAUSTIVE_WORK: usize = 4_000_000;
/// Grid candidates refined by the finer levels.
const CANDIDATES: usize = 3;
/// Evaluations per grid cell at the middle level.
const MID_STEPS: usize = 32;

/// How to visit the start frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Strategy {
    Auto,
    // Forced by tests to compare the two paths.
    #[cfg_attr(not(test), allow(dead_code))]
    Exhaustive,
    #[cfg_attr(not(test), allow(dead_code))]
    CoarseToFine,
}

/// The best start frame, its peak, and the value starts are ranked by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Found {
    pub start: usize,
    pub peak: Peak,
    pub rank: f64,
}

/// How long the two windows compared at a lag must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Windows {
    /// A whole cycle each, and the peak finder's derivative inside them.
    Whole,
    /// Down to a cycle less twice the derivative's half window: for clips
    /// of about two cycles, where whole windows show no period.
    Short,
}

/// Everything the search needs besides the signals.
#[derive(Debug, Clone, Copy)]
pub(super) struct Plan {
    pub rule: PeakRule,
    /// Largest lag computed: the longest period plus room for the
    /// derivative window and the parabolic fit.
    pub lags: usize,
    /// Rank starts by the variance-balanced coefficient at the peak instead
    /// of the peak height itself.
    pub balanced: bool,
    pub windows: Windows,
}

impl Plan {
    pub fn new(rule: PeakRule, windows: Windows, balanced: bool) -> Plan {
        Plan {
            rule,
            lags: rule.max_period + rule.half_window + 2,
            balanced,
            windows,
        }
    }

    /// Fewest frames from S to the end for a peak at the shortest period
    /// to be seen: two of those cycles (short windows), and the
    /// derivative's reach past each (whole windows).
    pub fn min_remaining(&self) -> usize {
        match self.windows {
            Windows::Whole => 2 * (self.rule.min_period + self.rule.half_window + 1),
            Windows::Short => 2 * self.rule.min_period,
        }
    }

    /// The longest period that can be seen from `start`, frames. With
    /// whole windows, half the frames left less the derivative's half
    /// window w and one: a period of T frames needs 2 (T + w + 1) frames,
    /// so a clip of two strides shows only its step. With short windows,
    /// half the frames left plus w: a clip of exactly two cycles shows its
    /// period even when the peak falls a frame or two late, and the
    /// shortest clip showing T holds 2 (T - w) frames (the windows compared
    /// at T then hold T - 2w frames each, most of a cycle).
    pub fn longest_visible(&self, frames: usize, start: usize) -> usize {
        let half = (frames - start) / 2;
        match self.windows {
            Windows::Whole => half.saturating_sub(self.rule.half_window + 1),
            Windows::Short => half + self.rule.half_window,
        }
    }

    /// The largest lag computed from `start`: the longest visible period
    /// plus the derivative's reach past it (the peak rule needs the
    /// smoothed derivative one frame beyond a peak), and at least one frame
    /// left in each window.
    pub fn usable_lags(&self, frames: usize, start: usize) -> usize {
        let reach = self.longest_visible(frames, start) + self.rule.half_window + 1;
        self.lags.min(reach).min(frames - start - 1)
    }

    /// Last start frame that can still show a peak.
    pub fn last_start(&self, frames: usize) -> Option<usize> {
        frames.checked_sub(self.min_remaining())
    }
}

/// The first peak of A at the state's start, if any.
///
/// A is computed only as far as the peak rule looks: first up to `hint`
/// lags, then longer while the answer could still depend on lags not yet
/// computed. Crossings of the smoothed derivative below the computed
/// length minus the window are final, so the result is the one the whole
/// curve gives; `hint` (the last call's length) only saves work.
pub(super) fn evaluate(
    sig: &Signals,
    sums: &LagSums,
    plan: &Plan,
    hint: &mut usize,
) -> Option<Found> {
    let upto = plan.usable_lags(sig.frames, sums.start);
    let w = plan.rule.half_window;
    let full_max = plan.rule.max_period.min(upto.saturating_sub(w + 1));
    let mut len = (*hint).max(plan.rule.min_period + 2 * w + 4);
    let peak = loop {
        len = len.min(upto);
        let curve = sums.mean_curve(sig, len);
        let whole = len == upto;
        // Largest lag whose crossing the prefix decides (see above).
        let max_period = if whole {
            full_max
        } else {
            full_max.min(len.saturating_sub(w + 2))
        };
        let rule = PeakRule {
            max_period,
            ..plan.rule
        };
        match first_peak_reach(&curve, &rule) {
            Some((peak, wanted)) if whole || max_period == full_max || wanted <= max_period => {
                *hint = len;
                break peak;
            }
            None if whole || max_period == full_max => {
                *hint = len;
                return None;
            }
            _ => len += len / 2 + 1,
        }
    };
    let rank = if plan.balanced {
        peak.height * sig.spread_ratio(sums.start, peak.lag)
    } else {
        peak.height
    };
    Some(Found {
        start: sums.start,
        peak,
        rank,
    })
}

/// Whether `a` beats the best so far (ties go to the earlier start, so the
/// answer does not depend on the order of the visit).
fn better(a: &Found, best: Option<&Found>) -> bool {
    match best {
        None => true,
        Some(b) => a.rank > b.rank || (a.rank == b.rank && a.start < b.start),
    }
}

/// The start frame with the highest first peak, with the lagged sums at that
/// start; `None` when no start shows a peak.
/// `interrupt` is asked once per start frame evaluated.
pub(super) fn search(
    sig: &Signals,
    plan: &Plan,
    strategy: Strategy,
    interrupt: &dyn Interrupt,
) -> Result<Option<(Found, LagSums)>, Interrupted> {
    let Some(last) = plan.last_start(sig.frames) else {
        return Ok(None);
    };
    let exhaustive = match strategy {
        Strategy::Exhaustive => true,
        Strategy::CoarseToFine => false,
        Strategy::Auto => sig.frames * sig.channels() * (plan.lags + 1) <= EXHAUSTIVE_WORK,
    };
    let mut fft = BlockFft::new(plan.lags);
    let mut sums = LagSums::at_end(sig, plan.lags);
    sums.extend_to(sig, last, &mut fft);
    if exhaustive {
        return sweep(sig, plan, &mut sums, 0, 1, interrupt);
    }
    coarse_to_fine(sig, plan, sums, &mut fft, last, interrupt)
}

/// Walks the state down to `stop`, evaluating every `step` frames counted
/// from the state's current start; returns the best and its state.
fn sweep(
    sig: &Signals,
    plan: &Plan,
    sums: &mut LagSums,
    stop: usize,
    step: usize,
    interrupt: &dyn Interrupt,
) -> Result<Option<(Found, LagSums)>, Interrupted> {
    let origin = sums.start;
    let mut hint = 0;
    let mut best: Option<(Found, LagSums)> = None;
    loop {
        if (origin - sums.start).is_multiple_of(step) {
            check(interrupt)?;
            if let Some(found) = evaluate(sig, sums, plan, &mut hint)
                && better(&found, best.as_ref().map(|b| &b.0))
            {
                best = Some((found, sums.clone()));
            }
        }
        if sums.start <= stop {
            return Ok(best);
        }
        sums.step_down(sig);
    }
}

fn coarse_to_fine(
    sig: &Signals,
    plan: &Plan,
    mut sums: LagSums,
    fft: &mut BlockFft,
    last: usize,
    interrupt: &dyn Interrupt,
) -> Result<Option<(Found, LagSums)>, Interrupted> {
    let block = BlockFft::block_len(plan.lags);
    // Grid: `last`, then multiples of `block` below it, down to 0.
    let mut grid: Vec<(Found, LagSums)> = Vec::new();
    let mut hint = 0;
    loop {
        check(interrupt)?;
        if let Some(found) = evaluate(sig, &sums, plan, &mut hint) {
            grid.push((found, sums.clone()));
            grid.sort_by(|a, b| {
                b.0.rank
                    .total_cmp(&a.0.rank)
                    .then(a.0.start.cmp(&b.0.start))
            });
            grid.truncate(CANDIDATES);
        }
        if sums.start == 0 {
            break;
        }
        let next = if sums.start.is_multiple_of(block) {
            sums.start - block
        } else {
            sums.start - sums.start % block
        };
        sums.extend_to(sig, next, fft);
    }
    let mid_step = (block / MID_STEPS).max(1);
    let mut best: Option<(Found, LagSums)> = None;
    for (_, state) in grid {
        // Middle level: the cell either side of the grid point.
        let mut mid = state;
        let top = (mid.start + block - 1).min(last);
        while mid.start < top {
            mid.step_up(sig);
        }
        let bottom = mid.start.saturating_sub(2 * block - 1);
        let Some((_, mut fine)) = sweep(sig, plan, &mut mid, bottom, mid_step, interrupt)? else {
            continue;
        };
        // Fine level: every frame within one middle step of the best.
        let top = (fine.start + mid_step - 1).min(last);
        while fine.start < top {
            fine.step_up(sig);
        }
        let bottom = fine.start.saturating_sub(2 * mid_step - 1);
        if let Some(candidate) = sweep(sig, plan, &mut fine, bottom, 1, interrupt)?
            && better(&candidate.0, best.as_ref().map(|b| &b.0))
        {
            best = Some(candidate);
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::super::autocorr::tests::direct_pearson;
    use super::*;
    use crate::domain::interrupt::Never;
    use crate::domain::rng::SplitMix64;

    /// A stand of `lead` frames, then a periodic motion with `period` frames.
    fn lead_in_columns(lead: usize, period: f64, frames: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = SplitMix64::new(seed);
        (0..6)
            .map(|k| {
                let phase = k as f64 * 0.9;
                (0..frames)
                    .map(|f| {
                        let t = f.saturating_sub(lead) as f64;
                        let gait = if f < lead {
                            0.0
                        } else {
                            let w = std::f64::consts::TAU * t / period;
                            30.0 * (w + phase).sin() + 8.0 * (2.0 * w + 2.0 * phase).sin()
                        };
                        gait + 10.0 * k as f64 + 0.5 * rng.normal()
                    })
                    .collect()
            })
            .collect()
    }

    fn plan(min_period: usize, max_period: usize, windows: Windows) -> Plan {
        let rule = PeakRule {
            min_period,
            max_period,
            half_window: 2,
            prominence: 0.1,
            stride_margin: 0.05,
        };
        Plan::new(rule, windows, true)
    }

    /// The peak rule with its longest period capped to what `upto` lags
    /// can show.
    fn rule_up_to(plan: &Plan, upto: usize) -> PeakRule {
        PeakRule {
            max_period: plan
                .rule
                .max_period
                .min(upto.saturating_sub(plan.rule.half_window + 1)),
            ..plan.rule
        }
    }

    /// The method written literally: every S, every lag, two-pass Pearson.
    fn direct_search(cols: &[Vec<f64>], plan: &Plan) -> Option<Found> {
        let frames = cols[0].len();
        let mut best: Option<Found> = None;
        for s in 0..=plan.last_start(frames)? {
            let upto = plan.usable_lags(frames, s);
            let curve: Vec<f64> = (0..=upto)
                .map(|tau| {
                    cols.iter().map(|x| direct_pearson(x, s, tau)).sum::<f64>() / cols.len() as f64
                })
                .collect();
            let rule = rule_up_to(plan, upto);
            if let Some(peak) = first_peak(&curve, &rule) {
                let rank = if plan.balanced {
                    let t = peak.lag;
                    // Per frame: the next cycle may be cut short by the clip's end.
                    let var = |c: &[f64]| {
                        let m = c.iter().sum::<f64>() / c.len() as f64;
                        c.iter().map(|v| (v - m).powi(2)).sum::<f64>() / c.len() as f64
                    };
                    let next = (s + 2 * t).min(frames);
                    let v1: f64 = cols.iter().map(|x| var(&x[s..s + t])).sum();
                    let v2: f64 = cols.iter().map(|x| var(&x[s + t..next])).sum();
                    peak.height * (v1.min(v2) / v1.max(v2)).sqrt()
                } else {
                    peak.height
                };
                let found = Found {
                    start: s,
                    peak,
                    rank,
                };
                if better(&found, best.as_ref()) {
                    best = Some(found);
                }
            }
        }
        best
    }

    #[test]
    fn the_fast_search_finds_the_same_start_and_period_as_the_definition() {
        let cases = [
            (40, 23.0, 200, 1, true),
            (0, 31.5, 180, 2, true),
            (70, 17.0, 240, 3, false),
            (30, 21.0, 160, 4, false),
        ];
        let windows = [Windows::Whole, Windows::Short];
        for ((lead, period, frames, seed, balanced), windows) in
            cases.into_iter().zip(windows.into_iter().cycle())
        {
            let cols = lead_in_columns(lead, period, frames, seed);
            let plan = Plan {
                balanced,
                ..plan(8, 60, windows)
            };
            let want = direct_search(&cols, &plan).expect("a peak");
            let (got, _) = search(&Signals::new(&cols), &plan, Strategy::Exhaustive, &Never)
                .expect("not interrupted")
                .expect("a peak");
            assert_eq!(got.start, want.start, "lead {lead}");
            assert_eq!(got.peak.lag, want.peak.lag, "lead {lead}");
            assert!((got.peak.height - want.peak.height).abs() < 1e-9);
            assert!((got.rank - want.rank).abs() < 1e-9);
            assert!(
                got.start >= lead,
                "start {} inside the stand of {lead}",
                got.start
            );
            assert!(
                (got.peak.lag as f64 - period).abs() <= 1.0,
                "period {}",
                got.peak.lag
            );
        }
    }

    #[test]
    fn the_partial_curve_gives_the_peak_of_the_whole_curve_at_every_start() {
        // Periods from short to near the longest lag, with and without a
        // stand, so peaks fall early, late and beyond the first prefix.
        let windows = [Windows::Whole, Windows::Short];
        for (case, ((lead, period), windows)) in [
            (0, 9.0),
            (40, 23.0),
            (10, 41.5),
            (0, 58.0),
            (80, 13.0),
            (0, 41.5),
        ]
        .into_iter()
        .zip(windows.into_iter().cycle())
        .enumerate()
        {
            let cols = lead_in_columns(lead, period, 260, case as u64 + 10);
            let sig = Signals::new(&cols);
            let plan = plan(8, 60, windows);
            let mut sums = LagSums::at_end(&sig, plan.lags);
            let mut hint = 0;
            let mut seen = 0;
            while sums.start > 0 {
                sums.step_down(&sig);
                let Some(upto) = plan.last_start(sig.frames).and_then(|last| {
                    (sums.start <= last).then(|| plan.usable_lags(sig.frames, sums.start))
                }) else {
                    continue;
                };
                let whole = sums.mean_curve(&sig, upto);
                let rule = rule_up_to(&plan, upto);
                let want = first_peak(&whole, &rule);
                let got = evaluate(&sig, &sums, &plan, &mut hint).map(|f| f.peak);
                assert_eq!(got, want, "case {case}, start {}", sums.start);
                seen += usize::from(want.is_some());
            }
            assert!(seen > 100, "case {case}: only {seen} starts with a peak");
        }
    }

    #[test]
    fn coarse_to_fine_agrees_with_the_exhaustive_search_on_a_long_clip() {
        let cols = lead_in_columns(300, 37.0, 3000, 5);
        let plan = plan(8, 90, Windows::Whole);
        let sig = Signals::new(&cols);
        let (all, _) = search(&sig, &plan, Strategy::Exhaustive, &Never)
            .expect("not interrupted")
            .expect("a peak");
        let (fast, _) = search(&sig, &plan, Strategy::CoarseToFine, &Never)
            .expect("not interrupted")
            .expect("a peak");
        assert_eq!(fast.peak.lag, all.peak.lag);
        assert!(fast.start >= 300, "start {}", fast.start);
        assert!(
            all.peak.height - fast.peak.height < 0.01,
            "{} vs {}",
            fast.peak.height,
            all.peak.height
        );
    }
}
