//! Oracle tests of the motion model and the synthetic walker.

// Clips are indexed by frame and channel together throughout.
#![allow(clippy::needless_range_loop)]

use motionsmith::domain::bvh::{self, Axis, BvhLimits, Channel};
use motionsmith::domain::motion::{self, find_channel, motion_root, root_position_channels};
use motionsmith::domain::synth::{
    SkeletonKind, StyleShift, SynthError, SynthMotion, WalkerParams, style_vector, walker,
};

fn angle_diff(a: f64, b: f64) -> f64 {
    motion::wrap_degrees(a - b).abs()
}

fn walk(params: WalkerParams) -> motionsmith::domain::bvh::Bvh {
    walker(&params).expect("valid walker parameters")
}

#[test]
fn walker_clips_parse_back_exactly_through_write_and_parse() {
    for params in [
        WalkerParams::default(),
        WalkerParams {
            noise_deg: 0.7,
            heading_deg: 180.0,
            lead_in_frames: 20,
            ..Default::default()
        },
        WalkerParams {
            motion: SynthMotion::Run,
            ..WalkerParams::cmu()
        },
    ] {
        let clip = walk(params);
        let back = bvh::parse(&bvh::write(&clip), &BvhLimits::default()).unwrap();
        assert_eq!(back, clip);
    }
}

#[test]
fn bandai_skeleton_has_the_real_names_and_six_zxy_channels_per_joint() {
    let clip = walk(WalkerParams::default());
    assert_eq!(clip.joints.len(), 22);
    assert_eq!(clip.joints[0].name, "joint_Root");
    for name in ["Hips", "Chest", "LowerArm_R", "Toes_L", "UpperLeg_R"] {
        assert!(clip.joint_index(name).is_some(), "{name}");
    }
    let want = [
        Channel::X_POSITION,
        Channel::Y_POSITION,
        Channel::Z_POSITION,
        Channel::Z_ROTATION,
        Channel::X_ROTATION,
        Channel::Y_ROTATION,
    ];
    assert!(clip.joints.iter().all(|j| j.channels == want));
    assert!((clip.frame_time - 1.0 / 30.0).abs() < 1e-15);
    assert_eq!(motion_root(&clip), 1, "Hips carries the translation");
}

#[test]
fn cmu_skeleton_has_a_six_channel_root_and_three_zyx_channels_elsewhere() {
    let clip = walk(WalkerParams::cmu());
    assert_eq!(clip.joints[0].channels.len(), 6);
    let zyx = [
        Channel::Z_ROTATION,
        Channel::Y_ROTATION,
        Channel::X_ROTATION,
    ];
    assert_eq!(clip.joints[0].channels[3..], zyx);
    assert!(clip.joints[1..].iter().all(|j| j.channels == zyx));
    assert!((clip.frame_time - 1.0 / 120.0).abs() < 1e-15);
}

/// Every rotation channel repeats after `shift` frames from `lead` on.
fn max_periodic_error(clip: &motionsmith::domain::bvh::Bvh, lead: usize, shift: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for c in motion::rotation_channels(clip) {
        for f in lead..clip.frames - shift {
            worst = worst.max(angle_diff(clip.value(f, c), clip.value(f + shift, c)));
        }
    }
    worst
}

#[test]
fn every_rotation_channel_is_exactly_periodic_with_the_period_asked_for() {
    for (period, shift) in [(30.0, 30), (25.5, 51), (37.0, 37)] {
        for skeleton in [SkeletonKind::Bandai, SkeletonKind::Cmu] {
            let clip = walk(WalkerParams {
                skeleton,
                period_frames: period,
                frames: 200,
                lead_in_frames: 12,
                heading_deg: 180.0,
                ..Default::default()
            });
            let err = max_periodic_error(&clip, 12, shift);
            assert!(err < 1e-9, "period {period}: error {err}");
            // Not periodic with half the period: the legs carry odd harmonics.
            let half = max_periodic_error(&clip, 12, (period / 2.0_f64).round() as usize);
            assert!(half > 5.0, "period {period}: half-period error only {half}");
        }
    }
}

