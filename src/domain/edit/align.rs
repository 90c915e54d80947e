//! Time alignment of blend inputs before they are mixed: without it two
//! walks whose cycles start at different phases mix a left stance with a
//! right swing and the feet shuffle.
//!
//! - Cyclic clips (each closes as a loop: seam ratio within
//!   [`CYCLIC_SEAM_RATIO`]): each clip after the first is shifted along its
//!   own cycle so that its feet strike at the first clip's phases (the
//!   circular mean over the feet found striking in both). Foot strikes
//!   first, because the plant is what a blend out of phase loses: on the
//!   shared walks, cross-correlation of the whole pose picked shifts a
//!   quarter cycle off between different styles. Clips without legs or
//!   strikes (a wave) fall back to circular cross-correlation of the
//!   rotation channels off the body root.
//! - Open clips whose feet strike (walks): registration by footsteps
//!   (the default). Each clip's strikes are paired in order with the first
//!   clip's strikes of the same foot; the paired strikes become knots of a
//!   common timeline (each knot at the weighted mean of the clips' times),
//!   and every clip is warped onto it piecewise linearly, so every step of
//!   the blend mixes a step of each input, stance with stance. Before the
//!   first and after the last knot each clip runs at the rate of its
//!   first and last step, and the blend covers only the stretch every
//!   weighted clip has frames for (a clip with more steps than another
//!   loses those it cannot pair). Without it two walks of different
//!   cadence drift out of step and the blend's feet never stop.
//! - Open clips: optionally dynamic time warping of each clip onto the
//!   first's timeline within a band of [`DTW_BAND`] of the frames.
//!
//! - Aligned by phase or by footsteps, each clip after the first is also
//!   turned about the vertical onto the first clip's mean heading and
//!   moved to start on the ground where the first starts: two walks in
//!   opposite directions would otherwise mix into a body that barely
//!   moves over walking legs (four of the seven blends of two shared
//!   walks).
//!
//! Phases are fractions of a cycle; times are in frames.

use crate::domain::bvh::{Axis, Bvh, ChannelKind};
use crate::domain::contact::{
    ContactOptions, FeetSpec, foot_tracks, ground_report, ground_report_of,
};
use crate::domain::cycle::SEAM_RATIO_LIMIT_DEFAULT;
use crate::domain::cycle::seam::seam_ratio;
use crate::domain::motion::{motion_root, resample_cycle_linear, root_position_channels};

use super::connect::{mean_heading, turn_root};

/// Largest seam ratio (see `extract-cycle`) of a clip that counts as one
/// cycle for phase alignment.
pub const CYCLIC_SEAM_RATIO: f64 = SEAM_RATIO_LIMIT_DEFAULT;

/// Half width of the dynamic time warping band, as a share of the frames.
pub const DTW_BAND: f64 = 0.1;

/// Most cells (frames x band width) a time warp may fill: bounds its time
/// and memory (about 64 MB).
pub const DTW_MAX_CELLS: usize = 8_000_000;

/// Samples per cycle at which phases are compared.
const PHASE_SAMPLES: usize = 256;

/// How blend aligns its clips in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BlendAlign {
    /// Phase alignment when every clip is one cycle, else registration by
    /// footsteps when every clip has strikes to pair, else none.
    #[default]
    Auto,
    /// Phase alignment (every clip must be one cycle).
    Phase,
    /// Registration by footsteps (open clips whose feet strike).
    Steps,
    /// Dynamic time warping onto the first clip's timeline.
    Dtw,
    /// Linear time normalisation only.
    Off,
}

