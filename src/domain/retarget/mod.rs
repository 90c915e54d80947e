//! Retargeting: a clip on one skeleton played by another.
//!
//! Both skeletons carry a humanoid map ([`crate::domain::humanoid`]). Each
//! bone mapped on both gets, at every frame, the source bone's world frame
//! ([`frames`]: along the bone, rolled toward a body axis), so differing
//! rest poses, joint axes and bone rolls cancel out: the target's bone
//! points where the source's points; bone rolls are read in the two
//! skeletons' rest poses (the source's first frame unless given), taken to
//! be one pose. Target joints no bone names keep their
//! rest rotation (the target's first frame, or a named T or A pose built
//! from it). The hips' world position is the source's scaled by the ratio
//! of leg lengths (hip to knee to ankle, left leg, at rest): the root's
//! travel and height both scale, so stride over leg length and cadence are
//! kept. Last, foot locking
//! ([`crate::domain::contact::foot_lock_following`]) makes the target's
//! stance feet, whose different proportions would otherwise drift over
//! the ground, move as the source's feet scaled by the same ratio move: a
//! planted source foot stays planted, and the legs turn only by what the
//! proportions need (a few degrees), not to undo the source's own slide;
//! the root's height shares that correction, so a stance leg near full
//! extension turns about its hip instead of bending its knee.
//! Frame time and frame count are the source's; lengths the
//! target's unit; angles degrees.
//!
//! ```
//! use motionsmith::domain::{humanoid, retarget::{self, RetargetOptions}};
//! use motionsmith::domain::synth::{self, walker, SkeletonKind, WalkerParams};
//! let clip = walker(&WalkerParams::default()).unwrap();
//! let target = synth::mixamo_like();
//! let (out, report) = retarget::retarget(
//!     &clip, &humanoid::find(&clip), &target, &humanoid::find(&target), &RetargetOptions::default(),
//! ).unwrap();
//! assert_eq!((out.frames, out.joints.len()), (120, 26));
//! assert!(report.scale > 1.0);
//! ```

mod frames;
mod rest;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::domain::bvh::{Bvh, ChannelKind};
use crate::domain::contact::{
    self, ContactError, FeetSpec, FootLockOptions, FootLockReport, FootPaths,
};
use crate::domain::humanoid::{Bone, ResolvedMap};
use crate::domain::motion::fk::{Pose, frame_pose};
use crate::domain::motion::rotation::{
    EulerOrder, channels_rotation, joint_rotation_order, quat_to_euler,
};

use frames::{BoneFrame, SkeletonView, bone_frames};
pub use rest::RestPose;

/// How to retarget.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RetargetOptions {
    /// The target's rest pose (default its first frame).
    pub rest: RestPose,
    /// Foot locking on the result; `None` leaves the feet as the bones put
    /// them.
    pub foot_lock: Option<FootLockOptions>,
    /// The source skeleton's rest pose as one frame row (its channel
    /// values); `None` reads it from the source's first frame. Bone rolls
    /// are matched between the two rest poses, so a skeleton must keep one
    /// rest pose whichever way it is retargeted: a clip retargeted away
    /// and back with the same rest poses returns with its rotations
    /// unchanged, while a motion frame as rest turns bones about their own
    /// axes by the twist that frame happens to hold.
    pub source_rest: Option<Vec<f64>>,
}

impl RetargetOptions {
    /// Rest pose as given, feet locked with the default options.
    pub fn locked(rest: RestPose) -> Self {
        RetargetOptions {
            rest,
            foot_lock: Some(FootLockOptions::default()),
            source_rest: None,
        }
    }
}

