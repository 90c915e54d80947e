//! The seam repair shared by loop and connect: one continuous series per
//! channel with the seam at a known frame, corrected by the chosen method,
//! and the scores of every method on it.

use crate::domain::bvh::Bvh;
use crate::domain::edit::interpolate::{Interpolation, SplineEnds, interpolate};
use crate::domain::evaluate::{evaluate_columns, seam_score_columns};

use super::EditError;
use super::inertialize::inertialize;

/// How a seam is repaired.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SeamMethod {
    /// Left as it is (a plain cut).
    None,
    /// The correction frames replaced by the Lagrange polynomial through
    /// the input points (the paper's choice for loops).
    Lagrange,
    /// The correction frames replaced by a cubic spline through the input
    /// points (the paper's choice for connects).
    Spline,
    /// A decaying offset on each side that matches value and velocity at
    /// the seam (beyond the paper).
    Inertialization,
    /// Every method scored, one picked by [`choose_method`].
    #[default]
    Auto,
}

impl SeamMethod {
    /// Lower-case name as the API spells it.
    pub fn name(self) -> &'static str {
        match self {
            SeamMethod::None => "none",
            SeamMethod::Lagrange => "lagrange",
            SeamMethod::Spline => "spline",
            SeamMethod::Inertialization => "inertialization",
            SeamMethod::Auto => "auto",
        }
    }
}

/// The scores of one method on one seam.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodScore {
    /// Mean periodicity C over the moving rotation channels of the
    /// evaluated stretch (None when no channel has two amplitudes).
    pub c: Option<f64>,
    /// Mean smoothness D over the corrected frames plus a margin, degrees
    /// per frame squared.
    pub d: f64,
    /// Largest velocity jump across the seam, degrees per frame.
    pub max_velocity_jump: f64,
    /// Mean joint rotation angle between the frames either side, degrees.
    pub pose_distance: f64,
    /// Share of the moving rotation channels whose step across the seam is
    /// calm: at most [`CALM_FACTOR`] times the channel's median step plus
    /// [`CALM_SLACK_DEG`].
    pub calm: f64,
    /// Whether every root position channel steps across the seam by at most
    /// [`CALM_FACTOR`] times its median step (no teleport).
    pub root_calm: bool,
}

/// A seam step is calm when at most this many times the channel's median
/// frame-to-frame step ...
pub const CALM_FACTOR: f64 = 2.5;
/// ... plus this many degrees.
pub const CALM_SLACK_DEG: f64 = 0.5;
/// A seam is calm when at least this share of the moving rotation channels
/// step calmly across it.
pub const CALM_SHARE: f64 = 0.9;

/// Every method's scores on one seam.
#[derive(Debug, Clone, PartialEq)]
pub struct SeamScores {
    pub none: MethodScore,
    pub lagrange: MethodScore,
    pub spline: MethodScore,
    pub inertialization: MethodScore,
}

impl SeamScores {
    /// The scores of a concrete method (`Auto` has none of its own).
    pub fn get(&self, method: SeamMethod) -> Option<&MethodScore> {
        match method {
            SeamMethod::None => Some(&self.none),
            SeamMethod::Lagrange => Some(&self.lagrange),
            SeamMethod::Spline => Some(&self.spline),
            SeamMethod::Inertialization => Some(&self.inertialization),
            SeamMethod::Auto => None,
        }
    }
}

