//! Forward kinematics: offsets, the root, known rotations, bone lengths.

use motionsmith::domain::bvh::Bvh;
use motionsmith::domain::motion::rotation::joint_quaternions;
use motionsmith::domain::motion::{self, fk, motion_root, root_position_channels};
use motionsmith::domain::synth::WalkerParams;

use super::{ZXY6, joint, walk};

#[test]
fn zero_rotations_put_every_joint_at_its_cumulative_offset() {
    for base in [WalkerParams::default(), WalkerParams::cmu()] {
        let mut clip = walk(WalkerParams { frames: 10, ..base });
        for c in motion::rotation_channels(&clip) {
            clip.set_channel_series(c, &[0.0; 10]);
        }
        let offsets = clip.channel_offsets();
        let world = fk::world_positions(&clip);
        let ends = fk::end_site_positions(&clip);
        for f in 0..clip.frames {
            let mut expect: Vec<[f64; 3]> = Vec::new();
            for (j, jt) in clip.joints.iter().enumerate() {
                let mut local = jt.offset;
                for (i, ch) in jt.channels.iter().enumerate() {
                    if ch.is_position() {
                        local[ch.axis.index()] = clip.value(f, offsets[j] + i);
                    }
                }
                let base = jt.parent.map_or([0.0; 3], |p| expect[p]);
                expect.push([base[0] + local[0], base[1] + local[1], base[2] + local[2]]);
                for a in 0..3 {
                    assert!((world[f][j][a] - expect[j][a]).abs() < 1e-9);
                }
                if let Some(e) = jt.end_site {
                    let got = ends[f][j].unwrap();
                    for a in 0..3 {
                        assert!((got[a] - expect[j][a] - e[a]).abs() < 1e-9);
                    }
                }
            }
        }
    }
}

#[test]
fn the_walker_root_is_exactly_where_its_position_channels_say() {
    let clip = walk(WalkerParams {
        heading_deg: 180.0,
        noise_deg: 0.4,
        lead_in_frames: 10,
        ..Default::default()
    });
    let world = fk::world_positions(&clip);
    let root = motion_root(&clip);
    let pos = root_position_channels(&clip);
    for f in 0..clip.frames {
        for a in 0..3 {
            assert_eq!(world[f][root][a], clip.value(f, pos[a]));
        }
    }
}

#[test]
fn a_known_rotation_moves_a_child_where_expected() {
    let layout = Bvh {
        joints: vec![
            joint("Root", None, [0.0; 3], &ZXY6),
            joint("Child", Some(0), [2.0, 0.0, 0.0], &ZXY6[3..]),
        ],
        frame_time: 0.1,
        frames: 0,
        values: Vec::new(),
    };
    // Rows: root position, root (Z, X, Y), child (Z, X, Y).
    let cases: [([f64; 9], [f64; 3]); 3] = [
        (
            [1.0, 2.0, 3.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [1.0, 4.0, 3.0],
        ),
        (
            [0.0, 0.0, 0.0, 0.0, 0.0, 90.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, -2.0],
        ),
        (
            [0.0, 0.0, 0.0, 90.0, 90.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
        ),
    ];
    for (row, want) in cases {
        let clip = Bvh {
            frames: 1,
            values: row.to_vec(),
            ..layout.clone()
        };
        let got = fk::world_positions(&clip)[0][1];
        for a in 0..3 {
            assert!((got[a] - want[a]).abs() < 1e-12, "{row:?}: {got:?}");
        }
    }
}

#[test]
fn walker_bones_keep_their_lengths_and_agree_with_quaternion_composition() {
    let clip = walk(WalkerParams {
        noise_deg: 1.0,
        frames: 60,
        ..WalkerParams::cmu()
    });
    let world = fk::world_positions(&clip);
    let quats: Vec<_> = (0..clip.joints.len())
        .map(|j| joint_quaternions(&clip, j))
        .collect();
    for f in 0..clip.frames {
        let mut w = Vec::new();
        for (j, jt) in clip.joints.iter().enumerate() {
            let parent_w = jt
                .parent
                .map_or(nalgebra::UnitQuaternion::identity(), |p| w[p]);
            w.push(parent_w * quats[j][f]);
            if let Some(p) = jt.parent {
                let off = nalgebra::Vector3::from(jt.offset);
                let expect = parent_w * off;
                for a in 0..3 {
                    assert!((world[f][j][a] - world[f][p][a] - expect[a]).abs() < 1e-9);
                }
                let d = (0..3)
                    .map(|a| (world[f][j][a] - world[f][p][a]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!((d - off.norm()).abs() < 1e-9);
            }
        }
    }
}