#[test]
fn symmetric_legs_run_half_a_period_apart() {
    let clip = walk(WalkerParams {
        period_frames: 40.0,
        frames: 120,
        ..WalkerParams::cmu()
    });
    let l = find_channel(&clip, "LeftUpLeg", Channel::X_ROTATION).unwrap();
    let r = find_channel(&clip, "RightUpLeg", Channel::X_ROTATION).unwrap();
    for f in 0..100 {
        assert!(angle_diff(clip.value(f, l), clip.value(f + 20, r)) < 1e-9);
    }
    // The pair's sum repeats every half period.
    for f in 0..100 {
        let s0 = clip.value(f, l) + clip.value(f, r);
        let s1 = clip.value(f + 20, l) + clip.value(f + 20, r);
        assert!((s0 - s1).abs() < 1e-9);
    }
}

#[test]
fn the_root_advances_exactly_speed_times_time_along_its_heading() {
    for (skeleton, heading) in [
        (SkeletonKind::Bandai, 0.0),
        (SkeletonKind::Bandai, 180.0),
        (SkeletonKind::Cmu, 37.0),
    ] {
        let lead = 15;
        let p = WalkerParams {
            skeleton,
            heading_deg: heading,
            lead_in_frames: lead,
            speed: 123.0,
            fps: 30.0,
            origin: [5.0, -7.0],
            ..Default::default()
        };
        let clip = walk(p.clone());
        let pos = root_position_channels(&clip);
        assert_eq!(pos.len(), 3);
        let (s, c) = heading.to_radians().sin_cos();
        let x0 = clip.value(lead, pos[0]);
        let z0 = clip.value(lead, pos[2]);
        for f in lead..clip.frames {
            let along = (clip.value(f, pos[0]) - x0) * s + (clip.value(f, pos[2]) - z0) * c;
            let want = p.speed * (f - lead) as f64 / p.fps;
            assert!((along - want).abs() < 1e-9, "frame {f}: {along} vs {want}");
        }
        // During the lead-in the root starts still and accelerates smoothly.
        let fwd = |f: usize| clip.value(f, pos[0]) * s + clip.value(f, pos[2]) * c;
        let v0 = (fwd(1) - fwd(0)) * p.fps;
        assert!(v0.abs() < 0.05 * p.speed, "start speed {v0}");
        for f in 1..clip.frames - 1 {
            let acc = (fwd(f + 1) - 2.0 * fwd(f) + fwd(f - 1)) * p.fps;
            assert!(
                acc.abs() < 0.2 * p.speed,
                "frame {f}: velocity jumps by {acc}"
            );
        }
    }
}

#[test]
fn heading_180_puts_the_bandai_root_yaw_across_plus_minus_180() {
    let clip = walk(WalkerParams {
        heading_deg: 180.0,
        ..Default::default()
    });
    let yaw = find_channel(&clip, "Hips", Channel::Y_ROTATION).unwrap();
    let series = clip.channel_series(yaw);
    assert!(series.iter().any(|&v| v > 170.0) && series.iter().any(|&v| v < -170.0));
    assert!(series.iter().all(|&v| v > -180.0 && v <= 180.0));
    let mut unwrapped = series.clone();
    motion::unwrap_degrees(&mut unwrapped);
    assert!(unwrapped.windows(2).all(|w| (w[1] - w[0]).abs() < 20.0));
}

#[test]
fn style_shifts_move_exactly_their_channels_by_the_degrees_asked_for() {
    let styles = vec![
        StyleShift::new("Chest", Axis::X, 6.5),
        StyleShift::new("UpperLeg_L", Axis::Z, 10.0),
        StyleShift::new("Hips", Axis::Y, -4.0),
    ];
    for heading in [0.0, 180.0] {
        let base = WalkerParams {
            heading_deg: heading,
            noise_deg: 0.3,
            ..Default::default()
        };
        let plain = walk(base.clone());
        let styled = walk(WalkerParams {
            styles: styles.clone(),
            ..base
        });
        let direction = style_vector(SkeletonKind::Bandai, &styles).unwrap();
        let rot = motion::rotation_channels(&plain);
        for (i, &c) in rot.iter().enumerate() {
            for f in 0..plain.frames {
                let d = motion::wrap_degrees(styled.value(f, c) - plain.value(f, c));
                assert!(
                    (d - direction[i]).abs() < 1e-9,
                    "{}: {d}",
                    motion::channel_label(&plain, c)
                );
            }
        }
        assert_eq!(direction.iter().filter(|&&d| d != 0.0).count(), 3);
    }
}

