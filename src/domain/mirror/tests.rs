use super::*;
use crate::domain::motion::world_positions;
use crate::domain::synth::{SkeletonKind, SynthMotion, WalkerParams, skeleton, walker};

fn names(bvh: &Bvh, pairs: &[(usize, usize)]) -> Vec<(String, String)> {
    pairs
        .iter()
        .map(|&(l, r)| (bvh.joints[l].name.clone(), bvh.joints[r].name.clone()))
        .collect()
}

fn skeleton_named(names: &[&str]) -> Bvh {
    let mut bvh = skeleton(SkeletonKind::Cmu);
    bvh.joints.truncate(1);
    for (i, n) in names.iter().enumerate() {
        let mut j = bvh.joints[0].clone();
        j.name = (*n).into();
        j.parent = Some(0);
        j.offset = [i as f64, 1.0, 0.0];
        j.channels.clear();
        bvh.joints.push(j);
    }
    bvh.values.clear();
    bvh.frames = 0;
    bvh
}

#[test]
fn pairs_are_found_in_every_naming_scheme_and_only_with_a_partner() {
    let bvh = skeleton_named(&[
        "lhumerus",
        "rhumerus",
        "lowerback",
        "mixamorig:LeftHandIndex1",
        "mixamorig:RightHandIndex1",
        "Shoulder_L",
        "Shoulder_R",
        "Bip01 L Thigh",
        "Bip01 R Thigh",
        "hand.r",
        "hand.l",
        "LThigh",
        "RThigh",
        "LeftEye",
    ]);
    let found = names(&bvh, &pairs_by_name(&bvh));
    let want = [
        ("lhumerus", "rhumerus"),
        ("mixamorig:LeftHandIndex1", "mixamorig:RightHandIndex1"),
        ("Shoulder_L", "Shoulder_R"),
        ("Bip01 L Thigh", "Bip01 R Thigh"),
        ("hand.l", "hand.r"),
        ("LThigh", "RThigh"),
    ];
    let mut want: Vec<(String, String)> = want
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    let mut found_sorted = found.clone();
    found_sorted.sort();
    want.sort();
    assert_eq!(found_sorted, want);
}

fn assert_world_mirrored(original: &Bvh, mirrored: &Bvh, report: &MirrorReport, tol: f64) {
    let partner = |j: usize| {
        let name = &original.joints[j].name;
        let other = report.pairs.iter().find_map(|(l, r)| {
            (l == name)
                .then_some(r)
                .or_else(|| (r == name).then_some(l))
        });
        other.map_or(j, |o| original.joint_index(o).unwrap())
    };
    let axis = report.axis.index();
    let (a, b) = (world_positions(original), world_positions(mirrored));
    let mut worst: f64 = 0.0;
    for (pa, pb) in a.iter().zip(&b) {
        for j in 0..original.joints.len() {
            let mut want = pa[partner(j)];
            want[axis] = -want[axis];
            for k in 0..3 {
                worst = worst.max((pb[j][k] - want[k]).abs());
            }
        }
    }
    assert!(worst <= tol, "worst world position error {worst}");
}

#[test]
fn a_bandai_walk_mirrors_in_world_space_and_back_bit_for_bit() {
    let walk = walker(&WalkerParams {
        frames: 64,
        noise_deg: 2.0,
        heading_deg: 30.0,
        ..WalkerParams::default()
    })
    .unwrap();
    let (mirrored, report) = mirror(&walk, &MirrorOptions::default()).unwrap();
    assert_eq!(report.pairs.len(), 8, "{:?}", report.pairs);
    assert_eq!(report.axis, Axis::X);
    assert!(report.unmatched.is_empty());
    // The synthetic skeleton has the Bandai offsets, whose left and right
    // bones point opposite ways along x, and whose hips and chest frames
    // are a quarter turn apart: half turns are needed.
    assert!(!report.turned_frames.is_empty());
    // The Bandai offsets are symmetric to about 0.04 cm.
    assert_world_mirrored(&walk, &mirrored, &report, 0.1);
    let (back, _) = mirror(&mirrored, &MirrorOptions::default()).unwrap();
    let worst = back
        .values
        .iter()
        .zip(&walk.values)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-9, "round trip off by {worst}");
}

#[test]
fn a_cmu_walk_mirrors_by_sign_flips_alone() {
    let walk = walker(&WalkerParams {
        frames: 130,
        noise_deg: 1.0,
        ..WalkerParams::cmu()
    })
    .unwrap();
    let (mirrored, report) = mirror(&walk, &MirrorOptions::default()).unwrap();
    assert!(
        report.turned_frames.is_empty(),
        "{:?}",
        report.turned_frames
    );
    assert_world_mirrored(&walk, &mirrored, &report, 1e-9);
    let (back, _) = mirror(&mirrored, &MirrorOptions::default()).unwrap();
    assert_eq!(back.values, walk.values);
}

#[test]
fn a_right_hand_wave_becomes_a_left_hand_wave() {
    let wave = walker(&WalkerParams {
        motion: SynthMotion::WaveRightHand,
        frames: 64,
        ..WalkerParams::default()
    })
    .unwrap();
    let (mirrored, _) = mirror(&wave, &MirrorOptions::default()).unwrap();
    let range = |b: &Bvh, joint: &str| {
        let j = b.joint_index(joint).unwrap();
        let first = b.channel_offsets()[j];
        (first..first + b.joints[j].channels.len())
            .filter(|&c| b.joints[j].channels[c - first].is_rotation())
            .map(|c| {
                let s = b.channel_series(c);
                s.iter().cloned().fold(f64::MIN, f64::max)
                    - s.iter().cloned().fold(f64::MAX, f64::min)
            })
            .sum::<f64>()
    };
    assert!(range(&wave, "UpperArm_R") > 10.0 * range(&wave, "UpperArm_L").max(1e-6));
    assert!(range(&mirrored, "UpperArm_L") > 10.0 * range(&mirrored, "UpperArm_R").max(1e-6));
    assert!((range(&mirrored, "UpperArm_L") - range(&wave, "UpperArm_R")).abs() < 1e-6);
}

#[test]
fn given_pairs_and_axis_are_checked() {
    let walk = walker(&WalkerParams {
        frames: 8,
        ..WalkerParams::default()
    })
    .unwrap();
    let pair = |a: &str, b: &str| Some(vec![(a.to_string(), b.to_string())]);
    let err = |o: MirrorOptions| mirror(&walk, &o).unwrap_err();
    assert_eq!(
        err(MirrorOptions {
            pairs: pair("Nope", "Hand_R"),
            axis: None
        }),
        MirrorError::UnknownJoint {
            name: "Nope".into()
        }
    );
    assert!(matches!(
        err(MirrorOptions {
            pairs: pair("Hand_L", "Hand_R"),
            axis: None
        }),
        MirrorError::ParentsDiffer { .. }
    ));
    assert!(matches!(
        err(MirrorOptions {
            pairs: pair("Hand_L", "Hand_L"),
            axis: None
        }),
        MirrorError::PairedTwice { .. }
    ));
    assert_eq!(
        err(MirrorOptions {
            pairs: Some(vec![]),
            axis: None
        }),
        MirrorError::NoSideways
    );
    // No pairs but a given axis: every joint reflected onto itself.
    let (_, report) = mirror(
        &walk,
        &MirrorOptions {
            pairs: Some(vec![]),
            axis: Some(Axis::Z),
        },
    )
    .unwrap();
    assert_eq!(report.unpaired.len(), walk.joints.len());
    assert_eq!(report.sideways, None);
}
