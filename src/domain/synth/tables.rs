//! Skeletons and per-joint motion tables of the synthetic walker.
//!
//! The Bandai-like skeleton copies the joint names, hierarchy and (rounded)
//! offsets of the Bandai Namco clips; its neutral angles and amplitudes are
//! read off the real walks' ranges, including legs whose channels sit near
//! +-180 (so they cross the wrap like the real data). The CMU-like skeleton
//! is a T-pose, Y up, facing +Z, with CMU joint names.

/// Which half of the body a joint belongs to: right joints run half a
/// stride period behind the left ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Side {
    Center,
    Left,
    Right,
}

/// Body part, for the run and wave variations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Part {
    Root,
    Placeholder,
    Trunk,
    Arm,
    Leg,
    Knee,
}

/// One rotation channel: neutral angle (degrees) plus harmonics of the
/// stride frequency as (harmonic number, amplitude degrees, phase degrees).
#[derive(Debug, Clone, Copy)]
pub(super) struct Chan {
    pub base: f64,
    pub waves: &'static [(u8, f64, f64)],
}

/// One joint of a synthetic skeleton and its walking motion (rotation
/// channels in the skeleton's listed order).
#[derive(Debug, Clone, Copy)]
pub(super) struct SynthJoint {
    pub name: &'static str,
    pub parent: Option<usize>,
    pub offset: [f64; 3],
    pub end_site: Option<[f64; 3]>,
    pub side: Side,
    pub part: Part,
    pub rot: [Chan; 3],
}

const fn c(base: f64, waves: &'static [(u8, f64, f64)]) -> Chan {
    Chan { base, waves }
}

const STILL: Chan = c(0.0, &[]);

#[allow(clippy::too_many_arguments)]
const fn j(
    name: &'static str,
    parent: Option<usize>,
    offset: [f64; 3],
    end_site: Option<[f64; 3]>,
    side: Side,
    part: Part,
    rot: [Chan; 3],
) -> SynthJoint {
    SynthJoint {
        name,
        parent,
        offset,
        end_site,
        side,
        part,
        rot,
    }
}

use Part::{Arm, Knee, Leg, Placeholder, Root, Trunk};
use Side::{Center, Left, Right};

const E0: Option<[f64; 3]> = Some([0.0, 0.0, 0.0]);

