//! The Mixamo-like skeleton: the CMU-like skeleton's sibling with
//! `mixamorig:` names, centimetres, Y up, facing +Z, its one frame a T
//! pose. Unlike the Bandai rig (each bone along its joint's local X) and
//! the CMU-like one (joint frames aligned with the world at rest), every
//! joint's local +Y runs along its bone, as Mixamo rigs have it, so its
//! rest rotations are far from zero and its bone rolls differ from both.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::domain::bvh::{Bvh, Channel, Joint};
use crate::domain::motion::rotation::{EulerOrder, quat_to_euler};

/// The prefix of every joint name (`mixamorig:Hips`).
pub const MIXAMO_PREFIX: &str = "mixamorig:";

/// Height (cm) of the hips joint in the T pose.
pub const MIXAMO_HIPS_HEIGHT: f64 = 101.0;

/// One joint: name without the prefix, parent index, offset from the
/// parent in world axes of the T pose (cm), End Site offset (world axes).
type MixamoJoint = (&'static str, Option<usize>, [f64; 3], Option<[f64; 3]>);

#[rustfmt::skip]
const JOINTS: [MixamoJoint; 26] = [
    ("Hips", None, [0.0, MIXAMO_HIPS_HEIGHT, 0.0], None),
    ("Spine", Some(0), [0.0, 9.0, 0.5], None),
    ("Spine1", Some(1), [0.0, 11.0, 0.0], None),
    ("Spine2", Some(2), [0.0, 12.0, -0.5], None),
    ("Neck", Some(3), [0.0, 15.0, 0.0], None),
    ("Head", Some(4), [0.0, 9.0, 1.0], Some([0.0, 18.0, 0.0])),
    ("LeftShoulder", Some(3), [6.0, 10.0, 0.0], None),
    ("LeftArm", Some(6), [12.0, 0.0, 0.0], None),
    ("LeftForeArm", Some(7), [27.0, 0.0, 0.0], None),
    ("LeftHand", Some(8), [26.0, 0.0, 0.0], Some([18.0, 0.0, 0.0])),
    ("LeftHandIndex1", Some(9), [9.0, 0.0, 1.5], Some([4.0, 0.0, 0.0])),
    ("RightShoulder", Some(3), [-6.0, 10.0, 0.0], None),
    ("RightArm", Some(11), [-12.0, 0.0, 0.0], None),
    ("RightForeArm", Some(12), [-27.0, 0.0, 0.0], None),
    ("RightHand", Some(13), [-26.0, 0.0, 0.0], Some([-18.0, 0.0, 0.0])),
    ("RightHandIndex1", Some(14), [-9.0, 0.0, 1.5], Some([-4.0, 0.0, 0.0])),
    ("LeftUpLeg", Some(0), [9.0, -7.0, 0.0], None),
    ("LeftLeg", Some(16), [0.0, -44.0, 0.5], None),
    ("LeftFoot", Some(17), [0.0, -43.0, -0.5], None),
    ("LeftToeBase", Some(18), [0.0, -7.0, 13.0], None),
    ("LeftToe_End", Some(19), [0.0, 0.0, 7.0], Some([0.0, 0.0, 1.0])),
    ("RightUpLeg", Some(0), [-9.0, -7.0, 0.0], None),
    ("RightLeg", Some(21), [0.0, -44.0, 0.5], None),
    ("RightFoot", Some(22), [0.0, -43.0, -0.5], None),
    ("RightToeBase", Some(23), [0.0, -7.0, 13.0], None),
    ("RightToe_End", Some(24), [0.0, 0.0, 7.0], Some([0.0, 0.0, 1.0])),
];

/// The world orientation of joint `j` in the T pose: local +Y along the
/// bone to its first child (or End Site), with the hips and the spine
/// turned a little about their bones so no roll is zero.
fn rest_orientation(j: usize) -> Rotation3<f64> {
    let along = JOINTS
        .iter()
        .find(|c| c.1 == Some(j))
        .map(|c| c.2)
        .or(JOINTS[j].3)
        .map_or_else(Vector3::y, Vector3::from);
    let to_bone = Rotation3::rotation_between(&Vector3::y(), &along)
        // Straight down: turn about Z (the rotation is not unique).
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
    // A roll about the bone, different per joint, so a retargeter that
    // ignores rolls is caught.
    let roll = Rotation3::from_axis_angle(&Vector3::y_axis(), (12.0 * (j % 5) as f64).to_radians());
    to_bone * roll
}

/// The Mixamo-like skeleton in its T rest pose: one frame, 1/30 s.
/// Channels: the hips `Xposition Yposition Zposition Zrotation Xrotation
/// Yrotation`, every other joint `Zrotation Xrotation Yrotation`. Lengths
/// in centimetres; the toe ends touch y = 0.
pub fn mixamo_like() -> Bvh {
    let world: Vec<Rotation3<f64>> = (0..JOINTS.len()).map(rest_orientation).collect();
    let inverse_parent = |p: Option<usize>| -> Matrix3<f64> {
        p.map_or_else(Matrix3::identity, |p| world[p].inverse().into_inner())
    };
    let mut joints = Vec::with_capacity(JOINTS.len());
    let mut values = Vec::new();
    for (j, &(name, parent, offset, end)) in JOINTS.iter().enumerate() {
        let to_local = inverse_parent(parent);
        let local_offset = to_local * Vector3::from(offset);
        let own = world[j].inverse().into_inner();
        let mut channels = Vec::with_capacity(6);
        if parent.is_none() {
            channels.extend_from_slice(&[
                Channel::X_POSITION,
                Channel::Y_POSITION,
                Channel::Z_POSITION,
            ]);
            values.extend_from_slice(&offset);
        }
        channels.extend_from_slice(&[
            Channel::Z_ROTATION,
            Channel::X_ROTATION,
            Channel::Y_ROTATION,
        ]);
        let local = Rotation3::from_matrix_unchecked(to_local * world[j].into_inner());
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&local);
        values.extend_from_slice(&quat_to_euler(EulerOrder::Zxy, &q, None));
        joints.push(Joint {
            name: format!("{MIXAMO_PREFIX}{name}"),
            parent,
            offset: if parent.is_none() {
                [0.0; 3]
            } else {
                [local_offset.x, local_offset.y, local_offset.z]
            },
            channels,
            end_site: end.map(|e| {
                let v = own * Vector3::from(e);
                [v.x, v.y, v.z]
            }),
        });
    }
    Bvh {
        joints,
        frame_time: 1.0 / 30.0,
        frames: 1,
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::motion::fk::frame_pose;

    #[test]
    fn the_rest_frame_is_a_t_pose_with_the_joints_where_the_table_puts_them() {
        let clip = mixamo_like();
        let pose = frame_pose(&clip, 0).unwrap();
        let mut expected = vec![Vector3::zeros(); JOINTS.len()];
        for (j, joint) in JOINTS.iter().enumerate() {
            let parent = joint.1.map_or_else(Vector3::zeros, |p| expected[p]);
            expected[j] = parent + Vector3::from(joint.2);
            let got = Vector3::from(pose.positions[j]);
            assert!((got - expected[j]).norm() < 1e-9, "{}: {got:?}", joint.0);
        }
        // Arms level and straight out: a T pose.
        let hand = Vector3::from(pose.positions[9]);
        let arm = Vector3::from(pose.positions[7]);
        assert!((hand.y - arm.y).abs() < 1e-9 && hand.x > arm.x + 50.0);
        let toe_end = pose.end_sites[20].unwrap();
        assert!(toe_end[1].abs() < 1e-9, "{toe_end:?}");
    }

    #[test]
    fn every_bone_runs_along_its_joints_local_y_and_no_joint_is_at_zero_rotation() {
        let clip = mixamo_like();
        // Depth-first file order, as a parsed clip has it.
        let text = crate::domain::bvh::write(&clip);
        let parsed = crate::domain::bvh::parse(&text, &Default::default()).unwrap();
        assert_eq!(parsed.joints.len(), clip.joints.len());
        for (a, b) in parsed.joints.iter().zip(&clip.joints) {
            assert_eq!((&a.name, a.parent), (&b.name, b.parent));
        }
        let pose = frame_pose(&clip, 0).unwrap();
        for (j, joint) in clip.joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                let along = pose.orientations[p].transpose()
                    * (Vector3::from(pose.positions[j]) - Vector3::from(pose.positions[p]));
                let first_child = clip.joints.iter().position(|c| c.parent == Some(p));
                if first_child == Some(j) {
                    assert!(
                        along.x.abs() < 1e-9 && along.z.abs() < 1e-9,
                        "{}",
                        joint.name
                    );
                }
            }
            let row = clip.frame(0);
            let first = clip.channel_offsets()[j] + joint.channels.len() - 3;
            let turned = row[first..first + 3].iter().any(|v| v.abs() > 1.0);
            assert!(turned || j == 0, "{} rests at zero", joint.name);
        }
    }
}