/// Why a clip could not be retargeted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RetargetError {
    #[error("the target skeleton has no frame; its first frame is its rest pose")]
    EmptyTarget,
    #[error("the source clip has no frame")]
    EmptySource,
    #[error("the source's rest pose has {found} channel values; its skeleton has {expected}")]
    SourceRestLength { expected: usize, found: usize },
    #[error(
        "target joint `{joint}` (bone `{bone}`) has no three rotation channels on distinct axes; retargeting writes them"
    )]
    NoRotationChannels { joint: String, bone: Bone },
    #[error(
        "no joint at or above the target's hips `{joint}` has position channels for the root's travel"
    )]
    NoRootTranslation { joint: String },
    #[error("the {side} leg has zero length (hip to knee to ankle)")]
    ZeroLeg { side: &'static str },
    #[error("foot locking on the target: {0}")]
    Contact(#[from] ContactError),
}

/// What retargeting did.
#[derive(Debug, Clone, PartialEq)]
pub struct RetargetReport {
    /// Bones mapped on both skeletons: their motion was transferred.
    pub transferred: Vec<Bone>,
    /// Bones mapped on the source only: their motion is not on the target.
    pub source_only: Vec<Bone>,
    /// Target joints that kept their rest rotation, in file order.
    pub rest_joints: Vec<String>,
    /// Target leg length over source leg length: the root's travel and
    /// height are multiplied by it.
    pub scale: f64,
    /// Hip to knee to ankle of the left leg at rest (each skeleton's unit).
    pub source_leg_length: f64,
    pub target_leg_length: f64,
    pub rest: RestPose,
    /// Foot locking on the target, when it ran (clips of 3 frames or more).
    pub foot_lock: Option<FootLockReport>,
}

/// Where a joint's three rotation channels sit in a frame row.
#[derive(Debug, Clone, Copy)]
pub(super) struct RotationSlot {
    order: EulerOrder,
    at: [usize; 3],
}

impl RotationSlot {
    fn of(bvh: &Bvh, offsets: &[usize], joint: usize) -> Option<RotationSlot> {
        let (order, local) = joint_rotation_order(&bvh.joints[joint])?;
        Some(RotationSlot {
            order,
            at: local.map(|i| offsets[joint] + i),
        })
    }

    fn triple(&self, row: &[f64]) -> [f64; 3] {
        self.at.map(|i| row[i])
    }

    /// Writes `local` (child to parent) as the joint's Euler triple nearest
    /// the triple `row` holds.
    fn write(&self, row: &mut [f64], local: &Matrix3<f64>) {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*local));
        let t = quat_to_euler(self.order, &q, Some(self.triple(row)));
        for (i, v) in self.at.iter().zip(t) {
            row[*i] = v;
        }
    }
}

fn leg_length(map: &ResolvedMap, pose: &Pose, side: &'static str) -> Result<f64, RetargetError> {
    let bones = [Bone::LeftUpperLeg, Bone::LeftLowerLeg, Bone::LeftFoot];
    let at = |b: Bone| map.index(b).map(|j| Vector3::from(pose.positions[j]));
    match bones.map(at) {
        [Some(h), Some(k), Some(a)] if (k - h).norm() + (a - k).norm() > 0.0 => {
            Ok((k - h).norm() + (a - k).norm())
        }
        _ => Err(RetargetError::ZeroLeg { side }),
    }
}

/// One target bone that receives the source's motion.
struct Transfer {
    source: BoneFrame,
    /// The target joint.
    joint: usize,
    /// Target world orientation = source bone frame * `from_frame`.
    from_frame: Matrix3<f64>,
    slot: RotationSlot,
}

/// The joint that moves the target's hips: the nearest at or above it with
/// position channels, and where the hips sit from it at rest (world).
fn root_carrier(
    target: &Bvh,
    hips: usize,
    rest: &Pose,
) -> Result<(usize, Vector3<f64>), RetargetError> {
    let mut j = Some(hips);
    while let Some(k) = j {
        if target.joints[k].channels.iter().any(|c| c.is_position()) {
            let gap = Vector3::from(rest.positions[hips]) - Vector3::from(rest.positions[k]);
            return Ok((k, gap));
        }
        j = target.joints[k].parent;
    }
    Err(RetargetError::NoRootTranslation {
        joint: target.joints[hips].name.clone(),
    })
}

