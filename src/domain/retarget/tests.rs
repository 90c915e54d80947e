use nalgebra::Vector3;

use super::*;
use crate::domain::humanoid::{self, ResolvedMap};
use crate::domain::motion::fk::world_positions;
use crate::domain::synth::{self, SkeletonKind, WalkerParams, walker};

/// Per frame, per bone with a mapped child on both maps, the world unit
/// direction from the bone's joint to its child's joint.
fn directions(
    clip: &Bvh,
    map: &ResolvedMap,
    other: &ResolvedMap,
) -> Vec<Vec<(Bone, Vector3<f64>)>> {
    world_positions(clip)
        .iter()
        .map(|frame| {
            Bone::ALL
                .into_iter()
                .filter_map(|b| {
                    let c = b.child()?;
                    other.index(b)?;
                    other.index(c)?;
                    let (j, k) = (map.index(b)?, map.index(c)?);
                    let d = Vector3::from(frame[k]) - Vector3::from(frame[j]);
                    Some((b, d.normalize()))
                })
                .collect()
        })
        .collect()
}

/// The angle (degrees) between each mapped bone's direction on `a` and on
/// `b`, every bone of every frame.
fn angles_deg(a: &Bvh, am: &ResolvedMap, b: &Bvh, bm: &ResolvedMap) -> Vec<f64> {
    let da = directions(a, am, bm);
    let db = directions(b, bm, am);
    assert_eq!(da.len(), db.len());
    assert!(da[0].len() >= 12, "only {} bones compared", da[0].len());
    da.iter()
        .zip(&db)
        .flat_map(|(x, y)| {
            x.iter().zip(y).map(|((bx, vx), (by, vy))| {
                assert_eq!(bx, by);
                vx.dot(vy).clamp(-1.0, 1.0).acos().to_degrees()
            })
        })
        .collect()
}

fn largest_angle_deg(a: &Bvh, am: &ResolvedMap, b: &Bvh, bm: &ResolvedMap) -> f64 {
    angles_deg(a, am, b, bm).into_iter().fold(0.0, f64::max)
}

fn run(source: &Bvh, target: &Bvh, o: &RetargetOptions) -> (Bvh, RetargetReport) {
    retarget(
        source,
        &humanoid::find(source),
        target,
        &humanoid::find(target),
        o,
    )
    .unwrap()
}

fn cmu_rest() -> Bvh {
    walker(&WalkerParams {
        frames: 1,
        ..WalkerParams::cmu()
    })
    .unwrap()
}

fn bandai_rest() -> Bvh {
    walker(&WalkerParams {
        frames: 1,
        seed: 3,
        ..WalkerParams::default()
    })
    .unwrap()
}

/// The most foot locking may turn a bone from the source's direction
/// (issue 14: 5 degrees; measured, the feet following the source's: 2.23
/// on the CMU-like, 2.41 on the Mixamo-like, a median of 0 over all bones
/// and frames).
const LOCKED_MAX_DEG: f64 = 5.0;

#[test]
fn one_way_every_mapped_bone_points_where_the_sources_points() {
    let source = walker(&WalkerParams {
        noise_deg: 0.5,
        ..WalkerParams::default()
    })
    .unwrap();
    for (target, rest) in [
        (cmu_rest(), RestPose::FirstFrame),
        (synth::mixamo_like(), RestPose::FirstFrame),
        (synth::mixamo_like(), RestPose::A),
        (cmu_rest(), RestPose::T),
    ] {
        let (out, report) = run(
            &source,
            &target,
            &RetargetOptions {
                rest,
                foot_lock: None,
                source_rest: None,
            },
        );
        assert_eq!(report.transferred.len(), 21);
        let worst = largest_angle_deg(
            &source,
            &humanoid::find(&source),
            &out,
            &humanoid::find(&out),
        );
        assert!(
            worst < 1e-4,
            "{rest:?} on {}: {worst} degrees",
            target.joints[1].name
        );
        // Foot locking bends the legs to pin the feet of other proportions;
        // it never touches the rest.
        let (locked, _) = run(&source, &target, &RetargetOptions::locked(rest));
        let mut turned = angles_deg(
            &source,
            &humanoid::find(&source),
            &locked,
            &humanoid::find(&locked),
        );
        turned.sort_by(f64::total_cmp);
        let (median, worst) = (turned[turned.len() / 2], turned[turned.len() - 1]);
        eprintln!(
            "locked on {}: median {median:.3} max {worst:.2} degrees",
            target.joints[1].name
        );
        assert!(worst < LOCKED_MAX_DEG, "locked: {worst} degrees");
    }
}

