//! How well a cut cycle closes, and the small move of the cut that closes it
//! better.
//!
//! Played in a loop, a cycle [S, S+T) steps from frame S+T-1 back to frame S.
//! That step should look like any other step of the motion: the seam ratio
//! divides it by the channel's median frame-to-frame step (1 is a seamless
//! loop at an average-speed moment). The cut is adjusted by the pose distance
//! between frame S+T (where the motion really goes next) and frame S.

use super::autocorr::Signals;

fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    })
}

/// Median frame-to-frame step of every channel over frames `[start, end)`;
/// 0 for a channel that does not move there.
pub(super) fn median_steps(cols: &[Vec<f64>], start: usize, end: usize) -> Vec<f64> {
    cols.iter()
        .map(|x| {
            let mut steps: Vec<f64> = x[start..end]
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .collect();
            median(&mut steps).unwrap_or(0.0)
        })
        .collect()
}

/// The seam ratio of the cycle `[start, start + len)`: per channel the step
/// from the last frame back to the first over the channel's median step in
/// the cycle, then the median over channels. Channels that do not move in
/// the cycle are left out; 0 when none moves.
pub(crate) fn seam_ratio(cols: &[Vec<f64>], start: usize, len: usize) -> f64 {
    let mut ratios: Vec<f64> = channel_seams(cols, start, len)
        .into_iter()
        .flatten()
        .collect();
    median(&mut ratios).unwrap_or(0.0)
}

/// Per channel, the step from the cycle's last frame back to its first over
/// the channel's median step in the cycle; `None` for a channel that does
/// not move in the cycle.
pub(super) fn channel_seams(cols: &[Vec<f64>], start: usize, len: usize) -> Vec<Option<f64>> {
    let end = start + len;
    let steps = median_steps(cols, start, end);
    cols.iter()
        .zip(&steps)
        .map(|(x, &s)| (s > 0.0).then(|| (x[start] - x[end - 1]).abs() / s))
        .collect()
}

/// Root mean square over channels of `(x[start + len] - x[start]) / step`:
/// how far the pose after the cycle is from its first pose, in steps.
fn closure_distance(cols: &[Vec<f64>], steps: &[f64], start: usize, len: usize) -> f64 {
    let mut sum = 0.0;
    let mut count = 0usize;
    for (x, &s) in cols.iter().zip(steps) {
        if s > 0.0 {
            let e = (x[start + len] - x[start]) / s;
            sum += e * e;
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt()
    }
}

/// A cut and its autocorrelation score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Cut {
    pub start: usize,
    pub len: usize,
    pub score: f64,
}

/// Among cuts within `shift` frames of `found` in start and one frame in
/// length (lengths kept in `[min_len, max_len]`), the one whose closure
/// distance over the `pose` columns is smallest while its score (on `sig`)
/// stays within `tolerance` of the found one. The found cut wins ties.
pub(super) fn adjust_cut(
    sig: &Signals,
    pose: &[Vec<f64>],
    found: Cut,
    shift: usize,
    min_len: usize,
    max_len: usize,
    tolerance: f64,
) -> Cut {
    let frames = sig.frames;
    let steps = median_steps(pose, found.start, found.start + found.len);
    let distance = |c: &Cut| closure_distance(pose, &steps, c.start, c.len);
    let mut best = found;
    let mut best_distance = if found.start + found.len < frames {
        distance(&found)
    } else {
        f64::INFINITY
    };
    let lo = found.start.saturating_sub(shift);
    for start in lo..=found.start + shift {
        for len in found.len.saturating_sub(1)..=found.len + 1 {
            // Frame start+len must exist, and the score needs a full cycle of overlap.
            if len < min_len.max(1)
                || len > max_len
                || start + 2 * len > frames
                || (start, len) == (found.start, found.len)
            {
                continue;
            }
            let candidate = Cut {
                start,
                len,
                score: sig.mean_at(start, len),
            };
            if candidate.score < found.score - tolerance {
                continue;
            }
            let d = distance(&candidate);
            // Rounding-level gains are not worth moving the cut for.
            if d + 1e-9 < best_distance {
                best = candidate;
                best_distance = d;
            }
        }
    }
    best
}

