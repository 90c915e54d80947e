//! Edit tests on the synthetic walker (known period, speed and heading).

use super::*;
use crate::domain::bvh::{Axis, Bvh};
use crate::domain::motion::{find_channel, motion_root, rotation_channels, unwrapped_columns};
use crate::domain::synth::{FootModel, StyleShift, SynthMotion, WalkerParams, walker};

fn walk(frames: usize, period: f64) -> Bvh {
    walker(&WalkerParams {
        frames,
        period_frames: period,
        heading_deg: 180.0, // the root yaw crosses +-180
        ..WalkerParams::default()
    })
    .unwrap()
}

fn root_z(bvh: &Bvh) -> usize {
    find_channel(bvh, "Hips", crate::domain::bvh::Channel::Z_POSITION).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Fraction of moving rotation channels whose step into `frame` is at most
/// 2.5 times their median step plus 0.5 degree (the seam rule).
fn smooth_fraction(bvh: &Bvh, frame: usize) -> f64 {
    let cols = unwrapped_columns(bvh);
    let moving: Vec<usize> = rotation_channels(bvh)
        .into_iter()
        .filter(|&c| {
            let (lo, hi) = cols[c]
                .iter()
                .fold((f64::MAX, f64::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
            hi - lo > 1.0
        })
        .collect();
    let ok = moving
        .iter()
        .filter(|&&c| {
            let steps: Vec<f64> = cols[c].windows(2).map(|w| (w[1] - w[0]).abs()).collect();
            let step = (cols[c][frame] - cols[c][frame - 1]).abs();
            step <= 2.5 * median(steps) + 0.5
        })
        .count();
    ok as f64 / moving.len() as f64
}

#[test]
fn looping_with_no_repair_and_one_cycle_gives_the_clip_back() {
    let clip = walk(32, 32.0);
    let o = LoopOptions {
        method: SeamMethod::None,
        ..LoopOptions::default()
    };
    let (out, report) = loop_clip(&clip, &o).unwrap();
    assert_eq!(report.method, SeamMethod::None);
    assert_eq!(out.frames, clip.frames);
    for (a, b) in out.values.iter().zip(&clip.values) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn three_looped_cycles_advance_the_root_by_the_net_displacement_each_cycle() {
    let clip = walk(32, 32.0);
    let (out, report) = loop_clip(
        &clip,
        &LoopOptions {
            cycles: 3,
            ..LoopOptions::default()
        },
    )
    .unwrap();
    assert_eq!(out.frames, 96);
    assert_eq!(report.seam_frames, vec![32, 64]);
    let z = root_z(&clip);
    // Heading 180 walks towards -Z at 140 cm/s: 32 frames are 149.33 cm.
    let per_cycle = -140.0 * 32.0 / 30.0;
    assert!(
        (report.displacement[2] - per_cycle).abs() < 1e-6,
        "{:?}",
        report.displacement
    );
    for f in 5..27 {
        let a = out.value(f, z);
        assert!((out.value(f + 32, z) - a - per_cycle).abs() < 1e-9);
        assert!((out.value(f + 64, z) - a - 2.0 * per_cycle).abs() < 1e-9);
    }
}

#[test]
fn every_method_removes_most_of_a_planted_seam_jump() {
    // 30 frames cut from a 32-frame period: the loop jumps at the seam.
    let clip = walk(30, 32.0);
    for method in [
        SeamMethod::Lagrange,
        SeamMethod::Spline,
        SeamMethod::Inertialization,
    ] {
        let o = LoopOptions {
            method,
            cycles: 2,
            ..LoopOptions::default()
        };
        let (out, report) = loop_clip(&clip, &o).unwrap();
        let raw = &report.scores.none;
        let fixed = report.scores.get(method).unwrap();
        assert!(
            fixed.max_velocity_jump < 0.5 * raw.max_velocity_jump,
            "{method:?}: {} vs {}",
            fixed.max_velocity_jump,
            raw.max_velocity_jump
        );
        assert!(fixed.pose_distance < raw.pose_distance, "{method:?}");
        assert!(smooth_fraction(&out, 30) >= 0.9, "{method:?}");
    }
}

#[test]
fn auto_picks_a_concrete_method_by_the_documented_rule() {
    let clip = walk(30, 32.0);
    let (_, report) = loop_clip(&clip, &LoopOptions::default()).unwrap();
    assert_ne!(report.method, SeamMethod::Auto);
    assert_ne!(report.method, SeamMethod::None);
    assert_eq!(report.method, choose_method(&report.scores));
}

#[test]
fn choose_method_prefers_the_method_best_on_both_scores() {
    let s = |c, d| MethodScore {
        c: Some(c),
        d,
        max_velocity_jump: 0.0,
        pose_distance: 0.0,
        calm: 1.0,
        root_calm: true,
    };
    let scores = SeamScores {
        none: s(9.0, 9.0),
        lagrange: s(1.0, 2.0),
        spline: s(2.0, 1.0),
        inertialization: s(0.9, 0.9),
    };
    assert_eq!(choose_method(&scores), SeamMethod::Inertialization);
    // Lagrange 1 + 1.5, spline 1.2 + 1: the spline wins.
    let scores = SeamScores {
        inertialization: s(3.0, 3.0),
        lagrange: s(1.0, 1.5),
        spline: s(1.2, 1.0),
        ..scores
    };
    assert_eq!(choose_method(&scores), SeamMethod::Spline);
    // A seam that is not calm rules the method out, however good its scores.
    let mut rough = scores.clone();
    rough.spline.calm = 0.8;
    assert_eq!(choose_method(&rough), SeamMethod::Lagrange);
    // When none is calm, the calmest is taken.
    rough.lagrange.calm = 0.5;
    rough.inertialization.calm = 0.6;
    assert_eq!(choose_method(&rough), SeamMethod::Spline);
}

#[test]
fn loop_rejects_bad_options_with_typed_errors() {
    let clip = walk(9, 32.0);
    assert_eq!(
        loop_clip(&clip, &LoopOptions::default()),
        Err(EditError::TooShort {
            frames: 9,
            needed: 10
        })
    );
    let clip = walk(32, 32.0);
    let o = |cycles, max_frames| LoopOptions {
        cycles,
        max_frames,
        ..LoopOptions::default()
    };
    assert!(matches!(
        loop_clip(&clip, &o(0, 1000)),
        Err(EditError::InvalidOption {
            field: "cycles",
            ..
        })
    ));
    assert_eq!(
        loop_clip(&clip, &o(usize::MAX, 1000)),
        Err(EditError::TooManyFrames {
            frames: usize::MAX,
            limit: 1000
        })
    );
}

#[test]
fn connecting_the_two_halves_of_a_clip_without_repair_gives_the_clip_back() {
    // The tolerance below is the swinging walker's small bob curvature.
    let clip = walker(&WalkerParams {
        frames: 100,
        period_frames: 32.0,
        heading_deg: 180.0,
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    })
    .unwrap();
    let (a, b) = (clip.slice_frames(0, 60), clip.slice_frames(60, 100));
    let o = ConnectOptions {
        method: SeamMethod::None,
        ..ConnectOptions::default()
    };
    let (out, report) = connect(&a, &b, &o).unwrap();
    assert_eq!(report.seam_frame, 60);
    assert!((3..=30).contains(&report.m));
    assert_eq!(report.correlation.len(), 28);
    // Rotations come back exactly; the root is placed one mean step on,
    // which differs from the true step only by the sway and bob curvature.
    let rotations = rotation_channels(&clip);
    for c in 0..clip.channel_count() {
        let tol = if rotations.contains(&c) { 1e-9 } else { 0.1 };
        for f in 0..clip.frames {
            let (x, y) = (out.value(f, c), clip.value(f, c));
            assert!((x - y).abs() < tol, "channel {c} frame {f}: {x} vs {y}");
        }
    }
}

#[test]
fn connected_clips_carry_the_root_on_without_a_jump() {
    let a = walk(90, 32.0);
    let b = walker(&WalkerParams {
        motion: SynthMotion::Run,
        period_frames: 22.0,
        frames: 80,
        speed: 300.0,
        heading_deg: 180.0,
        origin: [250.0, -900.0],
        phase: 0.4,
        ..WalkerParams::default()
    })
    .unwrap();
    for method in [
        SeamMethod::Lagrange,
        SeamMethod::Spline,
        SeamMethod::Inertialization,
    ] {
        let o = ConnectOptions {
            method,
            ..ConnectOptions::default()
        };
        let (out, report) = connect(&a, &b, &o).unwrap();
        assert_eq!(out.frames, 170);
        let root = motion_root(&out);
        let offsets = out.channel_offsets();
        for p in 0..3 {
            let c = offsets[root] + p;
            let s = out.channel_series(c);
            let steps: Vec<f64> = s.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
            let seam = steps[89];
            assert!(
                seam <= 3.0 * median(steps.clone()) + 1e-9,
                "{method:?} position {p}: {seam}"
            );
        }
        assert!(
            smooth_fraction(&out, report.seam_frame) >= 0.9,
            "{method:?}"
        );
        assert!(
            report.scores.get(method).unwrap().max_velocity_jump
                < report.scores.none.max_velocity_jump
        );
    }
}

#[test]
fn connect_can_turn_the_second_clip_onto_the_first_clips_heading() {
    let a = walk(60, 32.0); // towards -Z
    let b = walker(&WalkerParams {
        frames: 60,
        heading_deg: 90.0, // towards +X
        ..WalkerParams::default()
    })
    .unwrap();
    let o = ConnectOptions {
        match_heading: true,
        ..ConnectOptions::default()
    };
    let (out, report) = connect(&a, &b, &o).unwrap();
    assert!(
        (report.heading_turn_deg.abs() - 90.0).abs() < 2.0,
        "{}",
        report.heading_turn_deg
    );
    let z = root_z(&out);
    let x = z - 2;
    // Clip 2 now keeps walking towards -Z.
    let dz = out.value(119, z) - out.value(70, z);
    let dx = out.value(119, x) - out.value(70, x);
    assert!(dz < -200.0 && dx.abs() < 0.1 * dz.abs(), "dz {dz} dx {dx}");
}

#[test]
fn clips_of_different_skeletons_do_not_connect() {
    let a = walk(60, 32.0);
    let b = walker(&WalkerParams::cmu()).unwrap();
    assert!(matches!(
        connect(&a, &b, &ConnectOptions::default()),
        Err(EditError::DifferentSkeletons { index: 1, .. })
    ));
    assert!(matches!(
        blend(&[(&a, 1.0), (&b, 1.0)], &BlendOptions::default()),
        Err(EditError::DifferentSkeletons { index: 1, .. })
    ));
}

#[test]
fn a_clip_blended_with_itself_is_the_clip() {
    let clip = walk(64, 32.0);
    for rotation in [BlendRotation::Slerp, BlendRotation::Average] {
        let o = BlendOptions {
            rotation,
            ..BlendOptions::default()
        };
        let (out, report) = blend(&[(&clip, 0.3), (&clip, 0.7)], &o).unwrap();
        assert_eq!(report.frames, 64);
        for (a, b) in out.values.iter().zip(&clip.values) {
            assert!((a - b).abs() < 1e-6, "{rotation:?}: {a} vs {b}");
        }
    }
}

#[test]
fn weights_one_and_zero_give_the_first_clip() {
    let a = walk(64, 32.0);
    let b = walker(&WalkerParams {
        motion: SynthMotion::Run,
        frames: 50,
        ..WalkerParams::default()
    })
    .unwrap();
    let (out, report) = blend(&[(&a, 1.0), (&b, 0.0)], &BlendOptions::default()).unwrap();
    assert_eq!(report.frames, 64);
    assert_eq!(report.weights, vec![1.0, 0.0]);
    for (x, y) in out.values.iter().zip(&a.values) {
        assert!((x - y).abs() < 1e-6, "{x} vs {y}");
    }
}

#[test]
fn an_even_blend_of_opposite_style_shifts_is_the_unshifted_walk() {
    let styled = |deg| {
        walker(&WalkerParams {
            frames: 64,
            styles: vec![StyleShift::new("UpperArm_L", Axis::X, deg)],
            ..WalkerParams::default()
        })
        .unwrap()
    };
    let (plus, minus, plain) = (styled(15.0), styled(-15.0), styled(0.0));
    for rotation in [BlendRotation::Slerp, BlendRotation::Average] {
        let o = BlendOptions {
            rotation,
            ..BlendOptions::default()
        };
        let (out, _) = blend(&[(&plus, 1.0), (&minus, 1.0)], &o).unwrap();
        for (x, y) in out.values.iter().zip(&plain.values) {
            assert!((x - y).abs() < 1e-6, "{rotation:?}: {x} vs {y}");
        }
    }
}

#[test]
fn blend_time_normalises_to_the_requested_length_and_checks_weights() {
    let a = walk(64, 32.0);
    let b = walk(40, 20.0);
    // Linear time normalisation alone (both clips are whole cycles, which
    // would otherwise be phase-aligned first).
    let o = BlendOptions {
        frames: Some(50),
        align: BlendAlign::Off,
        ..BlendOptions::default()
    };
    let (out, _) = blend(&[(&a, 1.0), (&b, 1.0)], &o).unwrap();
    assert_eq!(out.frames, 50);
    // First and last frames are the blends of the clips' first and last.
    let (ends, _) = blend(
        &[
            (&a.slice_frames(63, 64), 1.0),
            (&b.slice_frames(39, 40), 1.0),
        ],
        &BlendOptions::default(),
    )
    .unwrap();
    for (x, y) in out.frame(49).iter().zip(ends.frame(0)) {
        assert!((x - y).abs() < 1e-9);
    }
    assert_eq!(
        blend(&[(&a, 1.0)], &o),
        Err(EditError::TooFewClips { got: 1 })
    );
    assert_eq!(
        blend(&[(&a, 1.0), (&b, -1.0)], &o),
        Err(EditError::BadWeight {
            index: 1,
            weight: -1.0
        })
    );
    assert!(matches!(
        blend(&[(&a, 0.0), (&b, 0.0)], &o),
        Err(EditError::BadWeight { .. })
    ));
}

#[test]
fn blend_shifts_a_cycle_to_the_first_clips_phase_before_mixing() {
    let cycle = |phase: f64| {
        walker(&WalkerParams {
            frames: 32,
            phase,
            ..WalkerParams::default()
        })
        .unwrap()
    };
    let (a, b) = (cycle(0.0), cycle(0.25));
    let (out, report) = blend(&[(&a, 1.0), (&b, 1.0)], &BlendOptions::default()).unwrap();
    assert_eq!(report.align, BlendAlign::Phase);
    let ClipAlignment::Phase {
        fraction, frames, ..
    } = report.alignment[1]
    else {
        panic!("{:?}", report.alignment);
    };
    // b starts a quarter stride in: three quarters more bring it to a's start.
    assert!((fraction - 0.75).abs() < 1e-9, "{fraction}");
    assert!((frames - 24.0).abs() < 1e-6);
    // Aligned, b is a again: every rotation off the root is a's.
    let root = crate::domain::motion::motion_root(&a);
    for (c, (j, ch)) in a.channel_layout().into_iter().enumerate() {
        if j == root || !ch.is_rotation() {
            continue;
        }
        for f in 0..32 {
            assert!(
                (out.value(f, c) - a.value(f, c)).abs() < 1e-6,
                "channel {c} frame {f}"
            );
        }
    }
    // Unaligned, the quarter-stride offset shows.
    let (off, r) = blend(
        &[(&a, 1.0), (&b, 1.0)],
        &BlendOptions {
            align: BlendAlign::Off,
            ..BlendOptions::default()
        },
    )
    .unwrap();
    assert!(r.alignment.iter().all(|x| *x == ClipAlignment::None));
    let worst = (0..off.values.len())
        .map(|i| (off.values[i] - out.values[i]).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1.0, "{worst}");
}

#[test]
fn dtw_leaves_a_clip_blended_with_itself_unwarped_and_open_clips_refuse_phase() {
    let a = walk(100, 32.0).slice_frames(3, 90);
    let (out, report) = blend(
        &[(&a, 1.0), (&a, 1.0)],
        &BlendOptions {
            align: BlendAlign::Dtw,
            ..BlendOptions::default()
        },
    )
    .unwrap();
    assert_eq!(report.align, BlendAlign::Dtw);
    assert!(matches!(
        report.alignment[1],
        ClipAlignment::Warp { max_shift_frames, band_frames: 9, .. } if max_shift_frames == 0.0
    ));
    assert_eq!(out.values.len(), a.values.len());
    // 87 frames of a 32-frame stride do not close: no phase to align, but
    // footsteps to register, onto themselves.
    let (same, auto) = blend(&[(&a, 1.0), (&a, 1.0)], &BlendOptions::default()).unwrap();
    assert_eq!(auto.align, BlendAlign::Steps);
    assert_eq!(same.frames, a.frames);
    for (x, y) in same.values.iter().zip(&a.values) {
        assert!((x - y).abs() < 1e-9, "{x} vs {y}");
    }
    assert!(matches!(
        blend(
            &[(&a, 1.0), (&a, 1.0)],
            &BlendOptions {
                align: BlendAlign::Phase,
                ..BlendOptions::default()
            }
        ),
        Err(EditError::InvalidOption { field: "align", .. })
    ));
}

/// Each toe's slowest horizontal speed (cm/s), the worse of the two, and
/// each foot's strikes.
fn toe_plant(clip: &Bvh) -> (f64, Vec<Vec<usize>>) {
    use crate::domain::contact::{ContactOptions, FeetSpec, ground_report};
    let r = ground_report(
        clip,
        &FeetSpec::default(),
        &ContactOptions::default(),
        None,
        None,
    )
    .unwrap();
    let strikes = r.stance.iter().map(|s| s.strikes.clone()).collect();
    (r.measures.slowest_toe_speed_worst_cycle, strikes)
}

#[test]
fn footsteps_register_walks_of_another_cadence_and_direction() {
    let open = |period: f64, frames: usize, heading_deg: f64, origin: [f64; 2]| {
        walker(&WalkerParams {
            frames,
            period_frames: period,
            heading_deg,
            origin,
            ..WalkerParams::default()
        })
        .unwrap()
        .slice_frames(5, frames)
    };
    // 3.6 strides each (open clips); the second slower, walking the other way from
    // elsewhere.
    let a = open(32.0, 120, 0.0, [0.0, 0.0]);
    let b = open(40.0, 150, 180.0, [300.0, 50.0]);
    let (out, report) = blend(&[(&a, 1.0), (&b, 1.0)], &BlendOptions::default()).unwrap();
    assert_eq!(report.align, BlendAlign::Steps);
    let ClipAlignment::Steps {
        strikes,
        rate_min,
        rate_max,
        ..
    } = report.alignment[1]
    else {
        panic!("{:?}", report.alignment);
    };
    // Three strides and a half pair up: seven strikes.
    assert_eq!(strikes, 7);
    // Clip b runs at 40 frames a stride against the blend's 36.
    assert!((rate_min - 40.0 / 36.0).abs() < 0.01 && (rate_max - rate_min).abs() < 1e-9);
    assert!((report.heading_turns_deg[1].abs() - 180.0).abs() < 0.01);
    // Every strike of the blend falls at the mean of the inputs' times.
    let (_, strikes_a) = toe_plant(&a);
    let (_, strikes_b) = toe_plant(&b);
    let (plant, strikes_out) = toe_plant(&out);
    for side in 0..2 {
        let wanted: Vec<f64> = strikes_a[side]
            .iter()
            .zip(&strikes_b[side])
            .filter(|&(&x, _)| x > 0)
            .map(|(&x, &y)| 0.5 * (x + y) as f64)
            .collect();
        let found: Vec<usize> = strikes_out[side]
            .iter()
            .copied()
            .filter(|&f| f > 0)
            .collect();
        assert_eq!(found.len(), wanted.len(), "{found:?} vs {wanted:?}");
        for (f, w) in found.iter().zip(&wanted) {
            assert!((*f as f64 - w).abs() <= 1.0, "{found:?} vs {wanted:?}");
        }
    }
    // Stance mixes with stance: the toes stop.
    assert!(plant < 0.1, "{plant}");
    // Linear time normalisation of walks out of step: they never stop.
    let late = walker(&WalkerParams {
        frames: 150,
        period_frames: 40.0,
        phase: 0.5,
        ..WalkerParams::default()
    })
    .unwrap()
    .slice_frames(5, 150);
    let off = BlendOptions {
        align: BlendAlign::Off,
        ..BlendOptions::default()
    };
    let (unaligned, _) = blend(&[(&a, 1.0), (&late, 1.0)], &off).unwrap();
    let (aligned, _) = blend(&[(&a, 1.0), (&late, 1.0)], &BlendOptions::default()).unwrap();
    assert!(toe_plant(&unaligned).0 > 5.0, "{}", toe_plant(&unaligned).0);
    assert!(toe_plant(&aligned).0 < 0.1, "{}", toe_plant(&aligned).0);
}

#[test]
fn a_cycle_cut_a_frame_long_travels_by_its_footprints() {
    use crate::domain::contact::FeetSpec;
    let p = WalkerParams {
        frames: 33,
        period_frames: 32.0,
        ..WalkerParams::default()
    };
    let clip = walker(&p).unwrap();
    let stride = p.speed * 32.0 / p.fps;
    let [dx, dz] = super::align::footprint_drift(&clip, &FeetSpec::default()).unwrap();
    // The planted foot's stride, not the root's 33 frames of travel.
    assert!(
        (dx.hypot(dz) - stride).abs() < 1e-6 * stride,
        "{dx} {dz} vs {stride}"
    );
    let root = root_z(&clip);
    let own = (clip.value(32, root) - clip.value(0, root)).abs() * 33.0 / 32.0;
    assert!(
        (own - stride).abs() > 0.9 * p.speed / p.fps,
        "{own} vs {stride}"
    );
}