/// The feet `map` names.
fn feet_of(map: &ResolvedMap) -> FeetSpec {
    FeetSpec {
        left: map.map.joint(Bone::LeftFoot).map(str::to_string),
        right: map.map.joint(Bone::RightFoot).map(str::to_string),
    }
}

/// The paths foot locking makes the target's feet follow: per side, the
/// source's ankle scaled by `scale` (as the root is), and the target's toe
/// kept where the target's own foot puts it from that ankle, so the lock
/// moves each foot as one piece and turns no foot bone; `None` when either
/// clip's feet are not found. `target` is the retargeted clip (unlocked),
/// `scale` the report's.
pub fn source_feet_on_target(
    source: &Bvh,
    source_map: &ResolvedMap,
    target: &Bvh,
    target_feet: &FeetSpec,
    scale: f64,
) -> Option<FootPaths> {
    let from = contact::foot_tracks(source, &feet_of(source_map)).ok()?;
    let own = contact::foot_tracks(target, target_feet).ok()?;
    Some([0, 1].map(|s| {
        let ankle: Vec<Vector3<f64>> = from.points[s][0]
            .iter()
            .map(|q| Vector3::from(*q) * scale)
            .collect();
        let shifted = |p: usize| -> Vec<[f64; 3]> {
            own.points[s][p]
                .iter()
                .zip(&own.points[s][0])
                .zip(&ankle)
                .map(|((q, own_ankle), a)| {
                    let v = Vector3::from(*q) - Vector3::from(*own_ankle) + a;
                    [v.x, v.y, v.z]
                })
                .collect()
        };
        [shifted(0), shifted(1)]
    }))
}