#[test]
fn bandai_to_cmu_and_back_returns_every_bone_within_a_degree() {
    let source = walker(&WalkerParams {
        heading_deg: 130.0,
        noise_deg: 0.3,
        ..WalkerParams::default()
    })
    .unwrap();
    let (cmu, _) = run(&source, &cmu_rest(), &RetargetOptions::default());
    let (back, report) = run(&cmu, &bandai_rest(), &RetargetOptions::default());
    assert_eq!(back.joints, source.joints);
    let worst = largest_angle_deg(
        &source,
        &humanoid::find(&source),
        &back,
        &humanoid::find(&back),
    );
    assert!(worst < 1e-4, "{worst} degrees");
    // The root comes back where it was: scale there and back is 1.
    assert!((report.scale * humanoid_scale(&source) - 1.0).abs() < 1e-9);
    let hips = source.joint_index("Hips").unwrap();
    let (a, b) = (world_positions(&source), world_positions(&back));
    for f in 0..source.frames {
        let d = (Vector3::from(a[f][hips]) - Vector3::from(b[f][hips])).norm();
        assert!(d < 1e-6, "frame {f}: hips {d} cm off");
    }
}

fn humanoid_scale(bandai: &Bvh) -> f64 {
    run(bandai, &cmu_rest(), &RetargetOptions::default())
        .1
        .scale
}

#[test]
fn the_root_travels_and_bobs_scaled_by_leg_length() {
    let source = walker(&WalkerParams::default()).unwrap();
    let target = synth::mixamo_like();
    let (out, report) = run(&source, &target, &RetargetOptions::default());
    assert!(
        (report.source_leg_length - 80.07).abs() < 0.1,
        "{}",
        report.source_leg_length
    );
    assert!(
        (report.target_leg_length - 87.0).abs() < 0.1,
        "{}",
        report.target_leg_length
    );
    let (a, b) = (world_positions(&source), world_positions(&out));
    let (sh, th) = (source.joint_index("Hips").unwrap(), 0);
    for f in 0..source.frames {
        let want = Vector3::from(a[f][sh]) * report.scale;
        assert!((Vector3::from(b[f][th]) - want).norm() < 1e-9);
    }
    assert_eq!(out.frame_time, source.frame_time);
}

#[test]
fn unmapped_target_joints_keep_their_rest_rotation() {
    let source = walker(&WalkerParams::default()).unwrap();
    let target = cmu_rest();
    let (out, report) = run(&source, &target, &RetargetOptions::default());
    assert_eq!(
        report.rest_joints,
        ["LHipJoint", "RHipJoint", "LowerBack", "Neck1"]
    );
    let offsets = target.channel_offsets();
    for name in &report.rest_joints {
        let j = target.joint_index(name).unwrap();
        for c in offsets[j]..offsets[j] + target.joints[j].channels.len() {
            for f in 0..out.frames {
                assert_eq!(out.value(f, c), target.value(0, c), "{name}");
            }
        }
    }
}

#[test]
fn foot_locking_keeps_the_targets_feet_planted() {
    let source = walker(&WalkerParams::default()).unwrap();
    let (out, report) = run(
        &source,
        &synth::mixamo_like(),
        &RetargetOptions::locked(RestPose::FirstFrame),
    );
    let lock = report.foot_lock.unwrap();
    assert!(lock.pinned_frames > 100, "{}", lock.pinned_frames);
    assert!(lock.after.slide_per_contact_frame <= lock.before.slide_per_contact_frame + 1e-9);
    assert!(
        lock.after.slide_per_contact_frame < 0.05,
        "{:?}",
        lock.after
    );
    assert_eq!(out.frames, source.frames);
}

#[test]
fn a_t_rest_pose_straightens_the_arms_of_a_walking_first_frame() {
    let target = cmu_rest();
    let map = humanoid::find(&target);
    let offsets = target.channel_offsets();
    let mut row = target.frame(0).to_vec();
    rest::pose_rest(&target, &map, &offsets, RestPose::T, &mut row);
    let mut clip = target.slice_frames(0, 1);
    clip.values = row;
    let at = world_positions(&clip);
    let p = |b: Bone| Vector3::from(at[0][map.index(b).unwrap()]);
    let arm = (p(Bone::LeftHand) - p(Bone::LeftUpperArm)).normalize();
    assert!((arm - Vector3::x()).norm() < 1e-6, "{arm:?}");
    let leg = (p(Bone::RightFoot) - p(Bone::RightUpperLeg)).normalize();
    assert!((leg + Vector3::y()).norm() < 1e-6, "{leg:?}");
}