/// Bandai-like: 22 joints, channels `Xposition Yposition Zposition
/// Zrotation Xrotation Yrotation` on every joint (rotation triple Z, X, Y).
/// Index 1 (`Hips`) is the moving root; `joint_Root` stays at zero.
#[rustfmt::skip]
pub(super) const BANDAI: [SynthJoint; 22] = [
    j("joint_Root", None, [0.0; 3], None, Center, Placeholder, [STILL; 3]),
    j("Hips", Some(0), [0.0, 90.0, 0.0], None, Center, Root, [
        c(90.0, &[(2, 2.5, 30.0)]),
        c(0.0, &[(1, 12.0, 90.0), (2, 2.0, 0.0)]),
        c(0.0, &[(1, 4.0, 0.0)]),
    ]),
    j("Spine", Some(1), [15.7357, 0.0, 0.0], None, Center, Trunk, [
        c(90.0, &[(1, 4.0, 270.0)]),
        c(80.0, &[(2, 1.0, 0.0)]),
        c(-90.0, &[(1, 4.0, 90.0)]),
    ]),
    j("Chest", Some(2), [8.98455, -0.406207, 0.0], None, Center, Trunk, [
        c(4.5, &[(2, 2.0, 60.0)]),
        c(0.0, &[(1, 7.0, 270.0)]),
        c(1.0, &[(1, 4.0, 180.0)]),
    ]),
    j("Neck", Some(3), [16.3773, 0.0, 0.0], None, Center, Trunk, [
        c(-0.5, &[(2, 1.5, 0.0)]),
        c(-3.5, &[(1, 2.0, 90.0)]),
        c(0.7, &[(1, 1.0, 0.0)]),
    ]),
    j("Head", Some(4), [6.45672, 0.0, 0.0], E0, Center, Trunk, [
        c(-0.8, &[(2, 2.0, 180.0)]),
        c(-3.0, &[(1, 4.0, 90.0)]),
        c(2.0, &[(1, 2.0, 0.0)]),
    ]),
    j("Shoulder_L", Some(3), [12.9942, -0.242716, 4.98039], None, Left, Arm, [
        c(-88.0, &[(1, 2.0, 0.0)]),
        c(-4.0, &[(1, 5.0, 180.0)]),
        c(-69.0, &[(1, 4.0, 180.0)]),
    ]),
    j("UpperArm_L", Some(6), [5.34809, 0.0, 0.0], None, Left, Arm, [
        c(-65.0, &[(1, 6.0, 200.0)]),
        c(30.0, &[(1, 15.0, 150.0)]),
        c(-10.0, &[(1, 40.0, 180.0), (2, 3.0, 0.0)]),
    ]),
    j("LowerArm_L", Some(7), [24.3286, 0.0, 0.0], None, Left, Arm, [
        c(30.0, &[(1, 12.0, 180.0)]),
        c(7.0, &[(1, 8.0, 160.0)]),
        c(-85.0, &[(1, 25.0, 200.0)]),
    ]),
    j("Hand_L", Some(8), [22.2916, 0.0, 0.0], E0, Left, Arm, [
        c(5.0, &[(1, 6.0, 200.0)]),
        c(5.5, &[(1, 0.1, 0.0)]),
        c(-7.0, &[(1, 4.0, 220.0)]),
    ]),
    j("Shoulder_R", Some(3), [12.9945, -0.242716, -4.98039], None, Right, Arm, [
        c(89.0, &[(1, 2.0, 0.0)]),
        c(3.0, &[(1, 5.0, 180.0)]),
        c(-76.0, &[(1, 4.0, 180.0)]),
    ]),
    j("UpperArm_R", Some(10), [-5.34813, 0.0, 0.0], None, Right, Arm, [
        c(-57.0, &[(1, 8.0, 200.0)]),
        c(31.0, &[(1, 12.0, 150.0)]),
        c(-5.0, &[(1, 44.0, 180.0), (2, 3.0, 0.0)]),
    ]),
    j("LowerArm_R", Some(11), [-24.3289, 0.0, 0.0], None, Right, Arm, [
        c(-9.0, &[(1, 8.0, 180.0)]),
        c(-4.0, &[(1, 6.0, 160.0)]),
        c(-81.0, &[(1, 25.0, 200.0)]),
    ]),
    j("Hand_R", Some(12), [-22.2915, 0.0, 0.0], E0, Right, Arm, [
        c(24.0, &[(1, 6.0, 200.0)]),
        c(5.6, &[(1, 0.1, 0.0)]),
        c(-15.0, &[(1, 4.0, 220.0)]),
    ]),
    j("UpperLeg_L", Some(1), [-2.19248, -6.46944, 0.0], None, Left, Leg, [
        c(178.0, &[(1, 5.0, 90.0)]),
        c(-8.0, &[(1, 5.0, 0.0), (2, 2.0, 90.0)]),
        c(-10.0, &[(1, 22.0, 0.0), (2, 3.0, 45.0)]),
    ]),
    j("LowerLeg_L", Some(14), [39.0811, 0.0, 0.0], None, Left, Knee, [
        c(-0.2, &[(1, 0.3, 0.0)]),
        c(0.0, &[(1, 0.3, 90.0)]),
        c(40.0, &[(1, 28.0, 260.0), (2, 10.0, 30.0)]),
    ]),
    j("Foot_L", Some(15), [40.9854, 0.0, 0.0], None, Left, Leg, [
        c(4.0, &[(1, 6.0, 60.0)]),
        c(2.0, &[(1, 10.0, 90.0)]),
        c(-54.0, &[(1, 20.0, 60.0), (2, 5.0, 0.0)]),
    ]),
    j("Toes_L", Some(16), [11.7543, 0.0, 0.0], E0, Left, Leg, [
        c(-1.0, &[(1, 1.0, 120.0)]),
        c(-1.2, &[(1, 1.0, 120.0)]),
        c(-38.0, &[(1, 18.0, 120.0)]),
    ]),
    j("UpperLeg_R", Some(1), [-2.19251, 6.46944, 0.0], None, Right, Leg, [
        c(172.0, &[(1, 6.0, 90.0)]),
        c(15.0, &[(1, 7.0, 0.0), (2, 2.0, 90.0)]),
        c(178.0, &[(1, 22.0, 0.0), (2, 3.0, 45.0)]),
    ]),
    j("LowerLeg_R", Some(18), [-39.0811, 0.0, 0.0], None, Right, Knee, [
        c(-0.3, &[(1, 0.3, 0.0)]),
        c(0.1, &[(1, 0.3, 90.0)]),
        c(44.0, &[(1, 28.0, 260.0), (2, 10.0, 30.0)]),
    ]),
    j("Foot_R", Some(19), [-40.9854, 0.0, 0.0], None, Right, Leg, [
        c(5.0, &[(1, 6.0, 60.0)]),
        c(8.0, &[(1, 10.0, 90.0)]),
        c(-53.0, &[(1, 20.0, 60.0), (2, 5.0, 0.0)]),
    ]),
    j("Toes_R", Some(20), [-11.7543, 0.0, 0.0], E0, Right, Leg, [
        c(-1.0, &[(1, 1.0, 120.0)]),
        c(-1.1, &[(1, 1.0, 120.0)]),
        c(-41.0, &[(1, 18.0, 120.0)]),
    ]),
];

