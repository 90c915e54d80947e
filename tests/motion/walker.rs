//! The synthetic walker: skeletons, exact periodicity, root travel, style
//! shifts, noise, parameter errors, and the committed fixtures.

use motionsmith::domain::bvh::{self, Axis, BvhLimits, Channel};
use motionsmith::domain::motion::{self, find_channel, motion_root, root_position_channels};
use motionsmith::domain::synth::{
    SkeletonKind, StyleShift, SynthError, SynthMotion, WalkerParams, style_vector, walker,
};

use super::{ZXY6, angle_diff, walk};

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
    assert!(clip.joints.iter().all(|j| j.channels == ZXY6));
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

/// A Bandai speed (cm/s) on `skeleton`: the CMU-like legs are 0.18 as
/// long, and planted feet need strides the legs reach.
fn cmu_scaled(skeleton: SkeletonKind, bandai_speed: f64) -> f64 {
    match skeleton {
        SkeletonKind::Bandai => bandai_speed,
        SkeletonKind::Cmu => bandai_speed * 25.0 / 140.0,
    }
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
                speed: cmu_scaled(skeleton, 140.0),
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
            speed: cmu_scaled(skeleton, 123.0),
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
