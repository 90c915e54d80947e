//! Real clips (with `MOTIONSMITH_DATA`): continuous Euler channels of the
//! same rotations, and plausible kinematics.

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::motion::rotation::{EulerOrder, joint_quaternions};
use motionsmith::domain::motion::{self, fk, motion_root, root_position_channels};

use crate::common::data::{clips_in, data_dir};

fn real_clips() -> Option<Vec<(String, Bvh)>> {
    let base = data_dir()?;
    let mut out = Vec::new();
    for sub in ["walk", "run", "wave-right-hand"] {
        for p in clips_in(&base.join(sub)) {
            let text = std::fs::read_to_string(&p).expect("clip readable");
            let clip = bvh::parse(&text, &BvhLimits::default()).expect("clip parses");
            out.push((p.display().to_string(), clip));
        }
    }
    Some(out)
}

#[test]
fn real_clips_have_continuous_euler_channels_of_the_same_rotations_and_plausible_kinematics() {
    let Some(clips) = real_clips() else { return };
    let (mut worst_rot, mut worst_step, mut worst_offset) = (0.0f64, 0.0f64, 0.0f64);
    let (mut min_toe, mut min_head, mut max_head) = (f64::MAX, f64::MAX, f64::MIN);
    for (name, clip) in &clips {
        let hips = clip.joint_index("Hips").unwrap();
        assert_eq!(motion_root(clip), hips, "{name}");
        let cont = motion::continuous_euler(clip);
        let as_clip = clip.with_columns(&cont);
        for (j, order, c) in motion::rotation_triples(clip) {
            let file = joint_quaternions(clip, j);
            let ours = joint_quaternions(&as_clip, j);
            for f in 0..clip.frames {
                worst_rot = worst_rot.max(file[f].angle_to(&ours[f]).to_degrees());
                if f > 0 {
                    let step: f64 = c
                        .iter()
                        .map(|&ci| (cont[ci][f] - cont[ci][f - 1]).powi(2))
                        .sum();
                    worst_step = worst_step.max(step.sqrt());
                }
            }
            assert_eq!(order, EulerOrder::Zxy);
        }
        let offsets = clip.channel_offsets();
        for (j, jt) in clip.joints.iter().enumerate().filter(|&(j, _)| j != hips) {
            for f in 0..clip.frames {
                for a in 0..3 {
                    worst_offset =
                        worst_offset.max((clip.value(f, offsets[j] + a) - jt.offset[a]).abs());
                }
            }
        }
        let world = fk::world_positions(clip);
        let pos = root_position_channels(clip);
        let toe = clip.joint_index("Toes_L").unwrap();
        let head = clip.joint_index("Head").unwrap();
        for (f, pose) in world.iter().enumerate() {
            for a in 0..3 {
                assert_eq!(pose[hips][a], clip.value(f, pos[a]));
            }
            min_toe = min_toe.min(pose[toe][1]);
            min_head = min_head.min(pose[head][1]);
            max_head = max_head.max(pose[head][1]);
        }
    }
    println!(
        "{} clips: worst rotation change {worst_rot:e} deg, largest continuous step {worst_step:.1} deg, \
         position channels off their offset by at most {worst_offset:e}; toe y >= {min_toe:.1}, head y {min_head:.1}..{max_head:.1}",
        clips.len()
    );
    assert!(worst_rot < 1e-9);
    // Near-gimbal spines turn up to ~90 degrees per frame in Euler terms.
    assert!(worst_step < 130.0);
    assert!(worst_offset < 1e-4, "position channels equal the offsets");
    assert!(
        min_toe > -2.0 && min_toe < 15.0,
        "feet reach the floor and not below"
    );
    assert!(
        min_head > 100.0 && max_head < 200.0,
        "heads at standing height"
    );
}