/// Most candidates [`close_cut`] computes a score for: each costs a
/// correlation over the rest of the clip.
const MAX_SCORED: usize = 64;

/// How far [`close_cut`] looks around a cut, and what it may lose.
#[derive(Debug, Clone, Copy)]
pub(super) struct Reach {
    /// Starts within this many frames either side of the cut's start.
    pub starts: usize,
    /// Lengths within this many frames of the cut's length.
    pub lengths: usize,
    pub min_len: usize,
    pub max_len: usize,
    /// Lowest score a cut may have.
    pub min_score: f64,
    /// Seam ratio at or below which a cut closes.
    pub seam_limit: f64,
}

/// What [`close_cut`] looked at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Tried {
    pub starts: [usize; 2],
    pub lengths: [usize; 2],
    /// Cuts whose closure was measured.
    pub candidates: usize,
    /// Cuts whose score was computed, best closing first, until one had
    /// at least the lowest score and a seam ratio within the limit.
    pub scored: usize,
}

/// The median over channels of `|x[start + len] - x[start]|` in units of
/// `steps` (one step per channel, 0 for a still channel, which is left
/// out): how far the motion after the cycle is from the cycle's first pose.
/// Unlike the seam step itself it is not lowered by a cut one frame too
/// long (which repeats a pose at the seam); needs `start + len < frames`.
fn closure_in_steps(cols: &[Vec<f64>], steps: &[f64], start: usize, len: usize) -> f64 {
    let mut ratios: Vec<f64> = cols
        .iter()
        .zip(steps)
        .filter(|(_, s)| **s > 0.0)
        .map(|(x, s)| (x[start + len] - x[start]).abs() / s)
        .collect();
    median(&mut ratios).unwrap_or(0.0)
}