/// `source` played by `target`'s skeleton (see the module docs). The maps
/// must be `source`'s and `target`'s, with their required bones
/// ([`crate::domain::humanoid::resolve`]).
pub fn retarget(
    source: &Bvh,
    source_map: &ResolvedMap,
    target: &Bvh,
    target_map: &ResolvedMap,
    o: &RetargetOptions,
) -> Result<(Bvh, RetargetReport), RetargetError> {
    if target.frames == 0 {
        return Err(RetargetError::EmptyTarget);
    }
    if source.frames == 0 {
        return Err(RetargetError::EmptySource);
    }
    let offsets = target.channel_offsets();
    let slot_of = |bone: Bone, joint: usize| {
        RotationSlot::of(target, &offsets, joint).ok_or_else(|| RetargetError::NoRotationChannels {
            joint: target.joints[joint].name.clone(),
            bone,
        })
    };
    let mut rest_row = target.frame(0).to_vec();
    rest::pose_rest(target, target_map, &offsets, o.rest, &mut rest_row);
    let mut rest_clip = target.slice_frames(0, 1);
    rest_clip.values.clone_from(&rest_row);
    let mut source_rest_clip = source.slice_frames(0, 1);
    if let Some(row) = &o.source_rest {
        if row.len() != source_rest_clip.values.len() {
            return Err(RetargetError::SourceRestLength {
                expected: source_rest_clip.values.len(),
                found: row.len(),
            });
        }
        source_rest_clip.values.clone_from(row);
    }
    let (Some(target_rest), Some(source_rest)) =
        (frame_pose(&rest_clip, 0), frame_pose(&source_rest_clip, 0))
    else {
        return Err(RetargetError::EmptySource);
    };
    let source_rules = bone_frames(source_map, &SkeletonView::of(source), &source_rest);
    let target_rules = bone_frames(target_map, &SkeletonView::of(target), &target_rest);
    let mut transfers = Vec::new();
    for t in &target_rules {
        if let Some(s) = source_rules.iter().find(|s| s.bone == t.bone) {
            let from_frame = t.frame(&target_rest).transpose() * target_rest.orientations[t.joint];
            transfers.push(Transfer {
                source: s.clone(),
                joint: t.joint,
                from_frame,
                slot: slot_of(t.bone, t.joint)?,
            });
        }
    }
    let source_leg = leg_length(source_map, &source_rest, "source's left")?;
    let target_leg = leg_length(target_map, &target_rest, "target's left")?;
    let scale = target_leg / source_leg;
    let (Some(source_hips), Some(target_hips)) =
        (source_map.index(Bone::Hips), target_map.index(Bone::Hips))
    else {
        return Err(RetargetError::ZeroLeg {
            side: "hips of the",
        });
    };
    let (carrier, gap) = root_carrier(target, target_hips, &target_rest)?;
    let carrier_parent = target.joints[carrier].parent.map(|p| {
        (
            target_rest.orientations[p].transpose(),
            Vector3::from(target_rest.positions[p]),
        )
    });
    // Rest local rotations of every target joint (the unmapped keep them).
    let rest_local: Vec<Matrix3<f64>> = target
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let values = &rest_row[offsets[j]..offsets[j] + joint.channels.len()];
            channels_rotation(&joint.channels, values)
                .to_rotation_matrix()
                .into_inner()
        })
        .collect();
    let mut by_joint: Vec<Option<usize>> = vec![None; target.joints.len()];
    for (i, t) in transfers.iter().enumerate() {
        by_joint[t.joint] = Some(i);
    }
    let cc = target.channel_count();
    let mut values = Vec::with_capacity(source.frames * cc);
    let mut previous = rest_row.clone();
    let mut world = vec![Matrix3::identity(); target.joints.len()];
    for f in 0..source.frames {
        let Some(pose) = frame_pose(source, f) else {
            break;
        };
        let mut row = previous.clone();
        for (j, joint) in target.joints.iter().enumerate() {
            let parent = joint.parent.map_or_else(Matrix3::identity, |p| world[p]);
            world[j] = match by_joint[j] {
                Some(i) => {
                    let t = &transfers[i];
                    let w = t.source.frame(&pose) * t.from_frame;
                    t.slot.write(&mut row, &(parent.transpose() * w));
                    w
                }
                None => parent * rest_local[j],
            };
        }
        let hips_at = Vector3::from(pose.positions[source_hips]) * scale - gap;
        let local = match carrier_parent {
            Some((to_parent, parent_at)) => to_parent * (hips_at - parent_at),
            None => hips_at,
        };
        let first = offsets[carrier];
        for (i, ch) in target.joints[carrier].channels.iter().enumerate() {
            if ch.kind == ChannelKind::Position {
                row[first + i] = local[ch.axis.index()];
            }
        }
        values.extend_from_slice(&row);
        previous = row;
    }
    let mut out = Bvh {
        joints: target.joints.clone(),
        frame_time: source.frame_time,
        frames: values.len() / cc.max(1),
        values,
    };
    let foot_lock = match &o.foot_lock {
        Some(lock) if out.frames >= 3 => {
            let spec = feet_of(target_map);
            let (locked, report) =
                match source_feet_on_target(source, source_map, &out, &spec, scale) {
                    Some(paths) => {
                        contact::foot_lock_following(&out, &spec, None, None, lock, &paths)?
                    }
                    None => contact::foot_lock(&out, &spec, None, None, lock)?,
                };
            out = locked;
            Some(report)
        }
        _ => None,
    };
    let transferred: Vec<Bone> = transfers.iter().map(|t| t.source.bone).collect();
    let report = RetargetReport {
        source_only: source_rules
            .iter()
            .map(|s| s.bone)
            .filter(|b| !transferred.contains(b))
            .collect(),
        rest_joints: target
            .joints
            .iter()
            .enumerate()
            .filter(|(j, _)| by_joint[*j].is_none())
            .map(|(_, joint)| joint.name.clone())
            .collect(),
        transferred,
        scale,
        source_leg_length: source_leg,
        target_leg_length: target_leg,
        rest: o.rest,
        foot_lock,
    };
    Ok((out, report))
}

#[cfg(test)]
mod tests;
