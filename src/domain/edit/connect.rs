//! Connect clip 1 then clip 2 (paper 4.3.1). Clip 2 is first brought onto
//! clip 1's angle branches (360-degree shifts, and the twin Euler triple
//! where that is nearer), its root moved (and optionally turned) to carry on
//! where clip 1 ends; then the number of correction frames m is chosen by
//! the largest mean correlation between clip 1's last m frames and clip 2's
//! first m frames (the paper's rule) among the m whose repair leaves a calm
//! seam (beyond the paper: two poses far apart need a longer bridge), and
//! the seam is repaired like a loop seam with n = m.

use nalgebra::{UnitQuaternion, Vector3};

use crate::domain::bvh::{Axis, Bvh};
use crate::domain::contact::FeetSpec;
use crate::domain::motion::rotation::{euler_to_quat, joint_rotation_order, quat_to_euler};
use crate::domain::motion::{
    align_to_pose, clip_from_columns, continuous_euler, motion_root, moving_rotation_channels,
    root_position_channels,
};

use super::floor::{FloorReport, inputs_floor, lift_onto_floor};
use super::seam::{
    Calm, SeamWindow, calm_rank, calm_share, median_steps, repair, repair_columns,
    repair_within_sides, resolve, root_calm, score_all,
};
use super::{DEFAULT_MAX_FRAMES, EditError, INERTIALIZATION_FRAMES, SeamMethod, SeamScores};

/// Settings of [`connect`]. Counts are frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ConnectOptions {
    pub method: SeamMethod,
    /// Input points before (clip 1) and after (clip 2) the correction.
    /// Default 2, 2.
    pub i: usize,
    pub j: usize,
    /// Range searched for the correction frame count m. Default 3 to 30
    /// (a second at 30 fps: far-apart poses need a long bridge).
    pub min_m: usize,
    pub max_m: usize,
    /// Turn clip 2 about the vertical so its heading continues clip 1's.
    /// Default off.
    pub match_heading: bool,
    /// Spline ends clamped to the slope of the outer input points.
    pub clamped_spline: bool,
    /// Frames on each side of the seam over which the inertialization offset
    /// decays; 0 means m. Default [`INERTIALIZATION_FRAMES`].
    pub inertialization_frames: usize,
    /// Largest output, frames.
    pub max_frames: usize,
    /// The evaluated stretch holds up to this many frames of each clip.
    pub max_eval_frames: usize,
    /// Keep both clips on one floor (the feet found by these names): clip 2
    /// keeps its own height (no height offset), the root's height over the
    /// seam stays within the two sides' values and
    /// is lifted where the seam's feet would go deeper under the clips'
    /// common floor than the clips' own feet go. Default off.
    pub keep_floor: Option<FeetSpec>,
}

impl Default for ConnectOptions {
    fn default() -> Self {
        ConnectOptions {
            method: SeamMethod::Auto,
            i: 2,
            j: 2,
            min_m: 3,
            max_m: 30,
            match_heading: false,
            clamped_spline: false,
            inertialization_frames: INERTIALIZATION_FRAMES,
            max_frames: DEFAULT_MAX_FRAMES,
            max_eval_frames: 600,
            keep_floor: None,
        }
    }
}

/// What [`connect`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct ConnectReport {
    /// The method applied (never `Auto`).
    pub method: SeamMethod,
    /// Correction frames on each side of the seam.
    pub m: usize,
    /// First frame of clip 2 in the output.
    pub seam_frame: usize,
    /// Every method's scores around the seam.
    pub scores: SeamScores,
    /// Mean correlation for each m tried, `(m, Col_ave(m))`.
    pub correlation: Vec<(usize, f64)>,
    /// What was added to clip 2's root position (x, y, z), length unit; the
    /// height part decays to zero over two seconds of clip 2.
    pub root_offset: [f64; 3],
    /// Turn applied to clip 2 about the vertical, degrees.
    pub heading_turn_deg: f64,
    /// How the seam was kept on the clips' floor, when asked and both clips
    /// have legs.
    pub floor: Option<FloorReport>,
}