#[test]
fn waving_moves_only_the_right_arm() {
    let clip = walk(WalkerParams {
        motion: SynthMotion::WaveRightHand,
        frames: 90,
        ..Default::default()
    });
    let layout = clip.channel_layout();
    for (c, &(j, _)) in layout.iter().enumerate() {
        let s = clip.channel_series(c);
        let range =
            s.iter().cloned().fold(f64::MIN, f64::max) - s.iter().cloned().fold(f64::MAX, f64::min);
        let name = clip.joints[j].name.as_str();
        let arm = ["Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R"].contains(&name);
        if !arm {
            assert_eq!(range, 0.0, "{}", motion::channel_label(&clip, c));
        }
    }
    let elbow = find_channel(&clip, "LowerArm_R", Channel::X_ROTATION).unwrap();
    let s = clip.channel_series(elbow);
    let range =
        s.iter().cloned().fold(f64::MIN, f64::max) - s.iter().cloned().fold(f64::MAX, f64::min);
    assert!(range > 30.0, "elbow range {range}");
}

#[test]
fn same_seed_gives_the_same_clip_and_noise_has_the_asked_spread() {
    let p = WalkerParams {
        noise_deg: 0.5,
        frames: 600,
        ..Default::default()
    };
    assert_eq!(walk(p.clone()), walk(p.clone()));
    let other = walk(WalkerParams {
        seed: 2,
        ..p.clone()
    });
    let clean = walk(WalkerParams {
        noise_deg: 0.0,
        ..p.clone()
    });
    assert_ne!(other, walk(p.clone()));
    let noisy = walk(p);
    let c = find_channel(&clean, "Chest", Channel::X_ROTATION).unwrap();
    let diffs: Vec<f64> = (0..clean.frames)
        .map(|f| motion::wrap_degrees(noisy.value(f, c) - clean.value(f, c)))
        .collect();
    let sd = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!((sd - 0.5).abs() < 0.06, "noise sd {sd}");
}

#[test]
fn invalid_walker_parameters_are_errors_not_panics() {
    let bad = [
        WalkerParams {
            period_frames: 0.0,
            ..Default::default()
        },
        WalkerParams {
            fps: f64::NAN,
            ..Default::default()
        },
        WalkerParams {
            lead_in_frames: 500,
            ..Default::default()
        },
        WalkerParams {
            frames: usize::MAX,
            ..Default::default()
        },
        WalkerParams {
            styles: vec![StyleShift::new("Tail", Axis::X, 1.0)],
            ..Default::default()
        },
    ];
    for p in bad {
        assert!(walker(&p).is_err(), "{p:?}");
    }
    let unknown = WalkerParams {
        styles: vec![StyleShift::new("Tail", Axis::X, 1.0)],
        ..Default::default()
    };
    assert!(matches!(
        walker(&unknown),
        Err(SynthError::UnknownStyleChannel { .. })
    ));
}

// ---- channels, unwrapping and alignment ----

use motionsmith::domain::bvh::{Bvh, Joint};
use motionsmith::domain::motion::rotation::{EulerOrder, euler_twin, joint_quaternions};
use motionsmith::domain::motion::{ResampleMethod, fk, resample, resample_cycle};

const ZXY6: [Channel; 6] = [
    Channel::X_POSITION,
    Channel::Y_POSITION,
    Channel::Z_POSITION,
    Channel::Z_ROTATION,
    Channel::X_ROTATION,
    Channel::Y_ROTATION,
];

fn joint(name: &str, parent: Option<usize>, offset: [f64; 3], channels: &[Channel]) -> Joint {
    Joint {
        name: name.to_string(),
        parent,
        offset,
        channels: channels.to_vec(),
        end_site: None,
    }
}

/// A one-joint clip whose channels are the given columns.
fn clip_from(columns: &[Vec<f64>]) -> Bvh {
    let layout = Bvh {
        joints: vec![joint("Hips", None, [0.0; 3], &ZXY6)],
        frame_time: 1.0 / 30.0,
        frames: 0,
        values: Vec::new(),
    };
    layout.with_columns(columns)
}

