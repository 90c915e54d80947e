//! Making angle channels comparable: continuous Euler series within a clip
//! (no 360-degree wraps, no twin flips) and the same 360-degree branch and
//! Euler twin across clips.
//!
//! A joint's Euler triple can flip mid-clip to its twin
//! `(a + 180, 180 - b, c + 180)` (the same rotation), so a plain unwrap still
//! shows ranges near 360 degrees; [`continuous_euler`] goes through
//! quaternions and picks, frame by frame, the triple nearest the previous
//! one.

use crate::domain::bvh::Bvh;

use super::rotation::{EulerOrder, euler_to_quat, euler_twin, joint_rotation_order, quat_to_euler};
use super::{rotation_channels, unwrap_degrees};

/// Mean of a series (0 for an empty one).
pub fn mean(series: &[f64]) -> f64 {
    if series.is_empty() {
        0.0
    } else {
        series.iter().sum::<f64>() / series.len() as f64
    }
}

/// Shifts a whole series (degrees) by the multiple of 360 that brings its
/// mean within 180 of `reference_mean`.
pub fn align_branch(series: &mut [f64], reference_mean: f64) {
    let k = ((reference_mean - mean(series)) / 360.0).round();
    if k != 0.0 {
        for v in series.iter_mut() {
            *v += 360.0 * k;
        }
    }
}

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

/// Aligns clips of one skeleton (`layout`), given as columns
/// (`clips[k][c][frame]`, continuous within each clip as from
/// [`continuous_euler`] or `unwrapped_columns`), to the first clip: per
/// joint, a clip whose mean triple is nearer the reference's as its twin
/// is converted to the twin triple on every frame; then each rotation
/// channel is shifted by the multiple of 360 that puts its mean within 180
/// of the reference channel's mean. Position channels are left alone.
pub fn align_clips(layout: &Bvh, clips: &mut [Vec<Vec<f64>>]) {
    let Some((reference, rest)) = clips.split_first_mut() else {
        return;
    };
    let means: Vec<f64> = reference.iter().map(|c| mean(c)).collect();
    for clip in rest.iter_mut() {
        align_to_means(layout, &means, clip);
    }
}

/// Aligns one clip's columns (continuous, laid out as `layout`) to
/// per-channel reference means (degrees for rotation channels, e.g. a
/// fitted model's mean pose): the twin choice per joint and the 360-degree
/// branch per rotation channel, as [`align_clips`] does. Channels without a
/// reference mean are left alone.
#[allow(clippy::needless_range_loop)]
pub fn align_to_means(layout: &Bvh, means: &[f64], clip: &mut [Vec<f64>]) {
    for (_, _, c) in rotation_triples(layout) {
        if c.iter().any(|&ci| ci >= clip.len() || ci >= means.len()) {
            continue;
        }
        let target = c.map(|ci| means[ci]);
        let own = c.map(|ci| mean(&clip[ci]));
        // The twin of the mean triple is the mean of the twin series.
        if branch_distance(euler_twin(own), target) < branch_distance(own, target) {
            let frames = c.iter().map(|&ci| clip[ci].len()).min().unwrap_or(0);
            for f in 0..frames {
                let t = euler_twin([clip[c[0]][f], clip[c[1]][f], clip[c[2]][f]]);
                for i in 0..3 {
                    clip[c[i]][f] = t[i];
                }
            }
        }
    }
    for c in rotation_channels(layout) {
        if let (Some(col), Some(&m)) = (clip.get_mut(c), means.get(c)) {
            align_branch(col, m);
        }
    }
}

/// Summed squared distance (degrees) from `t`, each angle moved to its
/// 360-degree branch nearest `target`, to `target`.
fn branch_distance(t: [f64; 3], target: [f64; 3]) -> f64 {
    (0..3)
        .map(|i| {
            let d = t[i] - target[i];
            (d - 360.0 * (d / 360.0).round()).powi(2)
        })
        .sum()
}
