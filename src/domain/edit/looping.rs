//! Loop a one-cycle clip (paper 4.3.1): the last `m` and first `n` frames
//! are corrected from the `i` frames before and the `j` frames after them,
//! on one time line on which frame 0 follows the last frame. The corrected
//! cycle repeats `cycles` times; the root's horizontal position advances by
//! the cycle's net displacement each time, so a walk keeps walking.

use crate::domain::bvh::{Axis, Bvh};
use crate::domain::motion::{
    clip_from_columns, continuous_euler, moving_rotation_channels, root_position_channels,
};

use super::seam::{Calm, SeamWindow, repair, resolve, score};
use super::{DEFAULT_MAX_FRAMES, EditError, INERTIALIZATION_FRAMES, SeamMethod, SeamScores};

/// Correction lengths (frames) `auto` tries after `m`, in order, when no
/// method leaves a calm seam with the shorter one (`n` grows alike).
pub const AUTO_WIDER: [usize; 3] = [4, 6, 8];

/// Settings of [`loop_clip`]. Counts are frames.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopOptions {
    pub method: SeamMethod,
    /// Correction frames at the end (m) and at the start (n). Default 3, 3.
    pub m: usize,
    pub n: usize,
    /// Input points before the end correction (i) and after the start
    /// correction (j). Default 2, 2.
    pub i: usize,
    pub j: usize,
    /// How many times the corrected cycle is written out. Default 1.
    pub cycles: usize,
    /// Spline ends clamped to the slope of the outer input points instead of
    /// natural. Default off (the paper's natural spline).
    pub clamped_spline: bool,
    /// Frames on each side of the seam over which the inertialization offset
    /// decays; 0 means m before and n after. Default [`INERTIALIZATION_FRAMES`].
    pub inertialization_frames: usize,
    /// Largest output, frames.
    pub max_frames: usize,
    /// The evaluated stretch holds up to this many frames on each side of
    /// the seam (one cycle each side when the cycle is shorter).
    pub max_eval_frames: usize,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            method: SeamMethod::Auto,
            m: 3,
            n: 3,
            i: 2,
            j: 2,
            cycles: 1,
            clamped_spline: false,
            inertialization_frames: INERTIALIZATION_FRAMES,
            max_frames: DEFAULT_MAX_FRAMES,
            max_eval_frames: 600,
        }
    }
}

/// What [`loop_clip`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopReport {
    /// The method applied (never `Auto`).
    pub method: SeamMethod,
    /// Correction frames used at the end and at the start (`auto` may have
    /// widened them, see [`AUTO_WIDER`]).
    pub m: usize,
    pub n: usize,
    /// Every method's scores on two cycles across the seam.
    pub scores: SeamScores,
    /// Frames of one cycle.
    pub cycle_frames: usize,
    pub cycles: usize,
    /// Net root displacement per cycle (x, y, z), file length unit; y is
    /// kept 0 (the up axis repeats).
    pub displacement: [f64; 3],
    /// Output frames that begin a new cycle (each follows a seam).
    pub seam_frames: Vec<usize>,
}

/// The corrected frames of one cycle for one method.
struct Patched<'a> {
    cols: &'a [Vec<f64>],
    /// Per channel: the corrected first `n` frames, then the last `m`.
    head: Vec<Vec<f64>>,
    tail: Vec<Vec<f64>>,
    /// Per channel, what is added to a value per completed cycle.
    shift: &'a [f64],
}

impl Patched<'_> {
    fn at(&self, c: usize, k: usize) -> f64 {
        let len = self.cols[c].len();
        let (q, f) = (k / len, k % len);
        let n = self.head[c].len();
        let tail_start = len - self.tail[c].len();
        let v = if f < n {
            self.head[c][f]
        } else if f >= tail_start {
            self.tail[c][f - tail_start]
        } else {
            self.cols[c][f]
        };
        v + q as f64 * self.shift[c]
    }

    /// Frames `start..start + count` of the endless loop, as columns.
    fn stretch(&self, start: usize, count: usize) -> Vec<Vec<f64>> {
        (0..self.cols.len())
            .map(|c| (start..start + count).map(|k| self.at(c, k)).collect())
            .collect()
    }
}

fn patch<'a>(
    cols: &'a [Vec<f64>],
    shift: &'a [f64],
    o: &LoopOptions,
    method: SeamMethod,
) -> Result<Patched<'a>, EditError> {
    let len = cols.first().map_or(0, Vec::len);
    let (rb, ra) = window(o, 0).max_reach();
    let (eb, ea) = window(o, 0).max_extent();
    let w = window(o, rb);
    let (mut head, mut tail) = (Vec::new(), Vec::new());
    for (c, col) in cols.iter().enumerate() {
        let mut t: Vec<f64> = col[len - rb..].to_vec();
        t.extend(col[..ra].iter().map(|v| v + shift[c]));
        repair(&mut t, &w, method)?;
        tail.push(t[rb - eb..rb].to_vec());
        head.push(t[rb..rb + ea].iter().map(|v| v - shift[c]).collect());
    }
    Ok(Patched {
        cols,
        head,
        tail,
        shift,
    })
}

