//! Typed views of a clip's channels: which frame-row columns are rotations,
//! which carry the body's translation, readable labels, and the motion table
//! as unwrapped columns.

use std::ops::Range;

use crate::domain::bvh::{Bvh, Channel};

use super::angles::{STILL_RANGE_DEG, range, unwrap_degrees, wrap_degrees};

/// Frame-row indices of every rotation channel, in file order.
pub fn rotation_channels(bvh: &Bvh) -> Vec<usize> {
    channels_where(bvh, Channel::is_rotation)
}

/// Frame-row indices of every position channel, in file order.
pub fn position_channels(bvh: &Bvh) -> Vec<usize> {
    channels_where(bvh, Channel::is_position)
}

fn channels_where(bvh: &Bvh, keep: impl Fn(Channel) -> bool) -> Vec<usize> {
    bvh.channel_layout()
        .iter()
        .enumerate()
        .filter(|(_, (_, c))| keep(*c))
        .map(|(i, _)| i)
        .collect()
}

/// Frame-row indices of the moving rotation channels of columns laid out
/// as `bvh`'s: range over `frames` above [`STILL_RANGE_DEG`] and at least
/// `epsilon` times the largest rotation-channel range (degrees). Empty when
/// nothing moves.
pub fn moving_rotation_channels(
    bvh: &Bvh,
    cols: &[Vec<f64>],
    frames: Range<usize>,
    epsilon: f64,
) -> Vec<usize> {
    let ranges: Vec<(usize, f64)> = rotation_channels(bvh)
        .into_iter()
        .map(|c| (c, range(&cols[c][frames.clone()])))
        .collect();
    let r_max = ranges.iter().map(|r| r.1).fold(0.0, f64::max);
    if r_max <= STILL_RANGE_DEG {
        return Vec::new();
    }
    ranges
        .into_iter()
        .filter(|&(_, r)| r > STILL_RANGE_DEG && r / r_max >= epsilon)
        .map(|(c, _)| c)
        .collect()
}

/// Whether frame-row column `channel` is a rotation channel.
pub fn is_rotation_channel(bvh: &Bvh, channel: usize) -> bool {
    bvh.channel_layout()
        .get(channel)
        .is_some_and(|(_, c)| c.is_rotation())
}

/// The joint that carries the body's translation and heading.
///
/// Starts at the root and, while the joint is a static placeholder (every
/// channel constant over the clip, or no channels) with exactly one child
/// joint, moves to that child. In the Bandai Namco data the root
/// `joint_Root` is all zeros and `Hips` moves, so this gives `Hips`; in CMU
/// files it gives the root.
pub fn motion_root(bvh: &Bvh) -> usize {
    let offsets = bvh.channel_offsets();
    let mut j = 0;
    loop {
        let Some(joint) = bvh.joints.get(j) else {
            return 0;
        };
        let first = offsets[j];
        let constant = (first..first + joint.channels.len()).all(|c| {
            let v0 = if bvh.frames > 0 { bvh.value(0, c) } else { 0.0 };
            (0..bvh.frames).all(|f| bvh.value(f, c) == v0)
        });
        let mut children = bvh
            .joints
            .iter()
            .enumerate()
            .filter(|(_, k)| k.parent == Some(j));
        let only_child = match (children.next(), children.next()) {
            (Some((c, _)), None) => Some(c),
            _ => None,
        };
        match only_child {
            Some(c) if constant => j = c,
            _ => return j,
        }
    }
}

/// Frame-row indices of the position channels of the [`motion_root`]
/// (the body's translation: `Hips` in the Bandai data), in file order.
pub fn root_position_channels(bvh: &Bvh) -> Vec<usize> {
    joint_channels(bvh, motion_root(bvh), false)
}

/// Frame-row indices of the rotation channels of the [`motion_root`].
pub fn root_rotation_channels(bvh: &Bvh) -> Vec<usize> {
    joint_channels(bvh, motion_root(bvh), true)
}

fn joint_channels(bvh: &Bvh, joint: usize, rotation: bool) -> Vec<usize> {
    let Some(j) = bvh.joints.get(joint) else {
        return Vec::new();
    };
    let first = bvh.channel_offsets()[joint];
    j.channels
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_rotation() == rotation)
        .map(|(i, _)| first + i)
        .collect()
}

/// A readable label of frame-row column `index`, e.g.
/// `"LowerArm_R.Xrotation"`; `"channel N"` when out of range.
pub fn channel_label(bvh: &Bvh, index: usize) -> String {
    match bvh.channel_layout().get(index) {
        Some(&(j, c)) => format!("{}.{}", bvh.joints[j].name, c.name()),
        None => format!("channel {index}"),
    }
}

/// The frame-row index of the channel named by joint and channel, if any.
pub fn find_channel(bvh: &Bvh, joint: &str, channel: Channel) -> Option<usize> {
    let j = bvh.joint_index(joint)?;
    let pos = bvh.joints[j].channels.iter().position(|&c| c == channel)?;
    Some(bvh.channel_offsets()[j] + pos)
}

/// All channels as columns (`cols[c][frame]`), rotation channels unwrapped
/// along time (degrees; no step over 180 between frames). Position columns
/// are the file's values. Euler twin flips stay: see
/// [`continuous_euler`](super::continuous_euler) for columns without them.
pub fn unwrapped_columns(bvh: &Bvh) -> Vec<Vec<f64>> {
    let mut cols = bvh.columns();
    for c in rotation_channels(bvh) {
        unwrap_degrees(&mut cols[c]);
    }
    cols
}

/// Puts the rotation columns (as laid out by `bvh_layout`) back into the
/// file convention (-180, 180] degrees; position columns are left alone.
/// Columns beyond the layout's channel count are ignored.
pub fn rewrap_columns(bvh_layout: &Bvh, cols: &mut [Vec<f64>]) {
    for c in rotation_channels(bvh_layout) {
        if let Some(col) = cols.get_mut(c) {
            for v in col.iter_mut() {
                *v = wrap_degrees(*v);
            }
        }
    }
}

/// A clip with `layout`'s skeleton and frame time and the given columns,
/// rotation channels rewrapped into (-180, 180].
pub fn clip_from_columns(layout: &Bvh, mut cols: Vec<Vec<f64>>) -> Bvh {
    rewrap_columns(layout, &mut cols);
    layout.with_columns(&cols)
}
