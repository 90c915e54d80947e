//! World-aligned bone frames: for each mapped bone, an orthonormal frame
//! whose first axis runs along the bone and whose second is a body axis
//! (forward, or up for the feet and hips) made perpendicular to it. Two
//! skeletons whose bones have the same frames hold the same pose, whatever
//! their joints' local axes (bone rolls) and rest rotations.

use nalgebra::{Matrix3, Vector3};

use crate::domain::humanoid::{Bone, ResolvedMap};
use crate::domain::motion::fk::Pose;

/// Shorter than this (length units) a bone has no direction.
const TINY: f64 = 1e-9;

/// Where a bone points.
#[derive(Debug, Clone, Copy)]
enum Tip {
    /// At the joint of the next mapped bone outward (world positions).
    Joint(usize),
    /// From the right upper leg to the left one (the hips' lateral axis).
    Lateral { left: usize, right: usize },
    /// A fixed direction in the joint's own frame (end bones: the End Site,
    /// a child joint, or the parent bone's direction at rest).
    Local(Vector3<f64>),
}

/// One mapped bone's frame rule on one skeleton.
#[derive(Debug, Clone)]
pub(super) struct BoneFrame {
    pub bone: Bone,
    pub joint: usize,
    tip: Tip,
    /// The body axis the frame's second axis leans to, in the joint's own
    /// frame (fixed at rest, so it turns with the joint).
    reference: Vector3<f64>,
}

/// The body's axes in a rest pose: left (right hip to left hip, level), up
/// (+Y) and forward (left x up).
pub(super) fn body_axes(map: &ResolvedMap, rest: &Pose) -> [Vector3<f64>; 3] {
    let at = |b: Bone| map.index(b).map(|j| Vector3::from(rest.positions[j]));
    let up = Vector3::y();
    let lateral = match (at(Bone::LeftUpperLeg), at(Bone::RightUpperLeg)) {
        (Some(l), Some(r)) => l - r,
        _ => Vector3::x(),
    };
    let level = Vector3::new(lateral.x, 0.0, lateral.z);
    let left = if level.norm() > TINY {
        level.normalize()
    } else {
        Vector3::x()
    };
    [left, up, left.cross(&up)]
}

fn tip_of(
    map: &ResolvedMap,
    bone: Bone,
    joint: usize,
    skeleton: &SkeletonView,
    rest: &Pose,
) -> Tip {
    let here = Vector3::from(rest.positions[joint]);
    if bone == Bone::Hips
        && let (Some(left), Some(right)) = (
            map.index(Bone::LeftUpperLeg),
            map.index(Bone::RightUpperLeg),
        )
    {
        return Tip::Lateral { left, right };
    }
    if let Some(child) = bone.child().and_then(|c| map.index(c))
        && (Vector3::from(rest.positions[child]) - here).norm() > TINY
    {
        return Tip::Joint(child);
    }
    let to_local = rest.orientations[joint].transpose();
    if let Some(end) = skeleton.end_site[joint]
        .map(Vector3::from)
        .filter(|e| e.norm() > TINY)
    {
        return Tip::Local(end);
    }
    if let Some(child) = skeleton.children[joint]
        .iter()
        .map(|&c| Vector3::from(rest.positions[c]) - here)
        .find(|v| v.norm() > TINY)
    {
        return Tip::Local(to_local * child);
    }
    match skeleton.parent[joint] {
        Some(p) if (here - Vector3::from(rest.positions[p])).norm() > TINY => {
            Tip::Local(to_local * (here - Vector3::from(rest.positions[p])))
        }
        _ => Tip::Local(to_local * Vector3::y()),
    }
}

/// What the frame rules need of a skeleton's hierarchy.
pub(super) struct SkeletonView {
    pub parent: Vec<Option<usize>>,
    pub children: Vec<Vec<usize>>,
    pub end_site: Vec<Option<[f64; 3]>>,
}

impl SkeletonView {
    pub fn of(bvh: &crate::domain::bvh::Bvh) -> SkeletonView {
        let n = bvh.joints.len();
        let mut children = vec![Vec::new(); n];
        for (i, j) in bvh.joints.iter().enumerate() {
            if let Some(p) = j.parent.filter(|&p| p < n) {
                children[p].push(i);
            }
        }
        SkeletonView {
            parent: bvh.joints.iter().map(|j| j.parent).collect(),
            children,
            end_site: bvh.joints.iter().map(|j| j.end_site).collect(),
        }
    }
}

/// The frame rules of every mapped bone of `map`, fixed in the rest pose
/// `rest`.
pub(super) fn bone_frames(
    map: &ResolvedMap,
    skeleton: &SkeletonView,
    rest: &Pose,
) -> Vec<BoneFrame> {
    let [left, up, forward] = body_axes(map, rest);
    Bone::ALL
        .into_iter()
        .filter_map(|bone| {
            let joint = map.index(bone)?;
            let tip = tip_of(map, bone, joint, skeleton, rest);
            let rule = BoneFrame {
                bone,
                joint,
                tip,
                reference: Vector3::zeros(),
            };
            let along = rule.direction(rest).normalize();
            let preferred = match bone {
                Bone::Hips
                | Bone::LeftFoot
                | Bone::RightFoot
                | Bone::LeftToes
                | Bone::RightToes => [up, forward, left],
                _ => [forward, up, left],
            };
            // The first body axis well away from the bone (a bone along its
            // reference has no roll).
            let reference = preferred
                .into_iter()
                .find(|r| r.dot(&along).abs() < 0.9)
                .unwrap_or(forward);
            Some(BoneFrame {
                reference: rest.orientations[joint].transpose() * reference,
                ..rule
            })
        })
        .collect()
}

impl BoneFrame {
    /// The bone's direction in `pose` (not normalised; world axes).
    fn direction(&self, pose: &Pose) -> Vector3<f64> {
        let at = |j: usize| Vector3::from(pose.positions[j]);
        match self.tip {
            Tip::Joint(child) => at(child) - at(self.joint),
            Tip::Lateral { left, right } => at(left) - at(right),
            Tip::Local(v) => pose.orientations[self.joint] * v,
        }
    }

    /// The bone's direction (unit, world axes) in `pose`.
    pub fn unit_direction(&self, pose: &Pose) -> Vector3<f64> {
        self.direction(pose).normalize()
    }

    /// The bone's world frame in `pose`: columns along the bone, toward the
    /// reference, and their cross product.
    pub fn frame(&self, pose: &Pose) -> Matrix3<f64> {
        frame_of(
            self.direction(pose),
            pose.orientations[self.joint] * self.reference,
        )
    }
}

/// The orthonormal frame with first axis along `along` and second toward
/// `toward` (any perpendicular when they are parallel).
fn frame_of(along: Vector3<f64>, toward: Vector3<f64>) -> Matrix3<f64> {
    let x = along.try_normalize(TINY).unwrap_or_else(Vector3::y);
    let mut y = toward - x * x.dot(&toward);
    if y.norm() < 1e-6 {
        let other = if x.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::z()
        };
        y = other - x * x.dot(&other);
    }
    let y = y.normalize();
    Matrix3::from_columns(&[x, y, x.cross(&y)])
}