/// Bandai wave: the right arm raised and waving (rotation triple Z, X, Y).
#[rustfmt::skip]
pub(super) const BANDAI_WAVE: [(&str, [Chan; 3]); 4] = [
    ("Shoulder_R", [
        c(89.0, &[(1, 1.0, 0.0)]),
        c(3.0, &[(1, 1.0, 90.0)]),
        c(-60.0, &[]),
    ]),
    // Upper arm out to the side and about 40 degrees up, forearm upright
    // (angles found by forward kinematics on this skeleton); the forearm's
    // X channel swings the hand sideways.
    ("UpperArm_R", [
        c(-110.0, &[(1, 3.0, 0.0)]),
        c(-60.0, &[(1, 2.0, 90.0)]),
        c(-150.0, &[(1, 3.0, 0.0)]),
    ]),
    ("LowerArm_R", [
        c(-100.0, &[(1, 4.0, 0.0)]),
        c(-40.0, &[(1, 25.0, 0.0), (2, 3.0, 0.0)]),
        c(-100.0, &[(1, 3.0, 90.0)]),
    ]),
    ("Hand_R", [
        c(24.0, &[(1, 15.0, 30.0)]),
        c(5.6, &[]),
        c(-15.0, &[(1, 5.0, 30.0)]),
    ]),
];