/// The cut within `reach` of `cut` that closes best over the `pose`
/// columns ([`closure_in_steps`], in the median steps of `cut`, so that
/// every candidate is judged on one scale) among those whose score on `sig`
/// is at least `reach.min_score`: the first, in that order, whose seam ratio
/// is within `reach.seam_limit`, or else the best closing one. Candidates
/// are ranked by closure first and scored in that order, so only the few
/// that close best cost a correlation. Keeps `cut` when nothing closes
/// better.
pub(super) fn close_cut(sig: &Signals, pose: &[Vec<f64>], cut: Cut, reach: Reach) -> (Cut, Tried) {
    let frames = sig.frames;
    let steps = median_steps(pose, cut.start, cut.start + cut.len);
    let lengths = [
        cut.len
            .saturating_sub(reach.lengths)
            .max(reach.min_len.max(2)),
        (cut.len + reach.lengths).min(reach.max_len),
    ];
    let starts = [
        cut.start.saturating_sub(reach.starts),
        cut.start + reach.starts,
    ];
    let current = if cut.start + cut.len < frames {
        closure_in_steps(pose, &steps, cut.start, cut.len)
    } else {
        f64::INFINITY
    };
    let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
    for len in lengths[0]..=lengths[1] {
        // The score needs a whole cycle of overlap, as in `adjust_cut`.
        let last = (frames.saturating_sub(2 * len)).min(starts[1]);
        for start in starts[0]..=last {
            let closure = closure_in_steps(pose, &steps, start, len);
            if closure < current {
                candidates.push((closure, start, len));
            }
        }
    }
    // Ties go to the cut nearest the found one, then the earlier start.
    candidates.sort_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.abs_diff(cut.start).cmp(&b.1.abs_diff(cut.start)))
            .then(a.2.abs_diff(cut.len).cmp(&b.2.abs_diff(cut.len)))
            .then(a.1.cmp(&b.1))
    });
    let mut tried = Tried {
        starts: [
            starts[0],
            starts[1].min(frames.saturating_sub(2 * lengths[0])),
        ],
        lengths,
        candidates: candidates.len(),
        scored: 0,
    };
    let mut best_closing = None;
    for &(_, start, len) in candidates.iter().take(MAX_SCORED) {
        tried.scored += 1;
        let score = sig.mean_at(start, len);
        if score < reach.min_score {
            continue;
        }
        let candidate = Cut { start, len, score };
        if seam_ratio(pose, start, len) <= reach.seam_limit {
            return (candidate, tried);
        }
        best_closing.get_or_insert(candidate);
    }
    (best_closing.unwrap_or(cut), tried)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(period: f64, frames: usize, phase: f64) -> Vec<f64> {
        (0..frames)
            .map(|f| 20.0 * (std::f64::consts::TAU * f as f64 / period + phase).sin())
            .collect()
    }

    #[test]
    fn a_whole_period_closes_with_a_ratio_near_the_local_speed() {
        // A cut at a zero crossing of a sine (its fastest point) closes with
        // the step it would take anyway, the largest one: with 40 samples a
        // cycle, steps go as |cos| at 4.5 + 9 j degrees and the median of
        // the 39 is the one at 49.5 degrees.
        let cols = vec![sine(40.0, 200, 0.0)];
        let r = seam_ratio(&cols, 40, 40);
        let want = 4.5f64.to_radians().cos() / 49.5f64.to_radians().cos();
        assert!((r - want).abs() < 1e-9, "{r} vs {want}");
        // One frame short of the period leaves a gap of about two steps.
        let short = seam_ratio(&cols, 40, 38);
        assert!(short > r + 1.0, "{short}");
    }

    #[test]
    fn adjusting_a_cut_one_frame_too_long_restores_the_period() {
        let cols = vec![
            sine(30.0, 300, 0.0),
            sine(30.0, 300, 1.0),
            sine(15.0, 300, 0.3),
        ];
        let sig = Signals::new(&cols);
        let found = Cut {
            start: 50,
            len: 31,
            score: sig.mean_at(50, 31),
        };
        let adjusted = adjust_cut(&sig, &sig.cols, found, 2, 5, 100, 0.05);
        assert_eq!(adjusted.len, 30);
        assert!(adjusted.score > found.score, "{adjusted:?}");
    }

    #[test]
    fn the_wider_search_brings_a_cut_three_frames_too_long_back_to_the_period() {
        let cols = vec![
            sine(30.0, 300, 0.0),
            sine(30.0, 300, 1.0),
            sine(15.0, 300, 0.3),
        ];
        let sig = Signals::new(&cols);
        let cut = Cut {
            start: 50,
            len: 33,
            score: sig.mean_at(50, 33),
        };
        let reach = Reach {
            starts: 60,
            lengths: 3,
            min_len: 5,
            max_len: 100,
            min_score: 0.9,
            seam_limit: 3.0,
        };
        let (closed, tried) = close_cut(&sig, &sig.cols, cut, reach);
        assert_eq!(closed.len, 30, "{closed:?}");
        assert!(closed.start.abs_diff(50) <= 60, "{closed:?}");
        assert!(closed.score > 0.99, "{closed:?}");
        assert!(seam_ratio(&cols, closed.start, closed.len) < 1.5);
        assert_eq!(tried.lengths, [30, 36]);
        assert_eq!(tried.starts[0], 0);
        assert!(tried.candidates > 0 && tried.scored >= 1, "{tried:?}");
        // With a score nothing reaches, the cut stays.
        let strict = Reach {
            min_score: 1.5,
            ..reach
        };
        let (kept, tried) = close_cut(&sig, &sig.cols, cut, strict);
        assert_eq!(kept, cut);
        assert_eq!(tried.scored, tried.candidates.min(MAX_SCORED));
    }

    #[test]
    fn a_cut_that_already_closes_is_kept() {
        let cols = vec![sine(30.0, 300, 0.0), sine(30.0, 300, 1.0)];
        let sig = Signals::new(&cols);
        let found = Cut {
            start: 50,
            len: 30,
            score: sig.mean_at(50, 30),
        };
        assert_eq!(adjust_cut(&sig, &sig.cols, found, 2, 5, 100, 0.05), found);
    }
}
