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
//! - Open clips: optionally dynamic time warping of each clip onto the
//!   first's timeline within a band of [`DTW_BAND`] of the frames.
//!
//! Phases are fractions of a cycle; times are in frames.

use crate::domain::bvh::{Bvh, ChannelKind};
use crate::domain::contact::{ContactOptions, FeetSpec, ground_report};
use crate::domain::cycle::SEAM_RATIO_LIMIT_DEFAULT;
use crate::domain::cycle::seam::seam_ratio;
use crate::domain::motion::{motion_root, resample_cycle_linear};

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
    /// Phase alignment when every clip is one cycle, none otherwise.
    #[default]
    Auto,
    /// Phase alignment (every clip must be one cycle).
    Phase,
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

/// The clip's columns started `fraction` of a cycle later (same frames).
pub(super) fn shift_cycle(layout: &Bvh, cols: &[Vec<f64>], fraction: f64) -> Vec<Vec<f64>> {
    let kinds = layout.channel_layout();
    cols.iter()
        .zip(&kinds)
        .map(|(x, (_, ch))| {
            if x.is_empty() {
                return Vec::new();
            }
            let drift = cycle_drift(x, ch.kind == ChannelKind::Position);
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
