//! Foot locking on synthetic walkers whose feet slide: styles on the leg
//! channels and noise make the stance feet drift, and looser contact
//! thresholds than the defaults find the stances of that drifting walk.

use super::*;
use crate::domain::bvh::{Axis, Channel};
use crate::domain::contact::detect::{detect, foot_tracks, runs};
use crate::domain::contact::{Contacts, Thresholds, measure};
use crate::domain::edit::{LoopOptions, loop_clip};
use crate::domain::motion::{continuous_euler, rotation_channels};
use crate::domain::synth::{FootModel, SkeletonKind, StyleShift, WalkerParams, walker};

const CYCLE: f64 = 32.0;

/// The slide (cm per contact frame) left where feet are pinned: a heel
/// rising in contact turns the foot about its pinned toe, and the ankle
/// moves over the ground by about h^2 / 2L (0.02 cm per contact frame on
/// the sliding walker).
const ROLLING_SLIDE: f64 = 0.03;

fn sliding_walker() -> WalkerParams {
    WalkerParams {
        frames: 128,
        speed: 100.0,
        noise_deg: 0.3,
        seed: 5,
        // Knees bent 25 degrees more than the walker's: the stance feet
        // drift, and the legs have the slack to hold them.
        styles: vec![
            StyleShift::new("LowerLeg_L", Axis::Y, 25.0),
            StyleShift::new("LowerLeg_R", Axis::Y, 25.0),
        ],
        // The swinging legs: their feet drift (the planted walker's do not).
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    }
}

/// Thresholds loose enough to find stances on a walk whose feet drift.
fn loose() -> FootLockOptions {
    FootLockOptions {
        contact: ContactOptions {
            height_cm: 5.0,
            speed_cm_s: 90.0,
            ..ContactOptions::default()
        },
        ..FootLockOptions::default()
    }
}

fn lock(b: &Bvh, floors: Option<&Floors>, o: &FootLockOptions) -> (Bvh, FootLockReport) {
    foot_lock(b, &FeetSpec::default(), floors, Some(CYCLE), o).unwrap()
}

/// The measures of `b` from its own forward kinematics, against `floors`.
fn measured(b: &Bvh, floors: &Floors, o: &FootLockOptions) -> GroundMeasures {
    let t = foot_tracks(b, &FeetSpec::default()).unwrap();
    ground_report_of(&t, &o.contact, Some(floors), Some(floors), Some(CYCLE))
        .unwrap()
        .measures
}

/// The foot tracks of `b` and its contacts against `floors`: what foot
/// locking pins.
fn input_contacts(b: &Bvh, floors: &Floors, o: &FootLockOptions) -> (FootTracks, Contacts) {
    let tracks = foot_tracks(b, &FeetSpec::default()).unwrap();
    let t = Thresholds::scaled(&o.contact, tracks.leg_length);
    let contacts = detect(&tracks, floors, &t, &o.contact);
    (tracks, contacts)
}

/// The slide (units per contact frame) of `out`'s foot points over the
/// contact frames of `b`, the input: the frames foot locking pinned.
fn slide_where_pinned(b: &Bvh, out: &Bvh, floors: &Floors, o: &FootLockOptions, cycle: f64) -> f64 {
    let (input, contacts) = input_contacts(b, floors, o);
    let output = foot_tracks(out, &FeetSpec::default()).unwrap();
    let t = Thresholds::scaled(&o.contact, input.leg_length);
    measure(&output, &contacts, floors, &t, Some(cycle)).slide_per_contact_frame
}

