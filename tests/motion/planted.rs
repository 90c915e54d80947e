//! The planted walker against forward kinematics: planted points stay where
//! they struck, flat feet sit on their floors, no toe goes under the floor,
//! strikes are one stride apart, and the clip is exactly periodic; on both
//! skeletons, walk and run, several frame rates, headings and lead-ins.

use motionsmith::domain::bvh::Bvh;
use motionsmith::domain::contact::{ContactOptions, FeetSpec, REFERENCE_LEG_CM, ground_report};
use motionsmith::domain::motion::fk;
use motionsmith::domain::synth::{
    FootModel, PlantedFoot, SkeletonKind, SynthError, SynthMotion, WalkerFeet, WalkerParams,
    planted_frames, walker,
};

use super::{angle_diff, walk};

/// World positions per frame of one foot's ankle and toe point.
fn foot_track(clip: &Bvh, foot: &PlantedFoot) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let ankle = clip.joint_index(&foot.ankle).expect("ankle joint");
    let toe = clip.joint_index(&foot.toe).expect("toe joint");
    (0..clip.frames)
        .map(|f| {
            let pose = fk::frame_pose(clip, f).expect("frame");
            let tip = pose.end_sites[toe].unwrap_or(pose.positions[toe]);
            (pose.positions[ankle], tip)
        })
        .unzip()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Every combination the oracle must hold for: both skeletons, walk and
/// run, 24, 30 and 120 fps, heading 0 and 180, with and without lead-in.
fn cases() -> Vec<WalkerParams> {
    let mut out = Vec::new();
    for skeleton in [SkeletonKind::Bandai, SkeletonKind::Cmu] {
        for motion in [SynthMotion::Walk, SynthMotion::Run] {
            for fps in [24.0, 30.0, 120.0] {
                for heading in [0.0, 180.0] {
                    for lead_s in [0.0, 0.5] {
                        let base = match skeleton {
                            SkeletonKind::Bandai => WalkerParams::default(),
                            SkeletonKind::Cmu => WalkerParams::cmu(),
                        };
                        // The same stride in seconds at every frame rate.
                        let period_s = match motion {
                            SynthMotion::Run => 0.72,
                            _ => base.period_frames / base.fps,
                        };
                        let speed = match motion {
                            SynthMotion::Run => base.speed * 2.0,
                            _ => base.speed,
                        };
                        out.push(WalkerParams {
                            motion,
                            fps,
                            period_frames: period_s * fps,
                            frames: (3.3 * period_s * fps + lead_s * fps) as usize,
                            lead_in_frames: (lead_s * fps) as usize,
                            speed,
                            heading_deg: heading,
                            origin: [12.0, -30.0],
                            phase: 0.3,
                            ..base
                        });
                    }
                }
            }
        }
    }
    out
}

fn feet(p: &WalkerParams) -> WalkerFeet {
    planted_frames(p).expect("valid walker parameters")
}

#[test]
fn planted_points_stay_exactly_where_they_struck() {
    for p in cases() {
        let clip = walk(p.clone());
        let oracle = feet(&p);
        for foot in [&oracle.left, &oracle.right] {
            let (ankle, toe) = foot_track(&clip, foot);
            for (planted, track) in [(&foot.ankle_planted, &ankle), (&foot.toe_planted, &toe)] {
                let mut held = 0;
                for f in 1..clip.frames {
                    if planted[f] && planted[f - 1] {
                        held += 1;
                        let d = dist(track[f], track[f - 1]);
                        assert!(d < 1e-6, "{p:?}: {} frame {f} moved {d}", foot.ankle);
                    }
                }
                assert!(held >= 2, "{p:?}: only {held} planted frames");
            }
            // Each planted toe frame is at its stance's strike.
            let mut stance: Option<usize> = None;
            for f in 0..clip.frames {
                if foot.toe_planted[f] {
                    if f == 0 || !foot.toe_planted[f - 1] {
                        stance = Some(stance.map_or(0, |k| k + 1));
                    }
                    let k = stance.unwrap_or(0);
                    let d = dist(toe[f], foot.toe_strikes[k]);
                    assert!(
                        d < 1e-6,
                        "{p:?}: {} frame {f}: {d} from its strike",
                        foot.toe
                    );
                }
            }
            assert_eq!(stance.map(|k| k + 1), Some(foot.toe_strikes.len()));
        }
    }
}