/// The `auto` rule, in two steps. (1) Keep the methods whose seam is calm
/// (`calm >= CALM_SHARE`); if none is, keep the calmest. (2) Among those,
/// take the smallest sum of C and D each divided by the best C and best D
/// of the kept methods (best on both scores 2; twice as rough as the
/// smoothest pays 1 extra); C enters only when every kept method has one.
/// Ties go to the earlier of Lagrange, spline, inertialization.
/// RESULTS.md gives the measurements behind the rule.
pub fn choose_method(scores: &SeamScores) -> SeamMethod {
    let all = [
        (SeamMethod::Lagrange, &scores.lagrange),
        (SeamMethod::Spline, &scores.spline),
        (SeamMethod::Inertialization, &scores.inertialization),
    ];
    let calmest = all
        .iter()
        .map(|c| c.1.calm)
        .fold(f64::NEG_INFINITY, f64::max);
    let floor = if calmest >= CALM_SHARE {
        CALM_SHARE
    } else {
        calmest
    };
    let kept: Vec<_> = all.iter().filter(|c| c.1.calm >= floor).collect();
    let best_d = kept.iter().map(|c| c.1.d).fold(f64::INFINITY, f64::min);
    let cs: Option<Vec<f64>> = kept.iter().map(|c| c.1.c).collect();
    let best_c = cs
        .as_ref()
        .map(|v| v.iter().cloned().fold(f64::INFINITY, f64::min));
    let ratio = |x: f64, best: f64| {
        if best > 0.0 {
            x / best
        } else if x > 0.0 {
            2.0
        } else {
            1.0
        }
    };
    let mut best = (SeamMethod::Lagrange, f64::INFINITY);
    for (method, s) in kept {
        let mut cost = ratio(s.d, best_d);
        if let (Some(c), Some(bc)) = (s.c, best_c) {
            cost += ratio(c, bc);
        }
        if cost < best.1 {
            best = (*method, cost);
        }
    }
    best.0
}

/// Orders seams by calm: every calm seam (share at least [`CALM_SHARE`] and
/// the root calm) ranks the same, above the rest, which rank by share; a
/// root that jumps ranks below any root that does not.
pub(crate) fn calm_rank(share: f64, root_calm: bool) -> f64 {
    match (share >= CALM_SHARE, root_calm) {
        (true, true) => CALM_SHARE,
        (false, true) => share,
        (_, false) => share - 1.0,
    }
}

impl SeamScores {
    /// Whether any repairing method leaves a calm seam.
    pub fn any_calm(&self) -> bool {
        self.best_calm() >= CALM_SHARE
    }

    /// The best [`calm_rank`] of the repairing methods.
    pub fn best_calm(&self) -> f64 {
        [&self.lagrange, &self.spline, &self.inertialization]
            .iter()
            .map(|s| calm_rank(s.calm, s.root_calm))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Whether every channel in `root` steps into `seam` by at most
/// [`CALM_FACTOR`] times its median step.
pub(crate) fn root_calm(cols: &[Vec<f64>], seam: usize, root: &[usize], medians: &[f64]) -> bool {
    root.iter()
        .all(|&c| (cols[c][seam] - cols[c][seam - 1]).abs() <= CALM_FACTOR * medians[c] + 1e-9)
}

/// Median absolute frame-to-frame step of each column, skipping the step
/// into frame `skip` (a seam), in the column's units per frame.
pub(crate) fn median_steps(cols: &[Vec<f64>], skip: Option<usize>) -> Vec<f64> {
    cols.iter()
        .map(|col| {
            let mut steps: Vec<f64> = (1..col.len())
                .filter(|&f| Some(f) != skip)
                .map(|f| (col[f] - col[f - 1]).abs())
                .collect();
            if steps.is_empty() {
                return 0.0;
            }
            let mid = steps.len() / 2;
            *steps.select_nth_unstable_by(mid, f64::total_cmp).1
        })
        .collect()
}

/// Share of `channels` whose step into `seam` is calm given their median
/// steps; 1 when there is no channel.
pub(crate) fn calm_share(
    cols: &[Vec<f64>],
    seam: usize,
    channels: &[usize],
    medians: &[f64],
) -> f64 {
    if channels.is_empty() {
        return 1.0;
    }
    let calm = channels
        .iter()
        .filter(|&&c| {
            (cols[c][seam] - cols[c][seam - 1]).abs() <= CALM_FACTOR * medians[c] + CALM_SLACK_DEG
        })
        .count();
    calm as f64 / channels.len() as f64
}

/// What [`score`] needs to judge calm: the moving rotation channels and the
/// root position channels (median steps are taken over the scored stretch
/// itself).
pub(crate) struct Calm<'a> {
    pub channels: &'a [usize],
    pub root: &'a [usize],
}

/// Where the seam is and how far the repair reaches, in frames of the
/// series it is applied to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SeamWindow {
    /// First frame after the seam.
    pub seam: usize,
    /// Correction frames before and after the seam.
    pub m: usize,
    pub n: usize,
    /// Input points before and after the correction frames.
    pub i: usize,
    pub j: usize,
    /// Spline end slopes from the outer input points instead of natural ends.
    pub clamped: bool,
    /// Frames on each side over which the inertialization offset decays;
    /// 0 means `m` before and `n` after.
    pub inert: usize,
}