fn window(o: &LoopOptions, seam: usize) -> SeamWindow {
    SeamWindow {
        seam,
        m: o.m,
        n: o.n,
        i: o.i,
        j: o.j,
        clamped: o.clamped_spline,
        inert: o.inertialization_frames,
    }
}

/// The options with the inertialization window cut to half the cycle, so
/// the two decays never overlap.
fn fitted(o: &LoopOptions, len: usize) -> LoopOptions {
    LoopOptions {
        inertialization_frames: o.inertialization_frames.min(len / 2),
        ..o.clone()
    }
}

/// Loops a one-cycle clip; returns the looped clip (`cycles` cycles) and the
/// report. The clip needs at least `m + i + n + j` frames.
pub fn loop_clip(cycle: &Bvh, o: &LoopOptions) -> Result<(Bvh, LoopReport), EditError> {
    window(o, 0).validate()?;
    let len = cycle.frames;
    let needed = (o.m + o.i + o.n + o.j).max(4);
    if len < needed {
        return Err(EditError::TooShort {
            frames: len,
            needed,
        });
    }
    if o.cycles == 0 {
        return Err(EditError::InvalidOption {
            field: "cycles",
            reason: "must be at least 1".into(),
        });
    }
    let out_frames = len.saturating_mul(o.cycles);
    if out_frames > o.max_frames {
        return Err(EditError::TooManyFrames {
            frames: out_frames,
            limit: o.max_frames,
        });
    }
    let cols = continuous_euler(cycle);
    let layout = cycle.channel_layout();
    let root = root_position_channels(cycle);
    let mut displacement = [0.0; 3];
    let shift: Vec<f64> = (0..cols.len())
        .map(|c| {
            let (first, last) = (cols[c][0], cols[c][len - 1]);
            let ch = layout[c].1;
            if ch.is_rotation() {
                // Put frame 0 on the branch of the last frame.
                360.0 * ((last - first) / 360.0).round()
            } else if root.contains(&c) && ch.axis != Axis::Y {
                // Mean step times the cycle length: the step from the last
                // frame to the next cycle's first is a typical one.
                let d = (last - first) * len as f64 / (len - 1) as f64;
                displacement[ch.axis.index()] = d;
                d
            } else {
                0.0
            }
        })
        .collect();
    let moving = moving_rotation_channels(cycle, &cols, 0..len, 0.1);
    let calm = Calm {
        channels: &moving,
        root: &root,
    };
    let scores_for = |o: &LoopOptions| -> Result<SeamScores, EditError> {
        let (rb, ra) = window(o, 0).max_reach();
        let reach = len.min(o.max_eval_frames).max(rb).max(ra);
        let eval_window = window(o, reach);
        let run = |method| -> Result<_, EditError> {
            let p = patch(&cols, &shift, o, method)?;
            score(
                cycle,
                &p.stretch(len - reach, 2 * reach),
                &eval_window,
                &calm,
            )
        };
        Ok(SeamScores {
            none: run(SeamMethod::None)?,
            lagrange: run(SeamMethod::Lagrange)?,
            spline: run(SeamMethod::Spline)?,
            inertialization: run(SeamMethod::Inertialization)?,
        })
    };

    // `auto` widens the correction until some method leaves a calm seam;
    // an explicit method gets exactly the m and n asked for.
    let mut lengths = vec![o.m];
    if o.method == SeamMethod::Auto {
        lengths.extend(AUTO_WIDER.iter().copied().filter(|&m| m > o.m));
    }
    let mut chosen: Option<(LoopOptions, SeamScores)> = None;
    for m in lengths {
        let om = LoopOptions {
            m,
            n: o.n + (m - o.m),
            ..o.clone()
        };
        if om.m + om.i + om.n + om.j > len {
            break;
        }
        let om = fitted(&om, len);
        let scores = scores_for(&om)?;
        let done = o.method != SeamMethod::Auto || scores.any_calm();
        let better = chosen
            .as_ref()
            .is_none_or(|c| scores.best_calm() > c.1.best_calm());
        if done || better {
            chosen = Some((om, scores));
        }
        if done {
            break;
        }
    }
    let Some((o, scores)) = chosen else {
        return Err(EditError::TooShort {
            frames: len,
            needed,
        });
    };
    let method = resolve(o.method, &scores);
    let patched = patch(&cols, &shift, &o, method)?;
    let out = clip_from_columns(cycle, patched.stretch(0, out_frames));
    let report = LoopReport {
        method,
        m: o.m,
        n: o.n,
        scores,
        cycle_frames: len,
        cycles: o.cycles,
        displacement,
        seam_frames: (1..o.cycles).map(|k| k * len).collect(),
    };
    Ok((out, report))
}
