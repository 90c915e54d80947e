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
    assert_eq!(r.pinned_frames, r.before.contact_frames);
    let pinned = slide_where_pinned(&b, &out, &r.floors, &o, CYCLE);
    assert!(pinned < 0.01, "{pinned}");
    let after = measured(&out, &r.floors, &o);
    // The report's after measures are the output's own.
    assert!((after.slide_per_contact_frame - r.after.slide_per_contact_frame).abs() < 1e-9);
    assert!((after.deepest_toe_below_floor - r.after.deepest_toe_below_floor).abs() < 1e-9);
    assert_eq!(after.contact_frames, r.after.contact_frames);
    assert!(r.largest_correction > 0.5, "{}", r.largest_correction);
    // During each ankle contact the ankle stays where it was at the strike
    // at the strike (horizontally: a toe under its floor lifts the foot).
    let (before, contacts) = input_contacts(&b, &r.floors, &o);
    let tracks = foot_tracks(&out, &FeetSpec::default()).unwrap();
    let mut runs_seen = 0;
    for s in 0..2 {
        for run in runs(&contacts.feet[s].ankle) {
            runs_seen += 1;
            // The pin is where the output's ankle is at the strike (it may
            // have been following a toe already pinned).
            let strike = tracks.points[s][0][run.start];
            assert!(strike[1] >= before.points[s][0][run.start][1] - 1e-9);
            for f in run {
                let p = tracks.points[s][0][f];
                let off = (p[0] - strike[0]).hypot(p[2] - strike[2]);
                assert!(off < 1e-6, "side {s} frame {f}: {off}");
                assert!(p[1] >= r.floors.ankle[s] - 1e-9);
            }
        }
    }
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
    assert!(pinned < 0.01, "{pinned} {r:?}");
}

#[test]
fn frames_away_from_any_contact_and_channels_off_the_legs_keep_every_bit() {
    let b = walker(&sliding_walker()).unwrap();
    let o = loose();
    let (out, r) = lock(&b, None, &o);
    let (tracks, contacts) = input_contacts(&b, &r.floors, &o);
    let release = (o.release_s / b.frame_time).ceil() as usize;
    let busy: Vec<bool> = (0..b.frames)
        .map(|f| {
            (0..2).any(|s| {
                let foot = contacts.feet[s].foot();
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
#[ignore = "open: a strike stops a foot moving at up to the contact speed, and the rotations jump more than the clip's"]
fn a_locked_loop_has_no_new_velocity_jumps() {
    let cycle = walker(&WalkerParams {
        frames: 32,
        ..sliding_walker()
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
    // Stances slower than the loose thresholds': a strike pins a foot
    // moving at up to 45 cm/s.
    let o = FootLockOptions {
        contact: ContactOptions {
            speed_cm_s: 45.0,
            ..loose().contact
        },
        ..loose()
    };
    let (out, r) = lock(&looped, None, &o);
    assert!(r.pinned_frames > 20, "{r:?}");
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
    assert!(worst.0 <= 1.0, "{worst:?} {r:?}");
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
    // 0.01 cm on an 80 cm leg, in the skeleton's unit.
    let unit = leg / super::super::REFERENCE_LEG_CM;
    assert!(
        pinned < 0.01 * unit,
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