/// Channels foot locking may write: the rotation channels of both legs'
/// hip, knee and ankle.
fn leg_rotation_columns(b: &Bvh) -> Vec<usize> {
    let offsets = b.channel_offsets();
    let legs = super::super::find_legs(b, &FeetSpec::default()).unwrap();
    legs.iter()
        .flat_map(|l| [l.hip, l.knee, l.ankle])
        .flat_map(|j| {
            let first = offsets[j];
            b.joints[j]
                .channels
                .iter()
                .enumerate()
                .filter(|(_, c)| c.is_rotation())
                .map(move |(i, _)| first + i)
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn a_sliding_walk_is_pinned_where_each_foot_struck() {
    let b = walker(&sliding_walker()).unwrap();
    let o = loose();
    let (out, r) = lock(&b, None, &o);
    assert!(r.before.contact_frames >= 30, "{:?}", r.before);
    assert!(r.before.slide_per_contact_frame > 0.1, "{:?}", r.before);
    assert_eq!(r.unreachable_frames, 0);
    // Every contact frame is pinned, and so is a toe flat on the floor
    // while its heel is in contact.
    let (input, contacts) = input_contacts(&b, &r.floors, &o);
    let toe_down = super::TOE_DOWN * Thresholds::scaled(&o.contact, input.leg_length).height;
    let toe_pinned = [0, 1].map(|s| {
        let c = &contacts.feet[s];
        (0..input.frames())
            .map(|f| {
                c.toe[f] || (c.ankle[f] && input.points[s][1][f][1] <= r.floors.toe[s] + toe_down)
            })
            .collect::<Vec<bool>>()
    });
    let toe_down_on_heel: usize = (0..2)
        .map(|s| {
            (0..input.frames())
                .filter(|&f| toe_pinned[s][f] && !contacts.feet[s].toe[f])
                .count()
        })
        .sum();
    let pinned_count: usize = r
        .pinned
        .iter()
        .map(|c| c.ankle.iter().chain(&c.toe).filter(|&&x| x).count())
        .sum();
    assert_eq!(r.pinned_frames, pinned_count);
    let output = foot_tracks(&out, &FeetSpec::default()).unwrap();
    let t = Thresholds::scaled(&o.contact, input.leg_length);
    let joined = [0, 1].map(|s| {
        let floor = [r.floors.ankle[s], r.floors.toe[s]];
        super::super::detect::joined_contacts(
            &output.points[s],
            floor,
            b.frame_time,
            &t,
            &o.contact,
        )
    });
    // Frames pinned beyond `by`; panics where `by` has one `pinned` lacks.
    let beyond = |pinned: &[bool], by: &[bool], what: &str| {
        for (f, (&p, &b)) in pinned.iter().zip(by).enumerate() {
            assert!(p || !b, "frame {f}: {what} not pinned");
        }
        pinned.iter().zip(by).filter(|&(&p, &b)| p && !b).count()
    };
    let mut grown = 0;
    for s in 0..2 {
        let pin = &r.pinned[s];
        grown += beyond(&pin.ankle, &contacts.feet[s].ankle, "an input heel contact");
        grown += beyond(
            &pin.toe,
            &toe_pinned[s],
            "an input toe contact or a toe down",
        );
        // No stance of the output is joined across frames left as captured.
        beyond(&pin.ankle, &joined[s].ankle, "a joined heel stance");
        beyond(&pin.toe, &joined[s].toe, "a joined toe stance");
    }
    assert_eq!(
        r.pinned_frames,
        r.before.contact_frames + toe_down_on_heel + grown
    );
    // Pinned but for the heel rolling off about the toe (see below).
    let pinned = slide_where_pinned(&b, &out, &r.floors, &o, CYCLE);
    assert!(pinned < ROLLING_SLIDE, "{pinned}");
    let after = measured(&out, &r.floors, &o);
    // The report's after measures are the output's own.
    assert!((after.slide_per_contact_frame - r.after.slide_per_contact_frame).abs() < 1e-9);
    assert!((after.deepest_toe_below_floor - r.after.deepest_toe_below_floor).abs() < 1e-9);
    assert_eq!(after.contact_frames, r.after.contact_frames);
    assert!(r.largest_correction > 0.5, "{}", r.largest_correction);
    // During each ankle contact the ankle stays where it was at the strike
    // (horizontally: a toe under its floor lifts the foot), but for the heel
    // rolling off about a pinned toe.
    let tracks = foot_tracks(&out, &FeetSpec::default()).unwrap();
    let mut runs_seen = 0;
    let mut rolled = 0;
    for (s, toe_pinned) in toe_pinned.iter().enumerate() {
        for run in runs(&contacts.feet[s].ankle) {
            runs_seen += 1;
            // The pin is where the output's ankle is at the strike (it may
            // have been following a toe already pinned).
            let strike = tracks.points[s][0][run.start];
            assert!(strike[1] >= input.points[s][0][run.start][1] - 1e-9);
            for f in run {
                let p = tracks.points[s][0][f];
                let off = (p[0] - strike[0]).hypot(p[2] - strike[2]);
                if toe_pinned[f] {
                    // Turned about the pinned toe, the foot stays rigid.
                    let foot = |t: &[[f64; 3]], a: &[[f64; 3]]| {
                        (0..3)
                            .map(|i| (t[f][i] - a[f][i]).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    };
                    let (now, own) = (
                        foot(&tracks.points[s][1], &tracks.points[s][0]),
                        foot(&input.points[s][1], &input.points[s][0]),
                    );
                    assert!(
                        (now - own).abs() < 1e-6,
                        "side {s} frame {f}: foot {now} vs {own}"
                    );
                    rolled += usize::from(off > 1e-6);
                } else {
                    // Up to the soft reach's shortfall of a stretched leg.
                    assert!(off < 0.01, "side {s} frame {f}: {off}");
                }
                assert!(p[1] >= r.floors.ankle[s] - 1e-9);
            }
        }
    }
    eprintln!("ankle frames rolled about the toe: {rolled}");
    assert!(runs_seen >= 4, "{runs_seen}");
}

#[test]
fn sinking_toes_come_back_to_the_floor() {
    let b = walker(&sliding_walker()).unwrap();
    let o = loose();
    let own = foot_tracks(&b, &FeetSpec::default()).unwrap();
    // A floor 1.5 cm above the clip's own: the feet sink into it.
    let floors = Floors::common(&[&own], o.contact.floor_percentile).raised(1.5);
    let (out, r) = lock(&b, Some(&floors), &o);
    assert!(r.before.deepest_toe_below_floor > 1.4, "{:?}", r.before);
    let t = foot_tracks(&out, &FeetSpec::default()).unwrap();
    for s in 0..2 {
        for f in 0..t.frames() {
            assert!(t.points[s][1][f][1] >= floors.toe[s] - 1e-9, "toe {s} {f}");
            assert!(
                t.points[s][0][f][1] >= floors.ankle[s] - 1e-9,
                "ankle {s} {f}"
            );
        }
    }
    let pinned = slide_where_pinned(&b, &out, &floors, &o, CYCLE);
    assert!(pinned < ROLLING_SLIDE, "{pinned} {r:?}");
}

#[test]
fn frames_away_from_any_contact_and_channels_off_the_legs_keep_every_bit() {
    let b = walker(&sliding_walker()).unwrap();
    let o = loose();
    let (out, r) = lock(&b, None, &o);
    let (tracks, _) = input_contacts(&b, &r.floors, &o);
    let release = (o.release_s / b.frame_time).ceil() as usize;
    let busy: Vec<bool> = (0..b.frames)
        .map(|f| {
            (0..2).any(|s| {
                let foot = r.pinned[s].foot();
                (f.saturating_sub(release)..=f).any(|g| foot[g])
            })
        })
        .collect();
    // A point under its floor is lifted in any frame, swing included.
    let above = |f: usize| {
        (0..2).all(|s| {
            tracks.points[s][0][f][1] >= r.floors.ankle[s]
                && tracks.points[s][1][f][1] >= r.floors.toe[s]
        })
    };
    let quiet: Vec<usize> = (0..b.frames).filter(|&f| !busy[f] && above(f)).collect();
    assert!(quiet.len() >= 5, "{quiet:?}");
    for &f in &quiet {
        assert_eq!(out.frame(f), b.frame(f), "frame {f}");
    }
    let legs = leg_rotation_columns(&b);
    let mut changed = 0;
    for f in 0..b.frames {
        for c in 0..b.channel_count() {
            if legs.contains(&c) {
                changed += usize::from(out.value(f, c) != b.value(f, c));
            } else {
                assert_eq!(out.value(f, c).to_bits(), b.value(f, c).to_bits());
            }
        }
    }
    assert!(changed > 100, "{changed}");
}

/// Over rotation channels `cols`, the largest change of per-frame velocity
/// (degrees per frame per frame).
fn largest_velocity_jump(cols: &[Vec<f64>], c: usize) -> f64 {
    cols[c]
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_locked_loop_has_no_new_velocity_jumps() {
    // The planted walker with its knees bent 10 degrees more: its stance
    // feet drift slowly, as captured walks' do, and default contacts find
    // them.
    let cycle = walker(&WalkerParams {
        frames: 32,
        noise_deg: 0.0,
        styles: vec![
            StyleShift::new("LowerLeg_L", Axis::Y, 10.0),
            StyleShift::new("LowerLeg_R", Axis::Y, 10.0),
        ],
        ..WalkerParams::default()
    })
    .unwrap();
    let (looped, _) = loop_clip(
        &cycle,
        &LoopOptions {
            cycles: 4,
            ..LoopOptions::default()
        },
    )
    .unwrap();
    let (out, r) = lock(&looped, None, &FootLockOptions::default());
    assert!(r.pinned_frames > 20, "{r:?}");
    assert!(r.largest_correction > 0.2, "{r:?}");
    let before = continuous_euler(&looped);
    let after = continuous_euler(&out);
    let mut worst = (0.0f64, 0usize);
    for c in rotation_channels(&looped) {
        let (a, b) = (
            largest_velocity_jump(&after, c),
            largest_velocity_jump(&before, c),
        );
        if a - b > worst.0 {
            worst = (a - b, c);
        }
    }
    // Measured 1.92 degrees/frame^2 (a strike stops a foot still drifting,
    // and the heel's roll-off turns the foot about its toe); the clip's own
    // largest is about 10.
    assert!(worst.0 <= 2.5, "{worst:?} {r:?}");
}

#[test]
fn locking_is_deterministic_and_a_clip_without_contacts_is_left_alone() {
    let b = walker(&sliding_walker()).unwrap();
    let o = loose();
    assert_eq!(lock(&b, None, &o), lock(&b, None, &o));
    let own = foot_tracks(&b, &FeetSpec::default()).unwrap();
    let far_below = Floors::common(&[&own], 5.0).raised(-50.0);
    let (out, r) = lock(&b, Some(&far_below), &o);
    assert_eq!(out, b);
    assert_eq!((r.pinned_frames, r.largest_correction), (0, 0.0));
}

#[test]
fn a_cmu_walker_in_its_own_unit_is_pinned_too() {
    let b = walker(&WalkerParams {
        noise_deg: 0.3,
        speed: 160.0 * 25.0 / 140.0,
        styles: vec![
            StyleShift::new("LeftLeg", Axis::X, 25.0),
            StyleShift::new("RightLeg", Axis::X, 25.0),
        ],
        ..WalkerParams::cmu()
    })
    .unwrap();
    let o = loose();
    let (out, r) = foot_lock(&b, &FeetSpec::default(), None, Some(128.0), &o).unwrap();
    assert!(r.before.contact_frames >= 20, "{:?}", r.before);
    let leg = foot_tracks(&b, &FeetSpec::default()).unwrap().leg_length;
    let pinned = slide_where_pinned(&b, &out, &r.floors, &o, 128.0);
    // On an 80 cm leg, in the skeleton's unit.
    let unit = leg / super::super::REFERENCE_LEG_CM;
    assert!(
        pinned < ROLLING_SLIDE * unit,
        "{:?} -> {pinned}, unreachable {}",
        r.before,
        r.unreachable_frames
    );
    assert!(SkeletonKind::Cmu.root_height() < 20.0);
}

#[test]
fn bad_options_and_legs_without_three_rotations_are_refused() {
    let b = walker(&sliding_walker()).unwrap();
    let o = FootLockOptions {
        release_s: f64::NAN,
        ..FootLockOptions::default()
    };
    assert!(matches!(
        foot_lock(&b, &FeetSpec::default(), None, None, &o),
        Err(ContactError::InvalidOption {
            name: "release_s",
            ..
        })
    ));
    // The left knee keeps only two rotation channels.
    let knee = b.joint_index("LowerLeg_L").unwrap();
    let drop = b.channel_offsets()[knee] + 5;
    let mut cols = b.columns();
    cols.remove(drop);
    let mut two = b.clone();
    two.joints[knee]
        .channels
        .retain(|&c| c != Channel::Y_ROTATION);
    let two = two.with_columns(&cols);
    assert!(matches!(
        foot_lock(&two, &FeetSpec::default(), None, None, &loose()),
        Err(ContactError::NoRotationChannels { joint }) if joint == "LowerLeg_L"
    ));
}

/// A toe-first strike: the toe is down from frame 4, the heel from frame
/// 10, and between them the clip turns the foot about the toe (10 degrees
/// of yaw a frame) while the heel comes down. The heel's pin starts where
/// the foot stood a frame before, not a frame's turn away: the foot keeps
/// that frame's heading on the ground and only its last pitch down (the
/// rigid foot's heel moving back over the toe) moves the heel.
#[test]
fn a_heel_striking_after_its_toe_is_pinned_where_the_foot_stood() {
    let (n, length) = (24, 15.0);
    let toe = [20.0, 4.0, 50.0];
    let yaw = |f: usize| (f.min(12) as f64 * 10.0).to_radians();
    let ankle: Vec<[f64; 3]> = (0..n)
        .map(|f| {
            let height = 8.0 + (10.0 - f.min(10) as f64) * 0.5;
            let flat = (length * length - (height - 4.0).powi(2)).sqrt();
            [
                toe[0] - flat * yaw(f).sin(),
                height,
                toe[2] - flat * yaw(f).cos(),
            ]
        })
        .collect();
    let points = [ankle, vec![toe; n]];
    let on = PointContacts {
        ankle: (0..n).map(|f| f >= 10).collect(),
        toe: (0..n).map(|f| f >= 4).collect(),
    };
    let mut as_wanted = |_: usize, a: Vector3<f64>, t: Vector3<f64>| [a, t];
    let (c, _) = corrections(&points, &on, [8.0, 4.0], 6.0, None, &mut as_wanted);
    let at = |f: usize| Vector3::from(points[0][f]) + c[0][f];
    let horizontal = |d: Vector3<f64>| d.x.hypot(d.z);
    // The clip's own ankle turns 2.6 cm about the toe into frame 10.
    assert!(horizontal(Vector3::from(points[0][10]) - Vector3::from(points[0][9])) > 2.5);
    let heading = |f: usize| {
        let d = at(f) - Vector3::from(toe);
        d.x.atan2(d.z)
    };
    for f in 10..n {
        assert!((heading(f) - heading(9)).abs() < 1e-9, "frame {f}");
        assert!(((at(f) - Vector3::from(toe)).norm() - length).abs() < 1e-9);
        assert!(
            horizontal(at(f) - at(9)) < 0.15,
            "frame {f}: {:?}",
            at(f) - at(9)
        );
    }
    for f in 11..n {
        assert!(
            horizontal(at(f) - at(10)) < 1e-9,
            "frame {f}: the pin holds"
        );
    }
    // The toe stays where it struck throughout.
    for f in 4..n {
        assert!((Vector3::from(points[1][f]) + c[1][f] - Vector3::from(toe)).norm() < 1e-9);
    }
}

/// A heel that touches down (frame 7), rolls forward 2.9 and 2.4 cm in
/// two frames and only then stands still (frame 10 on), as an emphasised
/// walk's heel does. The clip's detector (given here) sees the stance from
/// frame 10; the output's would join frames 7 and 8 to it across the roll:
/// the lock pins that whole stance, from the touch down.
#[test]
fn a_stance_the_output_joins_across_a_roll_is_pinned_whole() {
    let n = 24;
    let frame_time = 1.0 / 30.0;
    let ankle: Vec<[f64; 3]> = (0..n)
        .map(|f| match f {
            0..=6 => [6.0 * f as f64 - 36.0, 10.0, 0.0],
            7 => [0.0, 0.0, 0.0],
            8 => [0.1, 0.5, 0.0],
            9 => [3.0, 1.0, 0.0],
            _ => [5.4, 1.0, 0.0],
        })
        .collect();
    let toe: Vec<[f64; 3]> = ankle
        .iter()
        .map(|a| [a[0] + 15.0, a[1] + 20.0, a[2]])
        .collect();
    let points = [ankle, toe];
    let contacts = PointContacts {
        ankle: (0..n).map(|f| f >= 10).collect(),
        toe: vec![false; n],
    };
    let options = ContactOptions::default();
    let thresholds = Thresholds::scaled(&options, super::super::REFERENCE_LEG_CM);
    let detection = OutputDetection {
        frame_time,
        thresholds: &thresholds,
        options: &options,
    };
    let foot = Foot {
        points: &points,
        contacts: &contacts,
        floor: [0.0, 10.0],
        guide: None,
    };
    let mut as_wanted = |_: usize, a: Vector3<f64>, t: Vector3<f64>| ([a, t], ());
    // The clip's heel as it is: the detector joins 7..10 to the stance.
    let joined = super::super::detect::joined_contacts(
        &points,
        foot.floor,
        frame_time,
        &thresholds,
        &options,
    );
    assert_eq!(joined.ankle, (0..n).map(|f| f >= 7).collect::<Vec<_>>());
    let settled = settled_corrections(&foot, &detection, 6.0, &mut as_wanted);
    assert_eq!(
        settled.pinned.ankle,
        (0..n).map(|f| f >= 7).collect::<Vec<_>>()
    );
    assert_eq!(settled.pinned_frames, n - 7);
    // Held where it touched down, lifted to its floor.
    for f in 7..n {
        let at = settled.points[0][f];
        assert!(
            at[0].abs() < 1e-9 && at[2].abs() < 1e-9,
            "frame {f}: {at:?}"
        );
    }
    // Before the touch down the clip's own path.
    assert_eq!(settled.points[0][..7], points[0][..7]);
}