#[test]
fn flat_feet_sit_on_their_floors_and_no_toe_goes_under_the_floor() {
    for p in cases() {
        let clip = walk(p.clone());
        let oracle = feet(&p);
        for foot in [&oracle.left, &oracle.right] {
            let (ankle, toe) = foot_track(&clip, foot);
            for f in 0..clip.frames {
                if foot.ankle_planted[f] {
                    assert!((ankle[f][1] - oracle.ankle_floor).abs() < 1e-6, "{p:?} {f}");
                }
                if foot.toe_planted[f] {
                    assert!((toe[f][1] - oracle.toe_floor).abs() < 1e-6, "{p:?} {f}");
                }
                assert!(
                    toe[f][1] > oracle.toe_floor - 1e-6,
                    "{p:?} frame {f}: toe under"
                );
                assert!(ankle[f][1] > oracle.ankle_floor - 1e-6, "{p:?} frame {f}");
            }
        }
    }
}

#[test]
fn successive_strikes_of_a_foot_are_one_stride_apart_along_the_heading() {
    for p in cases() {
        let oracle = feet(&p);
        let stride = p.speed * p.period_frames / p.fps;
        let (s, c) = p.heading_deg.to_radians().sin_cos();
        for foot in [&oracle.left, &oracle.right] {
            // With a lead-in the first position can be the standing one.
            let skip = usize::from(p.lead_in_frames > 0);
            let strikes = &foot.toe_strikes[skip..];
            assert!(strikes.len() >= 2, "{p:?}");
            for w in strikes.windows(2) {
                let step = [w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]];
                let want = [stride * s, 0.0, stride * c];
                assert!(
                    dist(step, want) < 1e-6,
                    "{p:?}: step {step:?}, want {want:?}"
                );
            }
        }
    }
}

#[test]
fn the_planted_walker_is_exactly_periodic_and_the_feet_alternate() {
    for (period, shift) in [(32.0, 32), (25.5, 51)] {
        for skeleton in [SkeletonKind::Bandai, SkeletonKind::Cmu] {
            let p = WalkerParams {
                skeleton,
                period_frames: period,
                frames: 200,
                lead_in_frames: 12,
                heading_deg: 180.0,
                speed: if skeleton == SkeletonKind::Bandai {
                    140.0
                } else {
                    25.0
                },
                ..Default::default()
            };
            let clip = walk(p.clone());
            for c in 0..clip.channel_count() {
                for f in 12..clip.frames - shift {
                    let d = if motionsmith::domain::motion::is_rotation_channel(&clip, c) {
                        angle_diff(clip.value(f, c), clip.value(f + shift, c))
                    } else {
                        0.0
                    };
                    assert!(d < 1e-9, "{period}: channel {c} frame {f}: {d}");
                }
            }
            let oracle = feet(&p);
            let half = shift / 2;
            for f in 12..clip.frames - shift {
                assert_eq!(
                    oracle.left.toe_planted[f],
                    oracle.left.toe_planted[f + shift]
                );
                if period == 32.0 {
                    assert_eq!(
                        oracle.left.toe_planted[f],
                        oracle.right.toe_planted[f + half]
                    );
                }
            }
        }
    }
}

/// The service's contact detector (`domain::contact`, SPEC section 8: 3 cm
/// and 30 cm/s scaled by leg length, hysteresis, minimum duration) finds
/// the planted frames within a frame of each strike and lift-off, and the
/// planted feet do not slide.
#[test]
fn the_contact_detector_finds_the_planted_frames_within_one_frame() {
    for p in cases() {
        let clip = walk(p.clone());
        let oracle = feet(&p);
        let report = ground_report(
            &clip,
            &FeetSpec::default(),
            &ContactOptions::default(),
            None,
            Some(p.period_frames),
        )
        .expect("contacts");
        let unit = report.leg_length / REFERENCE_LEG_CM;
        for (s, foot) in [&oracle.left, &oracle.right].into_iter().enumerate() {
            let found = &report.contacts.feet[s];
            for (planted, seen, point) in [
                (&foot.ankle_planted, &found.ankle, "ankle"),
                (&foot.toe_planted, &found.toe, "toe"),
            ] {
                // The periodic part: the lead-in starts from rest, slowly.
                for f in p.lead_in_frames + 1..clip.frames - 1 {
                    let near_change = (f - 1..f + 2).any(|g| planted[g] != planted[f]);
                    assert!(
                        seen[f] == planted[f] || near_change,
                        "{p:?}: {} {point} frame {f}: planted {}, detected {}",
                        foot.ankle,
                        planted[f],
                        seen[f]
                    );
                }
            }
        }
        // The slide of the periodic part (the lead-in starts from rest).
        let periodic = clip.slice_frames(p.lead_in_frames, clip.frames);
        let report = ground_report(
            &periodic,
            &FeetSpec::default(),
            &ContactOptions::default(),
            None,
            Some(p.period_frames),
        )
        .expect("contacts");
        let m = &report.measures;
        assert!(
            m.slide_per_contact_frame < 0.01 * unit,
            "{p:?}: slide {} per contact frame",
            m.slide_per_contact_frame
        );
        assert!(m.planted_every_cycle, "{p:?}: {m:?}");
    }
}