#[test]
fn a_channel_crossing_180_many_times_unwraps_without_jumps_and_rewraps_inside_the_file_range() {
    let n = 400;
    let truth: Vec<f64> = (0..n)
        .map(|f| {
            let t = f as f64;
            170.0 + 7.0 * t + 60.0 * (t / 9.0).sin()
        })
        .collect();
    let wrapped: Vec<f64> = truth.iter().map(|&v| motion::wrap_degrees(v)).collect();
    let zeros = vec![0.0; n];
    let mut cols = vec![
        zeros.clone(),
        zeros.clone(),
        zeros.clone(),
        zeros.clone(),
        zeros,
        wrapped.clone(),
    ];
    cols[0] = (0..n).map(|f| f as f64 * 1000.0).collect();
    let clip = clip_from(&cols);
    let crossings = wrapped
        .windows(2)
        .filter(|w| (w[1] - w[0]).abs() > 180.0)
        .count();
    assert!(crossings > 5, "only {crossings} crossings");
    let mut un = motion::unwrapped_columns(&clip);
    assert!(un[5].windows(2).all(|w| (w[1] - w[0]).abs() <= 180.0));
    let k = (un[5][0] - truth[0]) / 360.0;
    assert!((k - k.round()).abs() < 1e-12);
    for f in 0..n {
        assert!((un[5][f] - truth[f] - 360.0 * k.round()).abs() < 1e-9);
    }
    // Position columns are untouched even though they grow by 1000 a frame.
    assert_eq!(un[0], cols[0]);
    motion::rewrap_columns(&clip, &mut un);
    for f in 0..n {
        assert!(un[5][f] > -180.0 && un[5][f] <= 180.0);
        assert!(angle_diff(un[5][f], wrapped[f]) < 1e-9);
    }
    assert_eq!(un[0], cols[0]);
}

#[test]
fn clips_on_different_360_branches_and_euler_twins_are_aligned_to_the_first() {
    let p = WalkerParams {
        noise_deg: 0.3,
        ..Default::default()
    };
    let clip = walk(p);
    let reference = motion::continuous_euler(&clip);
    let mut other = reference.clone();
    let leg = [
        find_channel(&clip, "UpperLeg_L", Channel::Z_ROTATION).unwrap(),
        find_channel(&clip, "UpperLeg_L", Channel::X_ROTATION).unwrap(),
        find_channel(&clip, "UpperLeg_L", Channel::Y_ROTATION).unwrap(),
    ];
    // Put the leg on its twin triple, and other channels on other branches.
    for f in 0..clip.frames {
        let t = euler_twin([other[leg[0]][f], other[leg[1]][f], other[leg[2]][f]]);
        for i in 0..3 {
            other[leg[i]][f] = t[i] + 360.0;
        }
    }
    let chest = find_channel(&clip, "Chest", Channel::Y_ROTATION).unwrap();
    let hips = find_channel(&clip, "Hips", Channel::Z_ROTATION).unwrap();
    other[chest].iter_mut().for_each(|v| *v += 720.0);
    other[hips].iter_mut().for_each(|v| *v -= 360.0);
    let mut clips = vec![reference.clone(), other];
    motion::align_clips(&clip, &mut clips);
    for c in 0..reference.len() {
        for f in 0..clip.frames {
            assert!(
                (clips[1][c][f] - reference[c][f]).abs() < 1e-9,
                "{}",
                motion::channel_label(&clip, c)
            );
        }
    }
    let mut s = vec![400.0, 410.0, 390.0];
    motion::align_branch(&mut s, 30.0);
    assert_eq!(s, vec![40.0, 50.0, 30.0]);
}

#[test]
fn continuous_euler_removes_a_mid_clip_twin_flip() {
    let clip = walk(WalkerParams {
        noise_deg: 0.2,
        ..Default::default()
    });
    let smooth = motion::continuous_euler(&clip);
    let c: Vec<usize> = [
        Channel::Z_ROTATION,
        Channel::X_ROTATION,
        Channel::Y_ROTATION,
    ]
    .iter()
    .map(|&ch| find_channel(&clip, "Foot_R", ch).unwrap())
    .collect();
    let mut flipped = clip.clone();
    for f in 60..clip.frames {
        let t = euler_twin([
            clip.value(f, c[0]),
            clip.value(f, c[1]),
            clip.value(f, c[2]),
        ]);
        for i in 0..3 {
            flipped.frame_mut(f)[c[i]] = motion::wrap_degrees(t[i]);
        }
    }
    let range = |s: &[f64]| {
        s.iter().cloned().fold(f64::MIN, f64::max) - s.iter().cloned().fold(f64::MAX, f64::min)
    };
    let plain = motion::unwrapped_columns(&flipped);
    assert!(
        range(&plain[c[1]]) > 100.0,
        "the flip shows in the plain unwrap"
    );
    let fixed = motion::continuous_euler(&flipped);
    for col in &c {
        for f in 0..clip.frames {
            assert!((fixed[*col][f] - smooth[*col][f]).abs() < 1e-9);
        }
        assert!(fixed[*col].windows(2).all(|w| (w[1] - w[0]).abs() < 30.0));
    }
}

