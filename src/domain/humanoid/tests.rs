use super::*;
use crate::domain::bvh::{Bvh, Joint};
use crate::domain::synth::{SkeletonKind, mixamo_like, skeleton};

fn unmapped_joints(bvh: &Bvh) -> Vec<String> {
    find(bvh).unmapped_joints
}

#[test]
fn the_three_families_map_every_canonical_bone() {
    for (clip, extra) in [
        (skeleton(SkeletonKind::Bandai), vec!["joint_Root"]),
        (
            skeleton(SkeletonKind::Cmu),
            vec!["LHipJoint", "RHipJoint", "LowerBack", "Neck1"],
        ),
        (
            mixamo_like(),
            vec![
                "mixamorig:Spine2",
                "mixamorig:LeftToe_End",
                "mixamorig:RightToe_End",
                "mixamorig:LeftHandIndex1",
                "mixamorig:RightHandIndex1",
            ],
        ),
    ] {
        let found = find(&clip);
        assert_eq!(
            found.unmapped_bones,
            Vec::<Bone>::new(),
            "{}",
            clip.joints[1].name
        );
        assert_eq!(found.map.bones.len(), 21);
        let mut left_over = unmapped_joints(&clip);
        left_over.sort();
        let mut extra: Vec<String> = extra.into_iter().map(String::from).collect();
        extra.sort();
        assert_eq!(left_over, extra);
    }
}

#[test]
fn each_family_gets_its_own_joints() {
    let bandai = find(&skeleton(SkeletonKind::Bandai));
    assert_eq!(bandai.map.joint(Bone::Hips), Some("Hips"));
    assert_eq!(bandai.map.joint(Bone::RightLowerArm), Some("LowerArm_R"));
    assert_eq!(bandai.map.joint(Bone::Chest), Some("Chest"));
    let cmu = find(&skeleton(SkeletonKind::Cmu));
    assert_eq!(cmu.map.joint(Bone::Spine), Some("Spine"));
    assert_eq!(cmu.map.joint(Bone::Chest), Some("Spine1"));
    assert_eq!(cmu.map.joint(Bone::LeftUpperArm), Some("LeftArm"));
    assert_eq!(cmu.map.joint(Bone::LeftUpperLeg), Some("LeftUpLeg"));
    let mixamo = find(&mixamo_like());
    assert_eq!(
        mixamo.map.joint(Bone::RightToes),
        Some("mixamorig:RightToeBase")
    );
    assert_eq!(
        mixamo.map.joint(Bone::LeftLowerArm),
        Some("mixamorig:LeftForeArm")
    );
}

fn renamed(mut bvh: Bvh, rename: impl Fn(usize, &Joint) -> String) -> Bvh {
    let names: Vec<String> = bvh
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| rename(i, j))
        .collect();
    for (j, n) in bvh.joints.iter_mut().zip(names) {
        j.name = n;
    }
    bvh
}

#[test]
fn the_asf_names_of_cmu_conversions_are_recognised() {
    let asf = [
        "root",
        "lhipjoint",
        "lfemur",
        "ltibia",
        "lfoot",
        "ltoes",
        "rhipjoint",
        "rfemur",
        "rtibia",
        "rfoot",
        "rtoes",
        "lowerback",
        "upperback",
        "thorax",
        "lowerneck",
        "head",
        "lclavicle",
        "lhumerus",
        "lradius",
        "lwrist",
        "rclavicle",
        "rhumerus",
        "rradius",
        "rwrist",
        "upperneck",
    ];
    let clip = renamed(skeleton(SkeletonKind::Cmu), |i, _| asf[i].to_string());
    let found = find(&clip);
    assert_eq!(found.unmapped_bones, Vec::<Bone>::new());
    assert_eq!(found.map.joint(Bone::Hips), Some("root"));
    assert_eq!(found.map.joint(Bone::Spine), Some("lowerback"));
    assert_eq!(found.map.joint(Bone::LeftUpperArm), Some("lhumerus"));
    assert_eq!(found.map.joint(Bone::LeftHand), Some("lwrist"));
}

#[test]
fn unknown_names_are_an_error_that_lists_the_bones_not_mapped() {
    let clip = renamed(skeleton(SkeletonKind::Bandai), |i, _| format!("bone{i:02}"));
    let Err(MapError::Incomplete { missing, unmapped }) = resolve(&clip, None) else {
        panic!("unknown names resolved");
    };
    assert_eq!(unmapped, Bone::ALL.to_vec());
    assert_eq!(missing.len(), 15);
    assert!(missing.iter().all(|b| b.is_required()));
    let message = resolve(&clip, None).unwrap_err().to_string();
    assert!(
        message.contains("hips, spine, head, leftUpperArm"),
        "{message}"
    );
}

#[test]
fn an_explicit_map_replaces_the_names_and_is_checked() {
    let clip = renamed(skeleton(SkeletonKind::Bandai), |i, _| format!("bone{i:02}"));
    let bandai = skeleton(SkeletonKind::Bandai);
    let given = HumanoidMap {
        bones: find(&bandai)
            .map
            .bones
            .iter()
            .map(|(&b, name)| (b, format!("bone{:02}", bandai.joint_index(name).unwrap())))
            .collect(),
    };
    let resolved = resolve(&clip, Some(&given)).unwrap();
    assert_eq!(resolved.index(Bone::LeftFoot), Some(16));
    assert_eq!(resolved.unmapped_joints, vec!["bone00".to_string()]);

    let mut wrong = given.clone();
    wrong.bones.insert(Bone::Head, "nobody".into());
    assert!(matches!(
        check(&clip, &wrong),
        Err(MapError::UnknownJoint {
            bone: Bone::Head,
            ..
        })
    ));
    let mut twice = given.clone();
    twice.bones.insert(Bone::Head, "bone16".into());
    assert!(matches!(
        check(&clip, &twice),
        Err(MapError::JointTwice { .. })
    ));
    let mut partial = given;
    partial.bones.remove(&Bone::LeftHand);
    partial.bones.remove(&Bone::LeftToes);
    let Err(MapError::Incomplete { missing, unmapped }) = resolve(&clip, Some(&partial)) else {
        panic!("a map without a hand resolved");
    };
    assert_eq!(missing, vec![Bone::LeftHand]);
    assert_eq!(unmapped, vec![Bone::LeftHand, Bone::LeftToes]);
}

#[test]
fn maps_are_plain_json_objects_from_bone_to_joint() {
    let map = find(&skeleton(SkeletonKind::Cmu)).map;
    let json = serde_json::to_value(&map).unwrap();
    assert_eq!(json["leftUpperLeg"], "LeftUpLeg");
    assert_eq!(json["hips"], "Hips");
    let back: HumanoidMap = serde_json::from_value(json).unwrap();
    assert_eq!(back, map);
    assert!(serde_json::from_str::<HumanoidMap>(r#"{"tail": "Tail"}"#).is_err());
}

#[test]
fn bone_names_and_children_agree_with_the_list() {
    for b in Bone::ALL {
        let json = serde_json::to_value(b).unwrap();
        assert_eq!(json, b.name());
        if let Some(c) = b.child() {
            assert!(
                Bone::ALL.iter().position(|&x| x == c) > Bone::ALL.iter().position(|&x| x == b)
            );
            assert_eq!(c.is_left(), b.is_left());
        }
    }
}