fn skeleton_difference(a: &Bvh, b: &Bvh) -> String {
    if a.joints.len() != b.joints.len() {
        return format!("{} joints against {}", a.joints.len(), b.joints.len());
    }
    for (x, y) in a.joints.iter().zip(&b.joints) {
        if x.name != y.name {
            return format!("joint `{}` against `{}`", x.name, y.name);
        }
        if x.parent != y.parent || x.channels != y.channels {
            return format!("joint `{}` has other parents or channels", x.name);
        }
    }
    "the skeletons differ".into()
}

/// Checks that every clip has the first one's skeleton and frame time.
pub(crate) fn check_same_skeleton(clips: &[&Bvh]) -> Result<(), EditError> {
    let first = clips[0];
    for (index, clip) in clips.iter().enumerate().skip(1) {
        if !first.same_skeleton(clip) {
            return Err(EditError::DifferentSkeletons {
                index,
                detail: skeleton_difference(first, clip),
            });
        }
    }
    Ok(())
}

/// Turns clip 2's motion root about the vertical by `turn` (radians) around
/// its first position.
pub(super) fn turn_root(layout: &Bvh, cols2: &mut [Vec<f64>], root: usize, turn: f64) {
    let offsets = layout.channel_offsets();
    let joint = &layout.joints[root];
    let ry = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), turn);
    if let Some((order, pos)) = joint_rotation_order(joint) {
        let idx = pos.map(|p| offsets[root] + p);
        let mut prev: Option<[f64; 3]> = None;
        for f in 0..cols2[idx[0]].len() {
            let t = idx.map(|c| cols2[c][f]);
            let q = ry * euler_to_quat(order, t);
            let back = quat_to_euler(order, &q, Some(prev.unwrap_or(t)));
            for k in 0..3 {
                cols2[idx[k]][f] = back[k];
            }
            prev = Some(back);
        }
    }
    let find = |axis: Axis| {
        joint
            .channels
            .iter()
            .position(|c| c.is_position() && c.axis == axis)
            .map(|p| offsets[root] + p)
    };
    if let (Some(cx), Some(cz)) = (find(Axis::X), find(Axis::Z)) {
        let (x0, z0) = (cols2[cx][0], cols2[cz][0]);
        for f in 0..cols2[cx].len() {
            let v = ry * Vector3::new(cols2[cx][f] - x0, 0.0, cols2[cz][f] - z0);
            cols2[cx][f] = x0 + v.x;
            cols2[cz][f] = z0 + v.z;
        }
    }
}

/// The motion root's rotation at one frame of `cols`.
fn root_quat(
    layout: &Bvh,
    cols: &[Vec<f64>],
    root: usize,
    f: usize,
) -> Option<UnitQuaternion<f64>> {
    let (order, pos) = joint_rotation_order(&layout.joints[root])?;
    let off = layout.channel_offsets()[root];
    Some(euler_to_quat(order, pos.map(|p| cols[off + p][f])))
}

/// Circular mean over `frames` of the root's twist about the vertical,
/// radians; `None` without a rotation order or when the mean is undefined.
pub(super) fn mean_heading(
    layout: &Bvh,
    cols: &[Vec<f64>],
    root: usize,
    frames: std::ops::Range<usize>,
) -> Option<f64> {
    let (mut sx, mut sy) = (0.0, 0.0);
    for f in frames {
        let q = root_quat(layout, cols, root, f)?;
        let yaw = 2.0 * q.j.atan2(q.w);
        sx += yaw.cos();
        sy += yaw.sin();
    }
    (sx.hypot(sy) > 1e-9).then(|| sy.atan2(sx))
}

fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    (saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
}

