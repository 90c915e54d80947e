//! Humanoid maps: which joint of a skeleton is which canonical bone
//! (VRM-style names: `hips`, `spine`, `chest`, `neck`, `head`, and per side
//! `shoulder`, `upperArm`, `lowerArm`, `hand`, `upperLeg`, `lowerLeg`,
//! `foot`, `toes`).
//!
//! A map is found from the joint names ([`names`]: Bandai, CMU and Mixamo
//! families) or given explicitly as plain data (a JSON object from bone to
//! joint name, as [`HumanoidMap`] serialises); [`resolve`] checks either
//! against the skeleton and says what is unmapped.
//!
//! ```
//! use motionsmith::domain::humanoid::{self, Bone};
//! use motionsmith::domain::synth::{skeleton, SkeletonKind};
//! let found = humanoid::find(&skeleton(SkeletonKind::Cmu));
//! assert_eq!(found.map.joint(Bone::LeftUpperLeg), Some("LeftUpLeg"));
//! assert!(found.missing_required().is_empty());
//! ```

pub mod names;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::domain::bvh::Bvh;

/// A canonical humanoid bone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Bone {
    Hips,
    Spine,
    Chest,
    Neck,
    Head,
    LeftShoulder,
    LeftUpperArm,
    LeftLowerArm,
    LeftHand,
    RightShoulder,
    RightUpperArm,
    RightLowerArm,
    RightHand,
    LeftUpperLeg,
    LeftLowerLeg,
    LeftFoot,
    LeftToes,
    RightUpperLeg,
    RightLowerLeg,
    RightFoot,
    RightToes,
}

impl Bone {
    /// Every bone, parents before children.
    pub const ALL: [Bone; 21] = [
        Bone::Hips,
        Bone::Spine,
        Bone::Chest,
        Bone::Neck,
        Bone::Head,
        Bone::LeftShoulder,
        Bone::LeftUpperArm,
        Bone::LeftLowerArm,
        Bone::LeftHand,
        Bone::RightShoulder,
        Bone::RightUpperArm,
        Bone::RightLowerArm,
        Bone::RightHand,
        Bone::LeftUpperLeg,
        Bone::LeftLowerLeg,
        Bone::LeftFoot,
        Bone::LeftToes,
        Bone::RightUpperLeg,
        Bone::RightLowerLeg,
        Bone::RightFoot,
        Bone::RightToes,
    ];

    /// The bones a usable map must have (VRM's required set): hips, spine,
    /// head, and per side upper and lower arm, hand, upper and lower leg and
    /// foot.
    pub fn is_required(self) -> bool {
        !matches!(
            self,
            Bone::Chest
                | Bone::Neck
                | Bone::LeftShoulder
                | Bone::RightShoulder
                | Bone::LeftToes
                | Bone::RightToes
        )
    }

    /// The bone's name as maps spell it (`leftUpperLeg`).
    pub fn name(self) -> &'static str {
        match self {
            Bone::Hips => "hips",
            Bone::Spine => "spine",
            Bone::Chest => "chest",
            Bone::Neck => "neck",
            Bone::Head => "head",
            Bone::LeftShoulder => "leftShoulder",
            Bone::LeftUpperArm => "leftUpperArm",
            Bone::LeftLowerArm => "leftLowerArm",
            Bone::LeftHand => "leftHand",
            Bone::RightShoulder => "rightShoulder",
            Bone::RightUpperArm => "rightUpperArm",
            Bone::RightLowerArm => "rightLowerArm",
            Bone::RightHand => "rightHand",
            Bone::LeftUpperLeg => "leftUpperLeg",
            Bone::LeftLowerLeg => "leftLowerLeg",
            Bone::LeftFoot => "leftFoot",
            Bone::LeftToes => "leftToes",
            Bone::RightUpperLeg => "rightUpperLeg",
            Bone::RightLowerLeg => "rightLowerLeg",
            Bone::RightFoot => "rightFoot",
            Bone::RightToes => "rightToes",
        }
    }

    /// Whether the bone is on the left side of the body.
    pub fn is_left(self) -> bool {
        self.name().starts_with("left")
    }

    /// Whether the bone belongs to one side (arms, legs).
    pub fn is_sided(self) -> bool {
        self.is_left() || self.name().starts_with("right")
    }

    /// The next bone outward along the limb or the spine (`upperLeg` ->
    /// `lowerLeg`); `None` for the hips and the end bones (head, hands,
    /// toes).
    pub fn child(self) -> Option<Bone> {
        use Bone::*;
        Some(match self {
            Spine => Chest,
            Chest => Neck,
            Neck => Head,
            LeftShoulder => LeftUpperArm,
            LeftUpperArm => LeftLowerArm,
            LeftLowerArm => LeftHand,
            RightShoulder => RightUpperArm,
            RightUpperArm => RightLowerArm,
            RightLowerArm => RightHand,
            LeftUpperLeg => LeftLowerLeg,
            LeftLowerLeg => LeftFoot,
            LeftFoot => LeftToes,
            RightUpperLeg => RightLowerLeg,
            RightLowerLeg => RightFoot,
            RightFoot => RightToes,
            _ => return None,
        })
    }
}

impl std::fmt::Display for Bone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Canonical bone -> joint name of one skeleton. Serialises as a plain
/// JSON object (`{"hips": "Hips", "leftUpperLeg": "LeftUpLeg", ...}`), the
/// form a user corrects and sends back.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct HumanoidMap {
    pub bones: BTreeMap<Bone, String>,
}