// ---- resampling ----

fn cubic(t: f64, a: f64) -> f64 {
    a + 0.8 * t - 0.03 * t * t + 0.0004 * t * t * t
}

#[test]
fn cubic_resampling_reproduces_a_cubic_signal_exactly_and_keeps_the_span() {
    let n = 50;
    let cols: Vec<Vec<f64>> = (0..6)
        .map(|c| {
            (0..n)
                .map(|f| cubic(f as f64, c as f64 * 3.0 - 40.0))
                .collect()
        })
        .collect();
    let clip = clip_from(&cols);
    for frames in [2usize, 17, 50, 97, 301] {
        let out = resample(&clip, frames, ResampleMethod::Cubic).unwrap();
        assert_eq!(out.frames, frames);
        let span = (n - 1) as f64 * clip.frame_time;
        assert!(((frames - 1) as f64 * out.frame_time - span).abs() < 1e-12);
        for k in 0..frames {
            let t = (k * (n - 1)) as f64 / (frames - 1) as f64;
            for c in 0..6 {
                let want = cubic(t, c as f64 * 3.0 - 40.0);
                assert!(
                    (out.value(k, c) - want).abs() < 1e-9,
                    "frames {frames} k {k} c {c}"
                );
            }
        }
        assert_eq!(out.frame(0), clip.frame(0));
    }
}

#[test]
fn resampling_to_the_same_length_is_the_identity() {
    let clip = walk(WalkerParams {
        noise_deg: 0.5,
        heading_deg: 180.0,
        ..Default::default()
    });
    for method in [ResampleMethod::Cubic, ResampleMethod::Slerp] {
        for out in [
            resample(&clip, clip.frames, method).unwrap(),
            resample_cycle(&clip, clip.frames, method).unwrap(),
        ] {
            assert_eq!(out.frames, clip.frames);
            assert!((out.frame_time - clip.frame_time).abs() < 1e-15);
            for (a, b) in out.values.iter().zip(&clip.values) {
                assert!(
                    angle_diff(*a, *b) < 1e-9 || (a - b).abs() < 1e-9,
                    "{a} vs {b}"
                );
            }
        }
    }
}

/// Largest channel difference (angles modulo 360) between two clips.
fn max_channel_error(a: &Bvh, b: &Bvh) -> (f64, f64) {
    let rot = motion::rotation_channels(a);
    let (mut r, mut p): (f64, f64) = (0.0, 0.0);
    for f in 0..a.frames.min(b.frames) {
        for c in 0..a.channel_count() {
            if rot.contains(&c) {
                r = r.max(angle_diff(a.value(f, c), b.value(f, c)));
            } else {
                p = p.max((a.value(f, c) - b.value(f, c)).abs());
            }
        }
    }
    (r, p)
}

#[test]
fn resampling_a_walker_matches_the_walker_generated_at_the_new_rate() {
    let base = WalkerParams {
        heading_deg: 180.0,
        period_frames: 40.0,
        frames: 121,
        ..Default::default()
    };
    let clip = walk(base.clone());
    // 121 frames at 30 fps -> 241 frames at 60 fps over the same span.
    let fine = walk(WalkerParams {
        period_frames: 80.0,
        frames: 241,
        fps: 60.0,
        ..base.clone()
    });
    let cubic = resample(&clip, 241, ResampleMethod::Cubic).unwrap();
    let (r, p) = max_channel_error(&cubic, &fine);
    assert!(r < 0.05 && p < 0.01, "cubic: rotation {r}, position {p}");
    assert!((cubic.frame_time - fine.frame_time).abs() < 1e-15);
    let slerp = resample(&clip, 241, ResampleMethod::Slerp).unwrap();
    let (r, p) = max_channel_error(&slerp, &fine);
    assert!(r < 1.5 && p < 0.01, "slerp: rotation {r}, position {p}");

    // One period (40 frames) resampled as a cycle to 64 frames.
    let cycle = clip.slice_frames(0, 40);
    let want = walk(WalkerParams {
        period_frames: 64.0,
        frames: 64,
        fps: 48.0,
        ..base
    });
    let cubic = resample_cycle(&cycle, 64, ResampleMethod::Cubic).unwrap();
    let (r, p) = max_channel_error(&cubic, &want);
    assert!(
        r < 0.05 && p < 0.01,
        "cycle cubic: rotation {r}, position {p}"
    );
    assert!((cubic.frame_time - want.frame_time).abs() < 1e-15);
    let slerp = resample_cycle(&cycle, 64, ResampleMethod::Slerp).unwrap();
    let (r, _) = max_channel_error(&slerp, &want);
    assert!(r < 1.5, "cycle slerp: rotation {r}");
}