/// Connects `first` then `second` (same skeleton; the output keeps the first
/// clip's frame time).
pub fn connect(
    first: &Bvh,
    second: &Bvh,
    o: &ConnectOptions,
) -> Result<(Bvh, ConnectReport), EditError> {
    check_same_skeleton(&[first, second])?;
    if o.min_m == 0 || o.min_m > o.max_m {
        return Err(EditError::InvalidOption {
            field: "max_m",
            reason: format!("need 1 <= min_m <= max_m, got {} and {}", o.min_m, o.max_m),
        });
    }
    SeamWindow {
        seam: 0,
        m: o.min_m,
        n: o.min_m,
        i: o.i,
        j: o.j,
        clamped: o.clamped_spline,
        inert: o.inertialization_frames,
    }
    .validate()?;
    let (l1, l2) = (first.frames, second.frames);
    for (len, extra) in [(l1, o.i), (l2, o.j)] {
        let needed = (o.min_m + extra).max(2);
        if len < needed {
            return Err(EditError::TooShort {
                frames: len,
                needed,
            });
        }
    }
    let total = l1 + l2;
    if total > o.max_frames {
        return Err(EditError::TooManyFrames {
            frames: total,
            limit: o.max_frames,
        });
    }
    let cols1 = continuous_euler(first);
    let mut cols2 = continuous_euler(second);
    let last_pose: Vec<f64> = cols1.iter().map(|c| c[l1 - 1]).collect();
    align_to_pose(first, &last_pose, &mut cols2);

    let root = motion_root(first);
    let mut heading_turn_deg = 0.0;
    if o.match_heading {
        // Mean heading over up to a second on each side, so the hips' own
        // yaw swing within a stride does not count as a turn.
        let span = ((1.0 / first.frame_time).round() as usize).max(1);
        let h1 = mean_heading(first, &cols1, root, l1.saturating_sub(span)..l1);
        let h2 = mean_heading(first, &cols2, root, 0..l2.min(span));
        if let (Some(h1), Some(h2)) = (h1, h2) {
            let turn = h1 - h2;
            turn_root(first, &mut cols2, root, turn);
            heading_turn_deg = crate::domain::motion::wrap_degrees(turn.to_degrees());
        }
    }
    let offsets = first.channel_offsets();
    let mut root_offset = [0.0; 3];
    // The height offset decays back to clip 2's own height over up to two
    // seconds, so a standing clip after a walk neither jumps nor floats.
    let settle = (((2.0 / first.frame_time).round() as usize).max(1)).min(l2);
    for (p, ch) in first.joints[root].channels.iter().enumerate() {
        if !ch.is_position() {
            continue;
        }
        let c = offsets[root] + p;
        let end_step = if l1 >= 2 {
            cols1[c][l1 - 1] - cols1[c][l1 - 2]
        } else {
            0.0
        };
        let start_step = if l2 >= 2 {
            cols2[c][1] - cols2[c][0]
        } else {
            0.0
        };
        let target = cols1[c][l1 - 1] + 0.5 * (end_step + start_step);
        // Both clips stand on one floor: clip 2 keeps its own height and the
        // seam bridges the two.
        let d = if ch.axis == Axis::Y && o.keep_floor.is_some() {
            0.0
        } else {
            target - cols2[c][0]
        };
        if ch.axis == Axis::Y {
            for (f, v) in cols2[c].iter_mut().enumerate().take(settle) {
                let u = f as f64 / settle as f64;
                *v += d * (2.0 * u * u * u - 3.0 * u * u + 1.0);
            }
        } else {
            cols2[c].iter_mut().for_each(|v| *v += d);
        }
        root_offset[ch.axis.index()] = d;
    }

    // Correction frame count: the largest mean correlation among the m that
    // leave a calm seam (with the requested method, or any for `auto`).
    let mut out: Vec<Vec<f64>> = cols1
        .into_iter()
        .zip(cols2)
        .map(|(mut a, b)| {
            a.extend(b);
            a
        })
        .collect();
    // Moving channels of the joined clip: a channel that only one clip moves
    // still counts when its move is large against the joined range.
    let channels = moving_rotation_channels(first, &out, 0..l1 + l2, 0.1);
    let root_pos = root_position_channels(first);
    let calm = Calm {
        channels: &channels,
        root: &root_pos,
    };
    let inert = o.inertialization_frames.min(l1).min(l2);
    let w = |seam, m| SeamWindow {
        seam,
        m,
        n: m,
        i: o.i,
        j: o.j,
        clamped: o.clamped_spline,
        inert,
    };
    let methods: &[SeamMethod] = match o.method {
        SeamMethod::Auto => &[
            SeamMethod::Lagrange,
            SeamMethod::Spline,
            SeamMethod::Inertialization,
        ],
        m => std::slice::from_ref(match m {
            SeamMethod::None => &SeamMethod::None,
            SeamMethod::Lagrange => &SeamMethod::Lagrange,
            SeamMethod::Spline => &SeamMethod::Spline,
            _ => &SeamMethod::Inertialization,
        }),
    };
    let top = o.max_m.min(l1 - o.i.min(l1)).min(l2 - o.j.min(l2));
    let mut correlation = Vec::new();
    // (m, correlation, calm share)
    let mut best: Option<(usize, f64, f64)> = None;
    for m in o.min_m..=top {
        let (rb, ra) = w(0, m).max_reach();
        if l1 < rb || l2 < ra {
            break;
        }
        let vals: Vec<f64> = channels
            .iter()
            .filter_map(|&c| pearson(&out[c][l1 - m..l1], &out[c][l1..l1 + m]))
            .collect();
        let corr = if vals.is_empty() {
            0.0
        } else {
            vals.iter().sum::<f64>() / vals.len() as f64
        };
        correlation.push((m, corr));
        // Judge calm exactly as the final scores will: on the scored
        // stretch, repaired, with its own median steps.
        let before = l1.min(o.max_eval_frames.max(rb));
        let after = l2.min(o.max_eval_frames.max(ra));
        let mut rank = f64::NEG_INFINITY;
        for &method in methods {
            let mut local: Vec<Vec<f64>> = vec![Vec::new(); out.len()];
            for &c in channels.iter().chain(&root_pos) {
                let mut y = out[c][l1 - before..l1 + after].to_vec();
                repair(&mut y, &w(before, m), method)?;
                local[c] = y;
            }
            let med = median_steps(&local, None);
            let share = calm_share(&local, before, &channels, &med);
            rank = rank.max(calm_rank(share, root_calm(&local, before, &root_pos, &med)));
        }
        let share = rank;
        let better = match best {
            None => true,
            Some((_, bc, bs)) => share > bs || (share == bs && corr > bc),
        };
        if better {
            best = Some((m, corr, share));
        }
    }
    let Some((m, _, _)) = best else {
        return Err(EditError::TooShort {
            frames: l1.min(l2),
            needed: o.min_m + o.i.max(o.j),
        });
    };

    // Score every method on a stretch around the seam.
    let (rb, ra) = w(0, m).max_reach();
    let before = l1.min(o.max_eval_frames.max(rb));
    let after = l2.min(o.max_eval_frames.max(ra));
    let local: Vec<Vec<f64>> = out
        .iter()
        .map(|a| a[l1 - before..l1 + after].to_vec())
        .collect();
    let scores = score_all(first, &local, &w(before, m), &calm)?;
    let method = resolve(o.method, &scores);
    let floor = match &o.keep_floor {
        Some(spec) => keep_seam_on_floor(first, second, &mut out, &w(l1, m), method, spec)?,
        None => {
            repair_columns(&mut out, &w(l1, m), method)?;
            None
        }
    };
    let report = ConnectReport {
        method,
        m,
        seam_frame: l1,
        scores,
        correlation,
        root_offset,
        heading_turn_deg,
        floor,
    };
    Ok((clip_from_columns(first, out), report))
}

/// Repairs the joined columns with the root's height kept within the two
/// sides' values, then lifts the root where the seam's feet go under the
/// clips' common floor.
fn keep_seam_on_floor(
    first: &Bvh,
    second: &Bvh,
    out: &mut [Vec<f64>],
    w: &SeamWindow,
    method: SeamMethod,
    spec: &FeetSpec,
) -> Result<Option<FloorReport>, EditError> {
    let layout = first.channel_layout();
    let height = root_position_channels(first)
        .into_iter()
        .find(|&c| layout[c].1.axis == Axis::Y);
    for (c, col) in out.iter_mut().enumerate() {
        if Some(c) == height {
            repair_within_sides(col, w, method)?;
        } else {
            repair(col, w, method)?;
        }
    }
    let Some((floors, deepest)) = inputs_floor(&[first, second], spec) else {
        return Ok(None);
    };
    let (b, a) = w.extent(method);
    let frames = w.seam - b..w.seam + a;
    Ok(lift_onto_floor(first, out, frames, &floors, deepest, spec))
}