/// How one clip was moved in time.
#[derive(Debug, Clone, PartialEq)]
pub enum ClipAlignment {
    /// Unchanged (the first clip, or alignment off).
    None,
    /// Started later along its cycle by `fraction` of it (`frames` of its
    /// own frames), found from foot strikes (`by_strikes`) or by
    /// cross-correlation.
    Phase {
        fraction: f64,
        frames: f64,
        by_strikes: bool,
    },
    /// Registered by footsteps: `strikes` strikes paired with the other
    /// clips', the clip's frames `from_frame..=to_frame` used (its own
    /// frame times), and the slowest and fastest rate (clip frames per
    /// blend frame) of its warp.
    Steps {
        strikes: usize,
        from_frame: f64,
        to_frame: f64,
        rate_min: f64,
        rate_max: f64,
    },
    /// Warped onto the first clip's timeline: the mean and largest
    /// distance (frames of the common timeline) between a frame and the
    /// frame it was matched to.
    Warp {
        mean_shift_frames: f64,
        max_shift_frames: f64,
        band_frames: usize,
    },
}

/// Rotation channels off the body root: the pose, without the heading.
pub(super) fn pose_channels(bvh: &Bvh) -> Vec<usize> {
    let root = motion_root(bvh);
    bvh.channel_layout()
        .into_iter()
        .enumerate()
        .filter(|(_, (j, c))| *j != root && c.kind == ChannelKind::Rotation)
        .map(|(i, _)| i)
        .collect()
}

/// Whether the clip closes as one cycle (its continuous columns `cols`).
pub(super) fn is_cycle(cols: &[Vec<f64>], channels: &[usize]) -> bool {
    let frames = cols.first().map_or(0, Vec::len);
    if frames < 3 || channels.is_empty() {
        return false;
    }
    let picked: Vec<Vec<f64>> = channels.iter().map(|&c| cols[c].clone()).collect();
    seam_ratio(&picked, 0, frames) <= CYCLIC_SEAM_RATIO
}

/// What one cycle adds to a column: a position's travel (the mean step
/// carried on one frame past the end), whole turns of an angle.
fn cycle_drift(x: &[f64], position: bool) -> f64 {
    let n = x.len();
    if n < 2 {
        return 0.0;
    }
    let span = x[n - 1] - x[0];
    if position {
        span * n as f64 / (n - 1) as f64
    } else {
        360.0 * (span / 360.0).round()
    }
}

fn centred(x: Vec<f64>) -> Vec<f64> {
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    x.into_iter().map(|v| v - mean).collect()
}