#[test]
fn resampling_refuses_empty_clips_and_zero_frames() {
    let clip = walk(WalkerParams::default());
    assert!(resample(&clip, 0, ResampleMethod::Cubic).is_err());
    assert!(resample_cycle(&clip.slice_frames(0, 0), 10, ResampleMethod::Slerp).is_err());
    let one = resample(&clip.slice_frames(3, 4), 5, ResampleMethod::Cubic).unwrap();
    assert!(
        one.values
            .chunks(one.channel_count())
            .all(|row| row == clip.frame(3))
    );
}

// ---- forward kinematics ----

#[test]
fn zero_rotations_put_every_joint_at_its_cumulative_offset() {
    for kind in [SkeletonKind::Bandai, SkeletonKind::Cmu] {
        let mut clip = walk(WalkerParams {
            skeleton: kind,
            frames: 10,
            ..Default::default()
        });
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
        skeleton: SkeletonKind::Cmu,
        noise_deg: 1.0,
        frames: 60,
        ..Default::default()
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

#[test]
fn committed_fixtures_equal_what_the_generator_writes() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    for (name, params) in motionsmith::domain::synth::fixtures() {
        let committed = std::fs::read_to_string(dir.join(name)).expect("fixture present");
        let fresh = bvh::write(&walker(&params).unwrap());
        assert!(
            committed == fresh,
            "{name} is stale: run `cargo run --example gen_fixtures`"
        );
    }
}

// ---- real data ----

fn real_clips() -> Option<Vec<(String, Bvh)>> {
    let Some(root) = std::env::var_os("MOTIONSMITH_DATA") else {
        println!("skipped: MOTIONSMITH_DATA not set");
        return None;
    };
    let base = std::path::Path::new(&root).join("bandai-namco-2");
    let mut out = Vec::new();
    for sub in ["walk", "run", "wave-right-hand"] {
        let mut paths: Vec<_> = std::fs::read_dir(base.join(sub))
            .expect("data folder readable")
            .map(|e| e.expect("dir entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
            .collect();
        paths.sort();
        for p in paths {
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

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn unwrapping_a_wrapped_walk_of_small_steps_recovers_it_up_to_one_turn_count(
            start in -1000.0f64..1000.0,
            steps in proptest::collection::vec(-179.0f64..179.0, 1..200),
        ) {
            let mut truth = vec![start];
            for s in &steps {
                let last = *truth.last().unwrap();
                truth.push(last + s);
            }
            let mut series: Vec<f64> = truth.iter().map(|&v| motion::wrap_degrees(v)).collect();
            prop_assert!(series.iter().all(|&v| v > -180.0 && v <= 180.0));
            motion::unwrap_degrees(&mut series);
            let k = ((series[0] - truth[0]) / 360.0).round();
            for (u, t) in series.iter().zip(&truth) {
                prop_assert!((u - t - 360.0 * k).abs() < 1e-9);
            }
        }

        #[test]
        fn align_branch_undoes_any_whole_turn_shift(
            values in proptest::collection::vec(-170.0f64..170.0, 1..50),
            turns in -5i32..6,
        ) {
            let reference = motion::mean(&values);
            let mut shifted: Vec<f64> = values.iter().map(|v| v + 360.0 * turns as f64).collect();
            motion::align_branch(&mut shifted, reference);
            for (a, b) in shifted.iter().zip(&values) {
                prop_assert!((a - b).abs() < 1e-9);
            }
        }

        #[test]
        fn cubic_resampling_is_exact_for_random_cubics(
            c in proptest::array::uniform4(-2.0f64..2.0),
            n in 4usize..60,
            frames in 2usize..120,
        ) {
            let poly = |t: f64| c[0] + c[1] * t + c[2] * t * t / 10.0 + c[3] * t * t * t / 1000.0;
            let col: Vec<f64> = (0..n).map(|f| poly(f as f64)).collect();
            let out = motion::resample::Spline::open(&col);
            for k in 0..frames {
                let t = (k * (n - 1)) as f64 / (frames - 1) as f64;
                prop_assert!((out.eval(t) - poly(t)).abs() < 1e-9 * (1.0 + poly(t).abs()));
            }
        }
    }
}