impl SeamWindow {
    /// Frames before and after the seam that `method` may change.
    pub fn extent(&self, method: SeamMethod) -> (usize, usize) {
        match method {
            SeamMethod::Inertialization if self.inert > 0 => (self.inert, self.inert),
            _ => (self.m, self.n),
        }
    }

    /// Frames before and after the seam that `method` reads.
    pub fn reach(&self, method: SeamMethod) -> (usize, usize) {
        match method {
            SeamMethod::Inertialization => {
                let (b, a) = self.extent(method);
                (b.max(2), a.max(2))
            }
            _ => (self.m + self.i, self.n + self.j),
        }
    }

    /// The largest [`Self::reach`] over the methods.
    pub fn max_reach(&self) -> (usize, usize) {
        let (a, b) = (
            self.reach(SeamMethod::Lagrange),
            self.reach(SeamMethod::Inertialization),
        );
        (a.0.max(b.0), a.1.max(b.1))
    }

    /// The largest [`Self::extent`] over the methods: the frames D scores.
    pub fn max_extent(&self) -> (usize, usize) {
        let (a, b) = (
            self.extent(SeamMethod::Lagrange),
            self.extent(SeamMethod::Inertialization),
        );
        (a.0.max(b.0), a.1.max(b.1))
    }

    /// Checks the counts, for error messages at the boundary.
    pub fn validate(&self) -> Result<(), EditError> {
        let bad = |field, reason: &str| {
            Err(EditError::InvalidOption {
                field,
                reason: reason.to_string(),
            })
        };
        if self.m + self.n == 0 {
            return bad("m", "m and n cannot both be 0");
        }
        if self.i == 0 || self.j == 0 {
            return bad("i", "i and j must be at least 1");
        }
        if self.clamped && (self.i < 2 || self.j < 2) {
            return bad("i", "a clamped spline needs i and j of at least 2");
        }
        Ok(())
    }
}

/// Repairs one series in place; `y` must hold [`SeamWindow::reach`] frames
/// before the seam and from it on.
pub(crate) fn repair(y: &mut [f64], w: &SeamWindow, method: SeamMethod) -> Result<(), EditError> {
    repair_with(y, w, method, false)
}

/// [`repair`], kept within the two sides' values: Lagrange and spline
/// bridge the correction frames with a monotone cubic through the same
/// input points, and inertialization's curve is clamped to the range of
/// the frames it reads. For the root's height, so no seam takes the feet
/// through the floor both clips stand on.
pub(crate) fn repair_within_sides(
    y: &mut [f64],
    w: &SeamWindow,
    method: SeamMethod,
) -> Result<(), EditError> {
    repair_with(y, w, method, true)
}

