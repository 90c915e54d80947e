//! The target's rest pose: its first frame, or a named pose built from it.

use nalgebra::{Rotation3, Vector3};

use crate::domain::bvh::Bvh;
use crate::domain::humanoid::{Bone, ResolvedMap};
use crate::domain::motion::fk::frame_pose;

use super::RotationSlot;
use super::frames::{SkeletonView, body_axes, bone_frames};

/// Which pose of the target its unmapped joints keep and its bone rolls
/// are read in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RestPose {
    /// The target's first frame as it is.
    #[default]
    FirstFrame,
    /// The first frame with the spine upright, the legs straight down and
    /// the arms straight out to the sides, level.
    T,
    /// As T with the arms 45 degrees down from level.
    A,
}

/// The direction (world, unit) `bone` points in `rest` given the body's
/// left, up and forward axes; `None` for bones the pose leaves as they are
/// (hips, feet, toes).
fn named_direction(
    rest: RestPose,
    bone: Bone,
    [left, up, _]: [Vector3<f64>; 3],
) -> Option<Vector3<f64>> {
    use Bone::*;
    let side = if bone.is_left() { left } else { -left };
    let arm = match rest {
        RestPose::A => (side - up).normalize(),
        _ => side,
    };
    match bone {
        Spine | Chest | Neck | Head => Some(up),
        LeftShoulder | RightShoulder => Some(side),
        LeftUpperArm | RightUpperArm | LeftLowerArm | RightLowerArm | LeftHand | RightHand => {
            Some(arm)
        }
        LeftUpperLeg | RightUpperLeg | LeftLowerLeg | RightLowerLeg => Some(-up),
        _ => None,
    }
}

/// Rewrites `row` (a frame row of `target`) into the named rest pose: each
/// mapped bone that the pose names, parents first, turns by the least
/// rotation that points it the named way. The first frame is left alone.
pub(super) fn pose_rest(
    target: &Bvh,
    map: &ResolvedMap,
    offsets: &[usize],
    rest: RestPose,
    row: &mut [f64],
) {
    if rest == RestPose::FirstFrame {
        return;
    }
    let view = SkeletonView::of(target);
    let mut clip = target.slice_frames(0, 1);
    for bone in Bone::ALL {
        clip.values.copy_from_slice(row);
        let Some(pose) = frame_pose(&clip, 0) else {
            return;
        };
        let axes = body_axes(map, &pose);
        let Some(want) = named_direction(rest, bone, axes) else {
            continue;
        };
        let rules = bone_frames(map, &view, &pose);
        let Some(rule) = rules.iter().find(|r| r.bone == bone) else {
            continue;
        };
        let Some(slot) = RotationSlot::of(target, offsets, rule.joint) else {
            continue;
        };
        let turn =
            Rotation3::rotation_between(&rule.unit_direction(&pose), &want).unwrap_or_else(|| {
                Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axes[2]),
                    std::f64::consts::PI,
                )
            });
        let parent = target.joints[rule.joint]
            .parent
            .map_or_else(nalgebra::Matrix3::identity, |p| pose.orientations[p]);
        let world = turn.into_inner() * pose.orientations[rule.joint];
        slot.write(row, &(parent.transpose() * world));
    }
}
