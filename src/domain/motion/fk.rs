//! Forward kinematics: world positions of every joint and End Site.
//!
//! Convention: a joint's local translation is its position channels' values
//! when it has position channels (they replace `OFFSET`, which is how the
//! Bandai Namco data, with 6 channels on every joint whose position values
//! equal the offsets, and CMU roots read; an axis without a channel takes the
//! offset's component), otherwise its `OFFSET`. Its local rotation is the
//! product of its rotation channels in listed order (see
//! [`super::rotation`]). World: `P_j = P_parent + W_parent * T_j` and
//! `W_j = W_parent * R_j`, with the root's parent the identity at the
//! origin; an End Site sits at `P_j + W_j * end_offset`. Lengths are the
//! file's unit.

use nalgebra::{Matrix3, Vector3};

use crate::domain::bvh::{Axis, Bvh, ChannelKind, Joint};

/// World pose of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// World position of each joint (file length unit).
    pub positions: Vec<[f64; 3]>,
    /// World position of each joint's End Site, if it has one.
    pub end_sites: Vec<Option<[f64; 3]>>,
    /// World orientation of each joint (rotation matrix, child to world).
    pub orientations: Vec<Matrix3<f64>>,
}

fn axis_matrix(axis: Axis, degrees: f64) -> Matrix3<f64> {
    let (s, c) = degrees.to_radians().sin_cos();
    match axis {
        Axis::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        Axis::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Axis::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// A joint's translation from its parent in one frame (file length unit):
/// its `OFFSET` with each position channel's value in place of that axis's
/// component. `values` are the joint's own channel values of the frame, in
/// `joint.channels` order.
pub fn local_translation(joint: &Joint, values: &[f64]) -> [f64; 3] {
    let mut t = joint.offset;
    for (ch, &v) in joint.channels.iter().zip(values) {
        if ch.kind == ChannelKind::Position {
            t[ch.axis.index()] = v;
        }
    }
    t
}

/// The world pose of frame `frame`; `None` when the frame does not exist.
pub fn frame_pose(bvh: &Bvh, frame: usize) -> Option<Pose> {
    if frame >= bvh.frames {
        return None;
    }
    let row = bvh.frame(frame);
    let offsets = bvh.channel_offsets();
    let n = bvh.joints.len();
    let mut positions = Vec::with_capacity(n);
    let mut orientations: Vec<Matrix3<f64>> = Vec::with_capacity(n);
    let mut end_sites = Vec::with_capacity(n);
    for (j, joint) in bvh.joints.iter().enumerate() {
        let values = &row[offsets[j]..offsets[j] + joint.channels.len()];
        let mut r = Matrix3::identity();
        for (ch, &v) in joint.channels.iter().zip(values) {
            if ch.kind == ChannelKind::Rotation {
                r *= axis_matrix(ch.axis, v);
            }
        }
        let t = Vector3::from(local_translation(joint, values));
        // Parents precede children (a `Bvh` invariant); guard anyway.
        let (p, w) = match joint.parent.filter(|&p| p < j) {
            Some(p) => (
                Vector3::from(positions[p]) + orientations[p] * t,
                orientations[p] * r,
            ),
            None => (t, r),
        };
        positions.push([p.x, p.y, p.z]);
        orientations.push(w);
        end_sites.push(joint.end_site.map(|e| {
            let q = p + w * Vector3::from(e);
            [q.x, q.y, q.z]
        }));
    }
    Some(Pose {
        positions,
        end_sites,
        orientations,
    })
}

/// World positions per frame, per joint (`result[frame][joint]`).
pub fn world_positions(bvh: &Bvh) -> Vec<Vec<[f64; 3]>> {
    (0..bvh.frames)
        .filter_map(|f| frame_pose(bvh, f).map(|p| p.positions))
        .collect()
}

/// End Site positions per frame, per joint (`None` for joints without one).
pub fn end_site_positions(bvh: &Bvh) -> Vec<Vec<Option<[f64; 3]>>> {
    (0..bvh.frames)
        .filter_map(|f| frame_pose(bvh, f).map(|p| p.end_sites))
        .collect()
}