fn repair_with(
    y: &mut [f64],
    w: &SeamWindow,
    method: SeamMethod,
    within_sides: bool,
) -> Result<(), EditError> {
    if matches!(method, SeamMethod::None | SeamMethod::Auto) {
        return Ok(());
    }
    let s = w.seam;
    let (before, after) = w.reach(method);
    if y[s - before..s + after].iter().all(|&v| v == y[s]) {
        return Ok(()); // a constant channel has no seam
    }
    let (lo, hi) = (s - w.m - w.i, s + w.n + w.j);
    let interp = match method {
        SeamMethod::None | SeamMethod::Auto => return Ok(()),
        SeamMethod::Inertialization => {
            let (b, a) = w.extent(method);
            let (lo, hi) = y[s - before..s + after]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |r, &v| {
                    (r.0.min(v), r.1.max(v))
                });
            inertialize(y, s, b, a);
            if within_sides {
                y[s - b..s + a]
                    .iter_mut()
                    .for_each(|v| *v = v.clamp(lo, hi));
            }
            return Ok(());
        }
        _ if within_sides => Interpolation::Monotone,
        SeamMethod::Lagrange => Interpolation::Lagrange,
        SeamMethod::Spline if w.clamped => Interpolation::Spline(SplineEnds::Clamped {
            start_slope: y[lo + 1] - y[lo],
            end_slope: y[hi - 1] - y[hi - 2],
        }),
        SeamMethod::Spline => Interpolation::Spline(SplineEnds::Natural),
    };
    // Frame numbers relative to the seam keep the polynomial well scaled.
    let rel = |f: usize| f as f64 - s as f64;
    let inputs: Vec<usize> = (lo..s - w.m).chain(s + w.n..hi).collect();
    let xs: Vec<f64> = inputs.iter().map(|&f| rel(f)).collect();
    let ys: Vec<f64> = inputs.iter().map(|&f| y[f]).collect();
    let targets: Vec<f64> = (s - w.m..s + w.n).map(rel).collect();
    let fitted = interpolate(interp, &xs, &ys, &targets)?;
    y[s - w.m..s + w.n].copy_from_slice(&fitted);
    Ok(())
}

/// Repairs every column in place.
pub(crate) fn repair_columns(
    cols: &mut [Vec<f64>],
    w: &SeamWindow,
    method: SeamMethod,
) -> Result<(), EditError> {
    for col in cols.iter_mut() {
        repair(col, w, method)?;
    }
    Ok(())
}

/// Margin around the corrected frames for D, frames.
pub(crate) const D_MARGIN: usize = 2;

/// Scores repaired columns: C over all of `cols`, D over the frames any
/// method may change ([`SeamWindow::max_extent`]) plus [`D_MARGIN`], and
/// the seam numbers.
pub(crate) fn score(
    layout: &Bvh,
    cols: &[Vec<f64>],
    w: &SeamWindow,
    calm: &Calm,
) -> Result<MethodScore, EditError> {
    let len = cols.first().map_or(0, Vec::len);
    let eval = evaluate_columns(
        layout,
        cols,
        0..len,
        w.seam - w.max_extent().0..w.seam + w.max_extent().1,
        D_MARGIN,
        0.1,
    )?;
    let seam = seam_score_columns(layout, cols, w.seam);
    let medians = median_steps(cols, None);
    Ok(MethodScore {
        c: eval.c,
        d: eval.d,
        max_velocity_jump: seam.as_ref().map_or(0.0, |s| s.max_velocity_jump),
        pose_distance: seam.as_ref().map_or(0.0, |s| s.pose_distance_mean),
        calm: calm_share(cols, w.seam, calm.channels, &medians),
        root_calm: root_calm(cols, w.seam, calm.root, &medians),
    })
}

/// Repairs copies of `cols` with every method and scores each.
pub(crate) fn score_all(
    layout: &Bvh,
    cols: &[Vec<f64>],
    w: &SeamWindow,
    calm: &Calm,
) -> Result<SeamScores, EditError> {
    let run = |method| -> Result<MethodScore, EditError> {
        let mut c = cols.to_vec();
        repair_columns(&mut c, w, method)?;
        score(layout, &c, w, calm)
    };
    Ok(SeamScores {
        none: run(SeamMethod::None)?,
        lagrange: run(SeamMethod::Lagrange)?,
        spline: run(SeamMethod::Spline)?,
        inertialization: run(SeamMethod::Inertialization)?,
    })
}

/// The concrete method for a request: `Auto` resolved by [`choose_method`].
pub(crate) fn resolve(method: SeamMethod, scores: &SeamScores) -> SeamMethod {
    match method {
        SeamMethod::Auto => choose_method(scores),
        m => m,
    }
}
