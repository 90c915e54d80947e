//! Making angle channels comparable: continuous Euler series within a clip
//! (no 360-degree wraps, no twin flips) and, across clips, one clip brought
//! onto the 360-degree branches and Euler twins of a pose it continues.
//!
//! A joint's Euler triple can flip mid-clip to its twin
//! `(a + 180, 180 - b, c + 180)` (the same rotation), so a plain unwrap still
//! shows ranges near 360 degrees; [`continuous_euler`] goes through
//! quaternions and picks, frame by frame, the triple nearest the previous
//! one.

use crate::domain::bvh::Bvh;

use super::angles::unwrap_degrees;
use super::rotation::{
    EulerOrder, euler_to_quat, euler_twin, joint_rotation_order, quat_to_euler, twin_is_nearer,
};
use super::rotation_channels;

/// For each joint with a full rotation triple: its order and the frame-row
/// columns of its three rotation channels (listed order).
pub fn rotation_triples(bvh: &Bvh) -> Vec<(usize, EulerOrder, [usize; 3])> {
    let offsets = bvh.channel_offsets();
    bvh.joints
        .iter()
        .enumerate()
        .filter_map(|(j, joint)| {
            joint_rotation_order(joint).map(|(order, pos)| (j, order, pos.map(|p| offsets[j] + p)))
        })
        .collect()
}

/// All channels as columns (`cols[c][frame]`) with every joint's rotation
/// triple made continuous: frame 0 keeps the file's triple, each later frame
/// takes the equivalent triple (360-degree shifts and the twin) nearest the
/// previous frame's, so no channel jumps. Rotation channels of joints without
/// a full triple are unwrapped; position columns are the file's values. Use
/// these columns to measure ranges and as signals.
// Frames index three columns at once; an iterator would hide that.
#[allow(clippy::needless_range_loop)]
pub fn continuous_euler(bvh: &Bvh) -> Vec<Vec<f64>> {
    let mut cols = bvh.columns();
    let triples = rotation_triples(bvh);
    let mut done = vec![false; cols.len()];
    for &(_, order, c) in &triples {
        let mut prev: Option<[f64; 3]> = None;
        for f in 0..bvh.frames {
            let raw = [cols[c[0]][f], cols[c[1]][f], cols[c[2]][f]];
            let t = match prev {
                None => raw,
                Some(p) => quat_to_euler(order, &euler_to_quat(order, raw), Some(p)),
            };
            for i in 0..3 {
                cols[c[i]][f] = t[i];
            }
            prev = Some(t);
        }
        for ci in c {
            done[ci] = true;
        }
    }
    for c in rotation_channels(bvh) {
        if !done[c] {
            unwrap_degrees(&mut cols[c]);
        }
    }
    cols
}

/// Brings a clip's columns (`clip[c][frame]`, continuous, laid out as
/// `layout`) onto the branches of `pose` (one value per channel, degrees for
/// rotations: e.g. the last frame of the clip this one continues): per
/// joint, every frame becomes its Euler twin when the first frame's twin is
/// nearer the pose's triple; then each rotation channel moves by the
/// multiple of 360 that puts its first frame within 180 of the pose.
/// Position channels are left alone.
pub fn align_to_pose(layout: &Bvh, pose: &[f64], clip: &mut [Vec<f64>]) {
    for (_, _, idx) in rotation_triples(layout) {
        let end = idx.map(|c| pose[c]);
        let start = idx.map(|c| clip[c][0]);
        if twin_is_nearer(start, end) {
            for f in 0..clip[idx[0]].len() {
                let t = euler_twin(idx.map(|c| clip[c][f]));
                for k in 0..3 {
                    clip[idx[k]][f] = t[k];
                }
            }
        }
    }
    for c in rotation_channels(layout) {
        let turns = ((pose[c] - clip[c][0]) / 360.0).round();
        clip[c].iter_mut().for_each(|v| *v += 360.0 * turns);
    }
}
