//! Finding the legs of a skeleton: hip, knee, ankle and toe of each side.

use crate::domain::bvh::Bvh;
use crate::domain::humanoid::{Bone, names};
use names::normalised;

use super::ContactError;

/// Which foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// Where a foot's toe point sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ToePoint {
    /// The End Site of this joint (a toe joint, or the ankle when the
    /// skeleton has no toe joint).
    EndSite(usize),
    /// This joint's own position (a toe joint without an End Site).
    Joint(usize),
}

/// One leg: joint indices into the clip's skeleton.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Leg {
    pub side: Side,
    /// The upper leg (thigh) joint: the hip.
    pub hip: usize,
    /// The lower leg (shin) joint: the knee.
    pub knee: usize,
    /// The foot joint: the ankle (the heel's contact point).
    pub ankle: usize,
    /// The toe joint, when the skeleton has one.
    pub toe_joint: Option<usize>,
    pub toe: ToePoint,
}

/// Foot joints named explicitly (when the names are not recognised).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FeetSpec {
    /// Ankle (foot) joint name of the left and right leg.
    pub left: Option<String>,
    pub right: Option<String>,
}

/// The side an ankle joint's name marks, if it is an ankle's name (the
/// humanoid map's spellings of `leftFoot` and `rightFoot`: `foot` or
/// `ankle` with `left`/`right` or `l`/`r` before or after it).
fn ankle_side(name: &str) -> Option<Side> {
    if names::rank(Bone::LeftFoot, name).is_some() {
        Some(Side::Left)
    } else if names::rank(Bone::RightFoot, name).is_some() {
        Some(Side::Right)
    } else {
        None
    }
}

fn children(bvh: &Bvh, joint: usize) -> impl Iterator<Item = usize> + '_ {
    bvh.joints
        .iter()
        .enumerate()
        .filter(move |(_, j)| j.parent == Some(joint))
        .map(|(i, _)| i)
}

/// The leg above ankle joint `ankle`.
fn leg(bvh: &Bvh, side: Side, ankle: usize) -> Result<Leg, ContactError> {
    let name = || bvh.joints[ankle].name.clone();
    let knee = bvh.joints[ankle]
        .parent
        .ok_or_else(|| ContactError::ShortLeg { ankle: name() })?;
    let hip = bvh.joints[knee]
        .parent
        .ok_or_else(|| ContactError::ShortLeg { ankle: name() })?;
    // The toe: the ankle's child (the one whose name says toe when there
    // are several), else the ankle's own End Site.
    let kids: Vec<usize> = children(bvh, ankle).collect();
    let toe_joint = match kids.as_slice() {
        [] => None,
        [only] => Some(*only),
        many => many
            .iter()
            .copied()
            .find(|&k| normalised(&bvh.joints[k].name).contains("toe"))
            .or(Some(many[0])),
    };
    let toe = match toe_joint {
        Some(t) if bvh.joints[t].end_site.is_some() => ToePoint::EndSite(t),
        Some(t) => ToePoint::Joint(t),
        None if bvh.joints[ankle].end_site.is_some() => ToePoint::EndSite(ankle),
        None => return Err(ContactError::NoToe { ankle: name() }),
    };
    Ok(Leg {
        side,
        hip,
        knee,
        ankle,
        toe_joint,
        toe,
    })
}

/// The two legs of `bvh` (left first), found by name (Bandai `Foot_L`,
/// CMU `LeftFoot`, Mixamo `mixamorig:LeftFoot`, `lFoot`, `LeftAnkle`, ...)
/// or by the ankle names in `spec`. The knee and hip are the ankle's parent
/// and grandparent; the toe is the ankle's child.
pub fn find_legs(bvh: &Bvh, spec: &FeetSpec) -> Result<[Leg; 2], ContactError> {
    let mut found = [None, None];
    for (slot, side, given) in [
        (0, Side::Left, spec.left.as_deref()),
        (1, Side::Right, spec.right.as_deref()),
    ] {
        let ankle = match given {
            Some(name) => {
                Some(
                    bvh.joint_index(name)
                        .ok_or_else(|| ContactError::UnknownJoint {
                            joint: name.to_string(),
                        })?,
                )
            }
            None => bvh
                .joints
                .iter()
                .position(|j| ankle_side(&j.name) == Some(side)),
        };
        let ankle = ankle.ok_or(ContactError::NoFoot { side: side.name() })?;
        found[slot] = Some(leg(bvh, side, ankle)?);
    }
    match found {
        [Some(l), Some(r)] if l.ankle != r.ankle => Ok([l, r]),
        [Some(l), Some(_)] => Err(ContactError::SameFoot {
            joint: bvh.joints[l.ankle].name.clone(),
        }),
        _ => Err(ContactError::NoFoot { side: "left" }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ankle_names_of_the_common_skeletons_are_recognised() {
        for (name, side) in [
            ("Foot_L", Some(Side::Left)),
            ("Foot_R", Some(Side::Right)),
            ("LeftFoot", Some(Side::Left)),
            ("RightFoot", Some(Side::Right)),
            ("mixamorig:LeftFoot", Some(Side::Left)),
            ("mixamorig:RightFoot", Some(Side::Right)),
            ("lFoot", Some(Side::Left)),
            ("r_ankle", Some(Side::Right)),
            ("LeftAnkle", Some(Side::Left)),
            ("LeftToeBase", None),
            ("LeftFootIndex1", None),
            ("Footstep", None),
            ("Hips", None),
        ] {
            assert_eq!(ankle_side(name), side, "{name}");
        }
    }
}