#[test]
fn targets_without_frames_or_channels_are_errors() {
    let source = walker(&WalkerParams::default()).unwrap();
    let empty = crate::domain::synth::skeleton(SkeletonKind::Cmu);
    let map = humanoid::find(&empty);
    let err = retarget(
        &source,
        &humanoid::find(&source),
        &empty,
        &map,
        &RetargetOptions::default(),
    );
    assert_eq!(err.unwrap_err(), RetargetError::EmptyTarget);
    let mut target = cmu_rest();
    let knee = target.joint_index("LeftLeg").unwrap();
    let offsets = target.channel_offsets();
    let cc = target.channel_count();
    target.joints[knee].channels.pop();
    target.values.remove(offsets[knee] + 2);
    assert_eq!(target.values.len(), cc - 1);
    let err = retarget(
        &source,
        &humanoid::find(&source),
        &target,
        &humanoid::find(&target),
        &RetargetOptions::default(),
    );
    assert!(matches!(
        err,
        Err(RetargetError::NoRotationChannels {
            bone: Bone::LeftLowerLeg,
            ..
        })
    ));
}

/// Largest angle (degrees) between the local rotations of the joints both
/// clips' maps name, over every frame.
fn largest_local_turn_deg(a: &Bvh, b: &Bvh) -> f64 {
    use crate::domain::motion::rotation::{joint_quaternions, rotation_distance_deg};
    let map = humanoid::find(a);
    Bone::ALL
        .into_iter()
        .filter_map(|bone| map.index(bone))
        .flat_map(|j| {
            let (qa, qb) = (joint_quaternions(a, j), joint_quaternions(b, j));
            qa.into_iter()
                .zip(qb)
                .map(|(x, y)| rotation_distance_deg(&x, &y))
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max)
}

#[test]
fn away_and_back_with_each_skeletons_own_rest_returns_every_rotation() {
    // A walker whose first frame is mid-stride, unlike its rest clip's.
    let source = walker(&WalkerParams {
        noise_deg: 2.0,
        phase: 0.3,
        ..WalkerParams::default()
    })
    .unwrap();
    let bandai_rest = bandai_rest();
    let mixamo = synth::mixamo_like();
    let there = RetargetOptions {
        source_rest: Some(bandai_rest.frame(0).to_vec()),
        ..RetargetOptions::default()
    };
    let (away, _) = run(&source, &mixamo, &there);
    let back_options = RetargetOptions {
        source_rest: Some(mixamo.frame(0).to_vec()),
        ..RetargetOptions::default()
    };
    let (back, _) = run(&away, &bandai_rest, &back_options);
    let turn = largest_local_turn_deg(&source, &back);
    assert!(turn < 1e-6, "{turn} degrees");
    // Reading the rolls in motion frames instead turns bones about their
    // own axes: the cause of the scores that moved after a round trip.
    let (away, _) = run(&source, &mixamo, &RetargetOptions::default());
    let (back, _) = run(&away, &bandai_rest, &RetargetOptions::default());
    let turn = largest_local_turn_deg(&source, &back);
    assert!(turn > 1.0, "{turn} degrees");
}

#[test]
fn a_source_rest_of_the_wrong_length_is_an_error() {
    let source = walker(&WalkerParams::default()).unwrap();
    let o = RetargetOptions {
        source_rest: Some(vec![0.0; 5]),
        ..RetargetOptions::default()
    };
    let err = retarget(
        &source,
        &humanoid::find(&source),
        &synth::mixamo_like(),
        &humanoid::find(&synth::mixamo_like()),
        &o,
    );
    assert_eq!(
        err.unwrap_err(),
        RetargetError::SourceRestLength {
            expected: source.channel_count(),
            found: 5
        }
    );
}

#[test]
fn foot_paths_come_one_per_frame_or_the_lock_refuses_them() {
    let source = walker(&WalkerParams::default()).unwrap();
    let target = synth::mixamo_like();
    let (out, report) = run(&source, &target, &RetargetOptions::default());
    let map = humanoid::find(&out);
    let feet = FeetSpec {
        left: map.map.joint(Bone::LeftFoot).map(str::to_string),
        right: map.map.joint(Bone::RightFoot).map(str::to_string),
    };
    let mut paths =
        source_feet_on_target(&source, &humanoid::find(&source), &out, &feet, report.scale)
            .unwrap();
    // The ankle path is the source's scaled by the root's ratio.
    let source_feet = contact::foot_tracks(&source, &contact::FeetSpec::default()).unwrap();
    let a = Vector3::from(source_feet.points[0][0][7]) * report.scale;
    assert!((Vector3::from(paths[0][0][7]) - a).norm() < 1e-9);
    let o = FootLockOptions::default();
    assert!(contact::foot_lock_following(&out, &feet, None, None, &o, &paths).is_ok());
    paths[1][1].pop();
    let e = contact::foot_lock_following(&out, &feet, None, None, &o, &paths).unwrap_err();
    assert!(
        matches!(e, ContactError::InvalidOption { name: "paths", .. }),
        "{e}"
    );
}