/// The phase (fraction of a cycle, in [0, 1)) by which `clip` must start
/// later to match `reference`: the circular shift of least squared
/// difference over `channels`, refined between samples by a parabola.
pub(super) fn phase_offset(reference: &[Vec<f64>], clip: &[Vec<f64>], channels: &[usize]) -> f64 {
    let n = PHASE_SAMPLES;
    let sample = |cols: &[Vec<f64>]| -> Vec<Vec<f64>> {
        channels
            .iter()
            .map(|&c| {
                centred(resample_cycle_linear(
                    &cols[c],
                    n,
                    cycle_drift(&cols[c], false),
                ))
            })
            .collect()
    };
    let (a, b) = (sample(reference), sample(clip));
    let cost = |s: usize| -> f64 {
        a.iter()
            .zip(&b)
            .map(|(x, y)| (0..n).map(|f| (x[f] - y[(f + s) % n]).powi(2)).sum::<f64>())
            .sum()
    };
    let costs: Vec<f64> = (0..n).map(cost).collect();
    let best = (0..n)
        .min_by(|&i, &j| costs[i].total_cmp(&costs[j]))
        .unwrap_or(0);
    let (before, at, after) = (
        costs[(best + n - 1) % n],
        costs[best],
        costs[(best + 1) % n],
    );
    let curvature = before - 2.0 * at + after;
    let refine = if curvature > 0.0 {
        (0.5 * (before - after) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let fraction = (best as f64 + refine) / n as f64;
    fraction.rem_euclid(1.0)
}

/// Where each foot (left, right) strikes in a one-cycle clip, as a
/// fraction of the cycle; `None` without legs.
pub(super) fn strike_phases(bvh: &Bvh, feet: &FeetSpec) -> Option<[Option<f64>; 2]> {
    let r = ground_report(
        bvh,
        feet,
        &ContactOptions::default(),
        None,
        Some(bvh.frames as f64),
    )
    .ok()?;
    Some([0, 1].map(|s| r.stance.get(s).and_then(|st| st.strike_phase)))
}

/// The phase by which a clip striking at `clip` must start later to strike
/// at `reference`'s phases: the circular mean over the feet known in both.
pub(super) fn strike_offset(reference: [Option<f64>; 2], clip: [Option<f64>; 2]) -> Option<f64> {
    let (mut x, mut y, mut n) = (0.0, 0.0, 0);
    for (a, b) in reference.iter().zip(&clip) {
        if let (Some(a), Some(b)) = (a, b) {
            let angle = (b - a) * std::f64::consts::TAU;
            x += angle.cos();
            y += angle.sin();
            n += 1;
        }
    }
    if n == 0 || x.hypot(y) < 1e-9 {
        return None;
    }
    Some((y.atan2(x) / std::f64::consts::TAU).rem_euclid(1.0))
}

/// Linear sample of a cycle at time `t` (frames, any real), the cycle
/// repeating with `drift` added per cycle.
fn cycle_at(x: &[f64], t: f64, drift: f64) -> f64 {
    let n = x.len() as f64;
    let turns = (t / n).floor();
    let u = t - turns * n;
    let i0 = (u.floor() as usize).min(x.len() - 1);
    let w = u - i0 as f64;
    let next = x.get(i0 + 1).copied().unwrap_or(x[0] + drift);
    x[i0] * (1.0 - w) + next * w + turns * drift
}

/// The horizontal travel per cycle (X, Z, clip units) that keeps the
/// stance spanning a one-cycle clip's wrap on its footprint: the mean over
/// the foot points in contact in both the first and the last frame of how
/// far they lie apart. A clip cut a frame longer or shorter than its stride
/// travels a frame's worth (about 4.7 cm at a walk) more or less by its
/// root than by its feet, and the root's own travel would make the
/// planted foot jump where the wrap lands mid-clip. `None` without legs or
/// such a stance.
pub(super) fn footprint_drift(bvh: &Bvh, feet: &FeetSpec) -> Option<[f64; 2]> {
    let tracks = foot_tracks(bvh, feet).ok()?;
    let r = ground_report_of(&tracks, &ContactOptions::default(), None, None, None).ok()?;
    let last = tracks.frames().checked_sub(1)?;
    let (mut sum, mut count) = ([0.0, 0.0], 0);
    for s in 0..2 {
        for p in 0..2 {
            let on = r.contacts.feet[s].point(p);
            if on[0] && on[last] {
                let (a, b) = (tracks.points[s][p][0], tracks.points[s][p][last]);
                sum[0] += b[0] - a[0];
                sum[1] += b[2] - a[2];
                count += 1;
            }
        }
    }
    (count > 0).then(|| sum.map(|v| v / count as f64))
}

/// The clip's columns started `fraction` of a cycle later (same frames);
/// `ground_drift` (X, Z) replaces the motion root's horizontal travel per
/// cycle (see [`footprint_drift`]).
pub(super) fn shift_cycle(
    layout: &Bvh,
    cols: &[Vec<f64>],
    fraction: f64,
    ground_drift: Option<[f64; 2]>,
) -> Vec<Vec<f64>> {
    let kinds = layout.channel_layout();
    let root = motion_root(layout);
    cols.iter()
        .zip(&kinds)
        .map(|(x, (j, ch))| {
            if x.is_empty() {
                return Vec::new();
            }
            let position = ch.kind == ChannelKind::Position;
            let drift = match (ground_drift, *j == root && position, ch.axis) {
                (Some(d), true, Axis::X) => d[0],
                (Some(d), true, Axis::Z) => d[1],
                _ => cycle_drift(x, position),
            };
            let start = fraction * x.len() as f64;
            (0..x.len())
                .map(|f| cycle_at(x, f as f64 + start, drift))
                .collect()
        })
        .collect()
}

/// Dynamic time warping of `clip` onto `reference` (both of one length,
/// over `channels`) within a band of `band` frames either side of the
/// diagonal: for each reference frame, the (mean) clip time matched to it.
/// `None` when the band would exceed [`DTW_MAX_CELLS`].
pub(super) fn warp_times(
    reference: &[Vec<f64>],
    clip: &[Vec<f64>],
    channels: &[usize],
    band: usize,
) -> Option<Vec<f64>> {
    let n = reference.first().map_or(0, Vec::len);
    let width = 2 * band + 1;
    if n == 0 || n.checked_mul(width)? > DTW_MAX_CELLS {
        return None;
    }
    let distance = |i: usize, j: usize| -> f64 {
        channels
            .iter()
            .map(|&c| (reference[c][i] - clip[c][j]).powi(2))
            .sum()
    };
    // cost[i][k] is cell (i, j = i + k - band); out of range is infinite.
    let mut cost = vec![f64::INFINITY; n * width];
    let at = |cost: &[f64], i: usize, j: isize| -> f64 {
        let k = j - i as isize + band as isize;
        if j < 0 || j >= n as isize || k < 0 || k >= width as isize {
            f64::INFINITY
        } else {
            cost[i * width + k as usize]
        }
    };
    // The cells a path may reach cell (i, j) from: (i - 1, j), (i - 1,
    // j - 1) and (i, j - 1); outside the band or the grid, infinite.
    let predecessors = |cost: &[f64], i: usize, j: isize| -> (f64, f64, f64) {
        let (up, diag) = if i > 0 {
            (at(cost, i - 1, j), at(cost, i - 1, j - 1))
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        (up, diag, at(cost, i, j - 1))
    };
    for i in 0..n {
        for k in 0..width {
            let j = i as isize + k as isize - band as isize;
            if j < 0 || j >= n as isize {
                continue;
            }
            let d = distance(i, j as usize);
            let prev = if i == 0 && j == 0 {
                0.0
            } else {
                let (up, diag, left) = predecessors(&cost, i, j);
                up.min(diag).min(left)
            };
            cost[i * width + k] = d + prev;
        }
    }
    // Walk back from the last cell, collecting each reference frame's
    // matched clip frames.
    let (mut i, mut j) = (n - 1, n as isize - 1);
    let mut sums = vec![(0.0, 0usize); n];
    loop {
        sums[i].0 += j as f64;
        sums[i].1 += 1;
        if i == 0 && j == 0 {
            break;
        }
        let (up, diag, left) = predecessors(&cost, i, j);
        if diag <= up && diag <= left {
            i -= 1;
            j -= 1;
        } else if up <= left {
            i -= 1;
        } else {
            j -= 1;
        }
    }
    Some(sums.into_iter().map(|(s, c)| s / c.max(1) as f64).collect())
}

/// Linear samples of an open series at times `t` (frames).
pub(super) fn sample_at(x: &[f64], times: &[f64]) -> Vec<f64> {
    let last = x.len().saturating_sub(1);
    times
        .iter()
        .map(|&t| {
            let t = t.clamp(0.0, last as f64);
            let i0 = (t.floor() as usize).min(last);
            let w = t - i0 as f64;
            let next = x.get(i0 + 1).copied().unwrap_or(x[i0]);
            x[i0] * (1.0 - w) + next * w
        })
        .collect()
}

/// Strikes of an open clip: (frame, side index 0 left / 1 right), in time
/// order, without the clip's first frame (a stance the clip starts in has
/// no strike). `None` without legs.
pub(super) fn strike_events(bvh: &Bvh, feet: &FeetSpec) -> Option<Vec<(usize, usize)>> {
    let r = ground_report(bvh, feet, &ContactOptions::default(), None, None).ok()?;
    let mut events: Vec<(usize, usize)> = r
        .stance
        .iter()
        .enumerate()
        .flat_map(|(side, st)| {
            st.strikes
                .iter()
                .filter(|&&f| f > 0)
                .map(move |&f| (f, side))
        })
        .collect();
    events.sort_unstable();
    Some(events)
}

/// Pairs of strikes (index in `a`, index in `b`) of the same foot, in
/// order, each later than the last in both: starting from the first or
/// second strike of each (whichever pairing is longest; on a tie the one
/// that skips fewer frames of the clips' heads), up to the first strike
/// whose foot differs.
pub(super) fn pair_strikes(a: &[(usize, usize)], b: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let mut best: Vec<(usize, usize)> = Vec::new();
    let mut best_skip = usize::MAX;
    for (i0, j0) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
        let mut pairs = Vec::new();
        let (mut i, mut j) = (i0, j0);
        while i < a.len() && j < b.len() && a[i].1 == b[j].1 {
            pairs.push((i, j));
            i += 1;
            j += 1;
        }
        let skip = pairs.first().map_or(usize::MAX, |&(i, j)| a[i].0 + b[j].0);
        if pairs.len() > best.len() || (pairs.len() == best.len() && skip < best_skip) {
            best = pairs;
            best_skip = skip;
        }
    }
    best
}

/// A common timeline registered by footsteps: knot `i` is at blend time
/// `knots[i]` and at time `clip_knots[k][i]` of clip `k` (frames); the
/// blend runs from `start` to `end` (blend time).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct StepTimeline {
    knots: Vec<f64>,
    clip_knots: Vec<Vec<f64>>,
    start: f64,
    end: f64,
}

/// Linear between knots `(u, t)`, extended beyond the first and last at
/// the rate of the first and last segment (at least two knots, `u`
/// strictly increasing).
fn piecewise(u: &[f64], t: &[f64], x: f64) -> f64 {
    let last = u.len() - 2;
    let seg = u[1..=last].iter().take_while(|&&k| k <= x).count();
    t[seg] + (x - u[seg]) * (t[seg + 1] - t[seg]) / (u[seg + 1] - u[seg])
}

impl StepTimeline {
    /// The timeline of clips with strike `events`, `frames` long, weighted
    /// `w` (summing to 1): `None` when fewer than two strikes pair up in
    /// every clip.
    pub(super) fn new(events: &[Vec<(usize, usize)>], frames: &[usize], w: &[f64]) -> Option<Self> {
        let first = events.first()?;
        // For each strike of the first clip, its partner in every clip.
        let mut partners: Vec<Vec<Option<usize>>> = vec![vec![None; events.len()]; first.len()];
        for (i, row) in partners.iter_mut().enumerate() {
            row[0] = Some(i);
        }
        for (k, other) in events.iter().enumerate().skip(1) {
            for (i, j) in pair_strikes(first, other) {
                partners[i][k] = Some(j);
            }
        }
        let clip_knots: Vec<Vec<f64>> = (0..events.len())
            .map(|k| {
                partners
                    .iter()
                    .filter(|row| row.iter().all(Option::is_some))
                    .filter_map(|row| row[k].map(|j| events[k][j].0 as f64))
                    .collect()
            })
            .collect();
        let n = clip_knots[0].len();
        // Pairing keeps every clip's strikes in order; two strikes of
        // one frame (both feet at once) would leave no time between knots.
        let increasing = clip_knots.iter().all(|t| t.windows(2).all(|p| p[1] > p[0]));
        if n < 2 || !increasing {
            return None;
        }
        let knots: Vec<f64> = (0..n)
            .map(|i| clip_knots.iter().zip(w).map(|(t, wk)| t[i] * wk).sum())
            .collect();
        // The stretch every weighted clip has frames for, each at the rate
        // of its first and last step beyond its first and last knot.
        let (mut start, mut end) = (f64::NEG_INFINITY, f64::INFINITY);
        for (k, t) in clip_knots.iter().enumerate() {
            if w[k] <= 0.0 {
                continue;
            }
            let head = (t[1] - t[0]) / (knots[1] - knots[0]);
            let tail = (t[n - 1] - t[n - 2]) / (knots[n - 1] - knots[n - 2]);
            start = start.max(knots[0] - t[0] / head);
            end = end.min(knots[n - 1] + (frames[k].saturating_sub(1) as f64 - t[n - 1]) / tail);
        }
        (start.is_finite() && end.is_finite() && end >= start).then_some(StepTimeline {
            knots,
            clip_knots,
            start,
            end,
        })
    }

    /// Frames of the blend at the inputs' mean step rate.
    pub(super) fn frames(&self) -> usize {
        (self.end - self.start).round() as usize + 1
    }

    /// Clip `k`'s time (frames, within `0..=last`) at each of `frames`
    /// blend frames spread evenly over the timeline.
    pub(super) fn times(&self, k: usize, frames: usize, last: usize) -> Vec<f64> {
        let step = if frames > 1 {
            (self.end - self.start) / (frames - 1) as f64
        } else {
            0.0
        };
        (0..frames)
            .map(|f| {
                let u = self.start + f as f64 * step;
                piecewise(&self.knots, &self.clip_knots[k], u).clamp(0.0, last as f64)
            })
            .collect()
    }

    /// How clip `k` (of `frames` blend frames) was warped.
    pub(super) fn alignment(&self, k: usize, times: &[f64]) -> ClipAlignment {
        let span = (self.end - self.start).max(f64::MIN_POSITIVE);
        let per_frame = span / times.len().saturating_sub(1).max(1) as f64;
        let rates = self
            .knots
            .windows(2)
            .zip(self.clip_knots[k].windows(2))
            .map(|(u, t)| per_frame * (t[1] - t[0]) / (u[1] - u[0]));
        let (rate_min, rate_max) = rates.fold((f64::INFINITY, 0.0_f64), |(lo, hi), r| {
            (lo.min(r), hi.max(r))
        });
        ClipAlignment::Steps {
            strikes: self.knots.len(),
            from_frame: times.first().copied().unwrap_or(0.0),
            to_frame: times.last().copied().unwrap_or(0.0),
            rate_min,
            rate_max,
        }
    }
}

/// Turns every clip of `sources` (continuous columns laid out as `layout`,
/// on the blend's timeline) after the first about the vertical onto the
/// first clip's mean heading, then moves its root horizontally so it
/// starts where the first clip's does; returns each clip's turn, degrees
/// (0 for the first, and where a heading is undefined).
pub(super) fn match_headings(layout: &Bvh, sources: &mut [Vec<Vec<f64>>]) -> Vec<f64> {
    let root = motion_root(layout);
    let frames = sources.first().and_then(|s| s.first()).map_or(0, Vec::len);
    let mut turns = vec![0.0; sources.len()];
    let Some((first, rest)) = sources.split_first_mut() else {
        return turns;
    };
    let lay = layout.channel_layout();
    let ground: Vec<usize> = root_position_channels(layout)
        .into_iter()
        .filter(|&c| lay[c].1.axis != Axis::Y)
        .collect();
    let h0 = mean_heading(layout, first, root, 0..frames);
    for (k, cols) in rest.iter_mut().enumerate() {
        if let (Some(h0), Some(hk)) = (h0, mean_heading(layout, cols, root, 0..frames)) {
            let turn = h0 - hk;
            // Headings a billionth of a radian apart (a clip with itself,
            // rounding) are one: the clip keeps its bits.
            if turn.abs() > 1e-9 {
                turn_root(layout, cols, root, turn);
                turns[k + 1] = crate::domain::motion::wrap_degrees(turn.to_degrees());
            }
        }
        for &c in &ground {
            let d =
                first[c].first().copied().unwrap_or(0.0) - cols[c].first().copied().unwrap_or(0.0);
            if d != 0.0 {
                cols[c].iter_mut().for_each(|v| *v += d);
            }
        }
    }
    turns
}