/// CMU-like: root channels `Xposition Yposition Zposition Zrotation
/// Yrotation Xrotation`, every other joint `Zrotation Yrotation Xrotation`
/// (rotation triple Z, Y, X). Index 0 (`Hips`) is the moving root.
#[rustfmt::skip]
pub(super) const CMU: [SynthJoint; 25] = [
    j("Hips", None, [0.0; 3], None, Center, Root, [
        c(0.0, &[(1, 3.0, 90.0)]),
        c(0.0, &[(1, 5.0, 0.0)]),
        c(0.0, &[(2, 2.0, 0.0)]),
    ]),
    j("LHipJoint", Some(0), [0.0; 3], None, Left, Leg, [STILL; 3]),
    j("LeftUpLeg", Some(1), [1.6, -1.9, 0.8], None, Left, Leg, [
        c(0.0, &[(1, 3.0, 90.0)]),
        c(0.0, &[(1, 3.0, 0.0)]),
        c(5.0, &[(1, 25.0, 180.0), (2, 2.0, 0.0)]),
    ]),
    j("LeftLeg", Some(2), [0.0, -7.2, 0.0], None, Left, Knee, [
        STILL,
        c(0.0, &[(1, 1.0, 0.0)]),
        c(25.0, &[(1, 22.0, 260.0), (2, 8.0, 30.0)]),
    ]),
    j("LeftFoot", Some(3), [0.0, -7.0, 0.0], None, Left, Leg, [
        c(0.0, &[(1, 2.0, 0.0)]),
        c(0.0, &[(1, 2.0, 90.0)]),
        c(-5.0, &[(1, 12.0, 60.0)]),
    ]),
    j("LeftToeBase", Some(4), [0.0, -0.5, 2.2], Some([0.0, 0.0, 0.9]), Left, Leg, [STILL, STILL, c(0.0, &[(1, 8.0, 120.0)])]),
    j("RHipJoint", Some(0), [0.0; 3], None, Right, Leg, [STILL; 3]),
    j("RightUpLeg", Some(6), [-1.6, -1.9, 0.8], None, Right, Leg, [
        c(0.0, &[(1, 3.0, 90.0)]),
        c(0.0, &[(1, 3.0, 0.0)]),
        c(5.0, &[(1, 25.0, 180.0), (2, 2.0, 0.0)]),
    ]),
    j("RightLeg", Some(7), [0.0, -7.2, 0.0], None, Right, Knee, [
        STILL,
        c(0.0, &[(1, 1.0, 0.0)]),
        c(25.0, &[(1, 22.0, 260.0), (2, 8.0, 30.0)]),
    ]),
    j("RightFoot", Some(8), [0.0, -7.0, 0.0], None, Right, Leg, [
        c(0.0, &[(1, 2.0, 0.0)]),
        c(0.0, &[(1, 2.0, 90.0)]),
        c(-5.0, &[(1, 12.0, 60.0)]),
    ]),
    j("RightToeBase", Some(9), [0.0, -0.5, 2.2], Some([0.0, 0.0, 0.9]), Right, Leg, [STILL, STILL, c(0.0, &[(1, 8.0, 120.0)])]),
    j("LowerBack", Some(0), [0.0; 3], None, Center, Trunk, [
        c(0.0, &[(1, 1.0, 270.0)]),
        c(0.0, &[(1, 2.0, 180.0)]),
        c(0.0, &[(2, 1.0, 0.0)]),
    ]),
    j("Spine", Some(11), [0.0, 2.0, -0.1], None, Center, Trunk, [STILL, c(0.0, &[(1, 1.5, 180.0)]), c(2.0, &[(2, 1.0, 0.0)])]),
    j("Spine1", Some(12), [0.0, 2.0, 0.0], None, Center, Trunk, [STILL, c(0.0, &[(1, 1.5, 180.0)]), c(0.0, &[(2, 0.5, 0.0)])]),
    j("Neck", Some(13), [0.0, 1.7, 0.0], None, Center, Trunk, [STILL, c(0.0, &[(1, 1.0, 0.0)]), c(-2.0, &[(2, 1.0, 180.0)])]),
    j("Neck1", Some(14), [0.0, 1.7, 0.0], None, Center, Trunk, [STILL, c(0.0, &[(1, 1.0, 0.0)]), STILL]),
    j("Head", Some(15), [0.0, 1.7, 0.0], Some([0.0, 1.8, 0.0]), Center, Trunk, [c(0.0, &[(1, 1.0, 90.0)]), STILL, c(3.0, &[(2, 1.0, 180.0)])]),
    j("LeftShoulder", Some(13), [0.0; 3], None, Left, Arm, [c(0.0, &[(1, 1.0, 0.0)]), STILL, STILL]),
    j("LeftArm", Some(17), [3.2, 1.2, 0.0], None, Left, Arm, [
        c(-70.0, &[(1, 3.0, 0.0)]),
        c(0.0, &[(1, 20.0, 0.0), (2, 2.0, 0.0)]),
        c(0.0, &[(1, 2.0, 90.0)]),
    ]),
    j("LeftForeArm", Some(18), [5.2, 0.0, 0.0], None, Left, Arm, [STILL, c(15.0, &[(1, 10.0, 20.0)]), STILL]),
    j("LeftHand", Some(19), [4.6, 0.0, 0.0], Some([1.8, 0.0, 0.0]), Left, Arm, [c(0.0, &[(1, 3.0, 40.0)]), STILL, c(0.0, &[(1, 2.0, 0.0)])]),
    j("RightShoulder", Some(13), [0.0; 3], None, Right, Arm, [c(0.0, &[(1, 1.0, 0.0)]), STILL, STILL]),
    j("RightArm", Some(21), [-3.2, 1.2, 0.0], None, Right, Arm, [
        c(70.0, &[(1, 3.0, 0.0)]),
        c(0.0, &[(1, 20.0, 180.0), (2, 2.0, 0.0)]),
        c(0.0, &[(1, 2.0, 90.0)]),
    ]),
    j("RightForeArm", Some(22), [-5.2, 0.0, 0.0], None, Right, Arm, [STILL, c(-15.0, &[(1, 10.0, 200.0)]), STILL]),
    j("RightHand", Some(23), [-4.6, 0.0, 0.0], Some([-1.8, 0.0, 0.0]), Right, Arm, [c(0.0, &[(1, 3.0, 40.0)]), STILL, c(0.0, &[(1, 2.0, 0.0)])]),
];

/// CMU wave: the right arm raised and waving (rotation triple Z, Y, X).
#[rustfmt::skip]
pub(super) const CMU_WAVE: [(&str, [Chan; 3]); 3] = [
    ("RightArm", [
        c(-20.0, &[(1, 4.0, 0.0)]),
        c(-10.0, &[(1, 3.0, 90.0)]),
        STILL,
    ]),
    ("RightForeArm", [
        c(-70.0, &[(1, 25.0, 0.0), (2, 3.0, 0.0)]),
        c(-20.0, &[(1, 5.0, 90.0)]),
        STILL,
    ]),
    ("RightHand", [c(0.0, &[(1, 15.0, 30.0)]), STILL, c(0.0, &[(1, 5.0, 30.0)])]),
];