#[test]
fn the_swinging_walker_plants_nothing_and_waving_stands_on_flat_feet() {
    let swinging = WalkerParams {
        feet: FootModel::Swinging,
        ..Default::default()
    };
    let oracle = feet(&swinging);
    assert!(oracle.left.toe_planted.iter().all(|&b| !b));
    assert!(oracle.right.toe_strikes.is_empty());
    for skeleton in [SkeletonKind::Bandai, SkeletonKind::Cmu] {
        let p = WalkerParams {
            skeleton,
            motion: SynthMotion::WaveRightHand,
            frames: 60,
            noise_deg: 0.0,
            ..Default::default()
        };
        let clip = walk(p.clone());
        let oracle = feet(&p);
        for foot in [&oracle.left, &oracle.right] {
            assert!(foot.ankle_planted.iter().all(|&b| b));
            assert_eq!(foot.toe_strikes.len(), 1);
            let (ankle, toe) = foot_track(&clip, foot);
            for f in 0..clip.frames {
                assert!(dist(toe[f], foot.toe_strikes[0]) < 1e-6);
                assert!((ankle[f][1] - oracle.ankle_floor).abs() < 1e-6);
                assert!((toe[f][1] - oracle.toe_floor).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn strides_the_legs_cannot_reach_are_refused_by_name() {
    let far = WalkerParams {
        speed: 400.0,
        period_frames: 40.0,
        ..Default::default()
    };
    for result in [walker(&far).map(|_| ()), planted_frames(&far).map(|_| ())] {
        match result {
            Err(SynthError::InvalidParameter { name, reason }) => {
                assert_eq!(name, "speed");
                assert!(reason.contains("reach"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }
    // The same stride swinging is fine: only planted feet need reach.
    assert!(
        walker(&WalkerParams {
            feet: FootModel::Swinging,
            ..far
        })
        .is_ok()
    );
}

#[test]
fn the_default_walk_bobs_a_few_centimetres_lowest_around_double_support() {
    let p = WalkerParams {
        frames: 64,
        ..Default::default()
    };
    let clip = walk(p.clone());
    let oracle = feet(&p);
    let hips = clip.joint_index("Hips").unwrap();
    let ys: Vec<f64> = (0..clip.frames)
        .map(|f| fk::frame_pose(&clip, f).unwrap().positions[hips][1])
        .collect();
    let lo = ys.iter().cloned().fold(f64::MAX, f64::min);
    let hi = ys.iter().cloned().fold(f64::MIN, f64::max);
    assert!(hi - lo > 2.0 && hi - lo < 9.0, "bob {lo}..{hi}");
    assert!(lo > 78.0 && hi < 90.0, "hips {lo}..{hi}");
    let double = |f: usize| oracle.left.toe_planted[f] && oracle.right.toe_planted[f];
    let lowest = (0..clip.frames)
        .min_by(|&a, &b| ys[a].total_cmp(&ys[b]))
        .unwrap();
    assert!(
        (lowest.saturating_sub(2)..(lowest + 3).min(clip.frames)).any(double),
        "lowest at frame {lowest}, not near double support"
    );
}

#[test]
fn a_lead_in_stands_on_both_feet_then_steps_without_dropping_the_hips() {
    for p in cases().into_iter().filter(|p| p.lead_in_frames > 0) {
        let clip = walk(p.clone());
        let oracle = feet(&p);
        for foot in [&oracle.left, &oracle.right] {
            assert!(foot.ankle_planted[0] && foot.toe_planted[0], "{p:?}");
        }
        let hips = clip.joint_index("Hips").unwrap();
        let ys: Vec<f64> = (0..clip.frames)
            .map(|f| fk::frame_pose(&clip, f).unwrap().positions[hips][1])
            .collect();
        let lowest = |r: std::ops::Range<usize>| ys[r].iter().cloned().fold(f64::MAX, f64::min);
        let walking = lowest(p.lead_in_frames..clip.frames);
        let leading = lowest(0..p.lead_in_frames);
        let unit = match p.skeleton {
            SkeletonKind::Bandai => 1.0,
            SkeletonKind::Cmu => 16.6 / 90.0,
        };
        assert!(
            leading > walking - 3.0 * unit,
            "{p:?}: {leading} vs {walking}"
        );
    }
}
