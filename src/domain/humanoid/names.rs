//! Recognising a joint's canonical bone by its name: the one place the
//! project reads the naming families (Bandai `UpperLeg_L`, CMU BVH
//! conversions `LeftUpLeg` / `LHipJoint` and the ASF names `lfemur`,
//! `lhumerus`, Mixamo `mixamorig:LeftUpLeg`, and the usual `lFoot`,
//! `r_ankle` spellings).
//!
//! A name is compared without a `namespace:` prefix, without separators and
//! without regard to case; a sided bone is a core word with a side marker
//! (`left`/`l`, `right`/`r`) right before or after it.

use super::Bone;

/// Lower case without a `namespace:` prefix and without separators:
/// `mixamorig:LeftFoot` -> `leftfoot`, `Foot_L` -> `footl`.
pub fn normalised(name: &str) -> String {
    let bare = name.rsplit(':').next().unwrap_or(name);
    bare.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// Core words of the sided bones, most specific first (a bone takes the
/// first of its words some joint carries).
fn sided_words(bone: Bone) -> &'static [&'static str] {
    use Bone::*;
    match bone {
        LeftShoulder | RightShoulder => &["shoulder", "clavicle", "collar"],
        LeftUpperArm | RightUpperArm => &["upperarm", "humerus", "arm", "uparm"],
        LeftLowerArm | RightLowerArm => &["lowerarm", "forearm", "radius", "elbow"],
        LeftHand | RightHand => &["wrist", "hand"],
        LeftUpperLeg | RightUpperLeg => &["upperleg", "upleg", "thigh", "femur"],
        LeftLowerLeg | RightLowerLeg => &["lowerleg", "leg", "shin", "calf", "knee", "tibia"],
        LeftFoot | RightFoot => &["foot", "ankle"],
        LeftToes | RightToes => &["toebase", "toes", "toe", "ball"],
        _ => &[],
    }
}

/// Whole names of the central bones, most specific first.
fn central_names(bone: Bone) -> &'static [&'static str] {
    use Bone::*;
    match bone {
        Hips => &["hips", "pelvis", "hip", "root"],
        Spine => &["spine", "lowerback", "abdomen", "spine01"],
        Chest => &["chest", "spine1", "thorax", "upperback", "spine02"],
        Neck => &["neck", "lowerneck", "neck01"],
        Head => &["head"],
        _ => &[],
    }
}

/// Whether normalised name `n` is `word` with `bone`'s side marker before
/// or after it.
fn has_side_and_word(n: &str, bone: Bone, word: &str) -> bool {
    let markers: [&str; 2] = if bone.is_left() {
        ["left", "l"]
    } else {
        ["right", "r"]
    };
    markers.iter().any(|m| {
        n.strip_prefix(m).is_some_and(|rest| rest == word)
            || n.strip_suffix(m).is_some_and(|rest| rest == word)
    })
}

/// The rank (0 best) of `name` as a spelling of `bone`: the index of the
/// word or whole name it matches; `None` when it is no spelling of `bone`.
pub fn rank(bone: Bone, name: &str) -> Option<usize> {
    let n = normalised(name);
    if bone.is_sided() {
        sided_words(bone)
            .iter()
            .position(|w| has_side_and_word(&n, bone, w))
    } else {
        central_names(bone).iter().position(|w| n == *w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_family_spells_each_bone_its_own_way() {
        for (name, bone) in [
            ("UpperLeg_L", Bone::LeftUpperLeg),
            ("LeftUpLeg", Bone::LeftUpperLeg),
            ("mixamorig:LeftUpLeg", Bone::LeftUpperLeg),
            ("lfemur", Bone::LeftUpperLeg),
            ("lhumerus", Bone::LeftUpperArm),
            ("RightForeArm", Bone::RightLowerArm),
            ("LowerArm_R", Bone::RightLowerArm),
            ("rtibia", Bone::RightLowerLeg),
            ("LeftLeg", Bone::LeftLowerLeg),
            ("mixamorig:LeftToeBase", Bone::LeftToes),
            ("Toes_R", Bone::RightToes),
            ("lclavicle", Bone::LeftShoulder),
            ("r_ankle", Bone::RightFoot),
            ("Spine1", Bone::Chest),
            ("mixamorig:Hips", Bone::Hips),
        ] {
            assert!(rank(bone, name).is_some(), "{name} is {bone:?}");
        }
    }

    #[test]
    fn names_of_other_bones_and_sides_are_not_taken() {
        for (name, bone) in [
            ("LeftUpLeg", Bone::LeftLowerLeg),
            ("LeftUpLeg", Bone::RightUpperLeg),
            ("LHipJoint", Bone::LeftUpperLeg),
            ("LeftFootIndex1", Bone::LeftFoot),
            ("Footstep", Bone::LeftFoot),
            ("LowerArm_L", Bone::LeftUpperArm),
            ("joint_Root", Bone::Hips),
            ("Neck1", Bone::Neck),
        ] {
            assert_eq!(rank(bone, name), None, "{name} is not {bone:?}");
        }
    }
}