impl HumanoidMap {
    /// The joint name of `bone`, if mapped.
    pub fn joint(&self, bone: Bone) -> Option<&str> {
        self.bones.get(&bone).map(String::as_str)
    }
}

/// A map checked against a skeleton: joint indices per bone.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedMap {
    pub map: HumanoidMap,
    /// Joint index (into the skeleton's `joints`) of each bone, `None`
    /// when unmapped; indexed like [`Bone::ALL`].
    pub joints: [Option<usize>; 21],
    /// Canonical bones the map leaves out, in [`Bone::ALL`] order.
    pub unmapped_bones: Vec<Bone>,
    /// Joints of the skeleton no bone names, in file order.
    pub unmapped_joints: Vec<String>,
}

impl ResolvedMap {
    /// The joint index of `bone`, if mapped.
    pub fn index(&self, bone: Bone) -> Option<usize> {
        self.joints[bone_slot(bone)]
    }

    /// The required bones the map leaves out.
    pub fn missing_required(&self) -> Vec<Bone> {
        self.unmapped_bones
            .iter()
            .copied()
            .filter(|b| b.is_required())
            .collect()
    }

    /// Which bone joint `joint` is, if any.
    pub fn bone_of(&self, joint: usize) -> Option<Bone> {
        Bone::ALL
            .into_iter()
            .find(|&b| self.joints[bone_slot(b)] == Some(joint))
    }
}

fn bone_slot(bone: Bone) -> usize {
    Bone::ALL.iter().position(|&b| b == bone).unwrap_or(0)
}

/// Why a map does not fit a skeleton.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    #[error("the map names joint `{joint}` for bone `{bone}`; the skeleton has no such joint")]
    UnknownJoint { bone: Bone, joint: String },
    #[error("joint `{joint}` is mapped to both `{first}` and `{second}`")]
    JointTwice {
        joint: String,
        first: Bone,
        second: Bone,
    },
    #[error(
        "the skeleton's joint names are not recognised: no joint for {}; send a map naming them",
        list(missing)
    )]
    Incomplete {
        /// Required bones without a joint.
        missing: Vec<Bone>,
        /// Every canonical bone without a joint.
        unmapped: Vec<Bone>,
    },
}

fn list(bones: &[Bone]) -> String {
    bones
        .iter()
        .map(|b| b.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The map found from `bvh`'s joint names: each bone takes the joint whose
/// name is its best-ranked spelling (the first in file order on a tie) that
/// no earlier bone took. Never fails; see [`ResolvedMap::missing_required`].
pub fn find(bvh: &Bvh) -> ResolvedMap {
    let mut bones = BTreeMap::new();
    let mut taken = vec![false; bvh.joints.len()];
    for bone in Bone::ALL {
        let best = bvh
            .joints
            .iter()
            .enumerate()
            .filter(|(i, _)| !taken[*i])
            .filter_map(|(i, j)| names::rank(bone, &j.name).map(|r| (r, i)))
            .min();
        if let Some((_, i)) = best {
            taken[i] = true;
            bones.insert(bone, bvh.joints[i].name.clone());
        }
    }
    index(bvh, HumanoidMap { bones })
}

/// `map` checked against `bvh`: every joint it names exists and no joint
/// serves two bones.
pub fn check(bvh: &Bvh, map: &HumanoidMap) -> Result<ResolvedMap, MapError> {
    let mut seen: BTreeMap<&str, Bone> = BTreeMap::new();
    for (&bone, joint) in &map.bones {
        if bvh.joint_index(joint).is_none() {
            return Err(MapError::UnknownJoint {
                bone,
                joint: joint.clone(),
            });
        }
        if let Some(&first) = seen.get(joint.as_str()) {
            return Err(MapError::JointTwice {
                joint: joint.clone(),
                first,
                second: bone,
            });
        }
        seen.insert(joint, bone);
    }
    Ok(index(bvh, map.clone()))
}

/// The map to use on `bvh`: `explicit` as given when there is one (it
/// replaces the names entirely, so a user can unmap a bone), else the one
/// found from the names; an error unless every required bone is mapped.
pub fn resolve(bvh: &Bvh, explicit: Option<&HumanoidMap>) -> Result<ResolvedMap, MapError> {
    let resolved = match explicit {
        Some(map) => check(bvh, map)?,
        None => find(bvh),
    };
    let missing = resolved.missing_required();
    if missing.is_empty() {
        Ok(resolved)
    } else {
        Err(MapError::Incomplete {
            missing,
            unmapped: resolved.unmapped_bones,
        })
    }
}

fn index(bvh: &Bvh, map: HumanoidMap) -> ResolvedMap {
    let mut joints = [None; 21];
    for (slot, bone) in Bone::ALL.into_iter().enumerate() {
        joints[slot] = map.joint(bone).and_then(|name| bvh.joint_index(name));
    }
    let unmapped_bones = Bone::ALL
        .into_iter()
        .filter(|&b| joints[bone_slot(b)].is_none())
        .collect();
    let unmapped_joints = bvh
        .joints
        .iter()
        .enumerate()
        .filter(|(i, _)| !joints.contains(&Some(*i)))
        .map(|(_, j)| j.name.clone())
        .collect();
    ResolvedMap {
        map,
        joints,
        unmapped_bones,
        unmapped_joints,
    }
}

#[cfg(test)]
mod tests;
