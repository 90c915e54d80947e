//! Contact tests on clips whose foot paths are scripted directly: every
//! rotation is zero and each joint's position channels place it, so world
//! positions are sums of translations and the true contacts are known.

use super::*;
use crate::domain::bvh::Bvh;

/// Hips at 90, hips to knee 40 down, knee to ankle `ankle[f]` (relative to
/// the knee), a toe 10 ahead of the ankle; `scale` multiplies every length.
fn clip(fps: f64, ankles: &[[[f64; 3]; 2]], scale: f64) -> Bvh {
    let joints = super::scripted::two_legs();
    let cc = joints.len() * 6;
    let mut values = Vec::with_capacity(ankles.len() * cc);
    for feet in ankles {
        let mut row = vec![0.0; cc];
        let mut put = |j: usize, t: [f64; 3]| {
            for a in 0..3 {
                row[j * 6 + a] = t[a] * scale;
            }
        };
        put(0, [0.0, 90.0, 0.0]);
        for (s, base) in [(0usize, 1usize), (1, 5)] {
            let a = feet[s];
            put(base, [if s == 0 { 10.0 } else { -10.0 }, 0.0, 0.0]);
            put(base + 1, [0.0, -40.0, 0.0]);
            // The ankle's world position is `a`: hips + hip + knee + this.
            put(
                base + 2,
                [a[0] - if s == 0 { 10.0 } else { -10.0 }, a[1] - 50.0, a[2]],
            );
            put(base + 3, [0.0, -8.0, 10.0]);
        }
        values.extend_from_slice(&row);
    }
    Bvh {
        joints,
        frame_time: 1.0 / fps,
        frames: ankles.len(),
        values,
    }
}

/// One foot's ankle path: planted for `stance` frames of every `period`,
/// then a swing of `stride` forward with an arc of 12 high; the ankle rests
/// 8 above the floor so the toe (8 lower) touches it.
fn stepping(
    frames: usize,
    period: usize,
    stance: usize,
    stride: f64,
    shift: usize,
) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(frames);
    for f in 0..frames {
        let g = f + shift;
        let k = g / period;
        let i = g % period;
        let start = k as f64 * stride;
        if i < stance {
            out.push([0.0, 8.0, start]);
        } else {
            let u = (i - stance + 1) as f64 / (period - stance + 1) as f64;
            let arc = 12.0 * (std::f64::consts::PI * u).sin();
            out.push([0.0, 8.0 + arc, start + stride * u]);
        }
    }
    out
}

fn two_feet(frames: usize, period: usize, stance: usize, stride: f64) -> Vec<[[f64; 3]; 2]> {
    let l = stepping(frames, period, stance, stride, 0);
    let r = stepping(frames, period, stance, stride, period / 2);
    l.into_iter()
        .zip(r)
        .map(|(a, b)| [[10.0, a[1], a[2]], [-10.0, b[1], b[2]]])
        .collect()
}

fn truth(frames: usize, period: usize, stance: usize, shift: usize) -> Vec<bool> {
    (0..frames).map(|f| (f + shift) % period < stance).collect()
}

fn report(b: &Bvh, cycle: Option<f64>) -> GroundReport {
    ground_report(
        b,
        &FeetSpec::default(),
        &ContactOptions::default(),
        None,
        cycle,
    )
    .unwrap()
}

#[test]
fn planted_steps_are_found_within_a_frame_and_do_not_slide() {
    for fps in [24.0, 30.0, 120.0] {
        let period = (fps * 1.0) as usize;
        let stance = period * 6 / 10;
        let b = clip(fps, &two_feet(period * 6, period, stance, 140.0), 1.0);
        let r = report(&b, Some(period as f64));
        for (s, shift) in [(0, 0), (1, period / 2)] {
            let want = truth(b.frames, period, stance, shift);
            for p in 0..2 {
                let got = r.contacts.feet[s].point(p);
                // A stance cut short by the clip's first or last frame may be
                // too short to count: compare the inner cycles.
                for f in period..b.frames - period {
                    if got[f] != want[f] {
                        // Only the frames next to a strike or a lift-off may differ.
                        let near = (f.saturating_sub(1)..=(f + 1).min(b.frames - 1))
                            .any(|g| want[g] != want[f]);
                        assert!(
                            near,
                            "fps {fps} side {s} point {p} frame {f}: got {:?}",
                            &got[f.saturating_sub(3)..(f + 3).min(b.frames)]
                        );
                    }
                }
            }
        }
        assert!(
            r.measures.slide_per_contact_frame < 1e-9,
            "{:?}",
            r.measures
        );
        assert_eq!(r.measures.sliding_share, 0.0);
        assert!(r.measures.planted_every_cycle);
        assert_eq!(r.measures.cycles, 6);
        assert!(
            (r.stance[0].duty_factor - 0.6).abs() < 2.0 / period as f64,
            "{}",
            r.stance[0].duty_factor
        );
        // The left foot strikes at phase 0, the right half a cycle later.
        let ls = r.stance[0].strike_phase.unwrap();
        let rs = r.stance[1].strike_phase.unwrap();
        assert!(ls.min(1.0 - ls) < 1.5 / period as f64, "{ls}");
        assert!((rs - 0.5).abs() < 1.5 / period as f64, "{rs}");
        assert!((r.stance[0].lift_off_phase.unwrap() - 0.6).abs() < 1.5 / period as f64);
    }
}

#[test]
fn a_foot_creeping_during_stance_slides_at_its_speed() {
    let fps = 30.0;
    let mut feet = two_feet(120, 30, 18, 140.0);
    // 20 cm/s forward during every contact: slower than the contact speed.
    for (f, pair) in feet.iter_mut().enumerate() {
        for (s, shift) in [(0, 0), (1, 15)] {
            let i = (f + shift) % 30;
            if i < 18 {
                pair[s][2] += 20.0 * i as f64 / fps;
            }
        }
    }
    let b = clip(fps, &feet, 1.0);
    let r = report(&b, Some(30.0));
    let m = &r.measures;
    // Every step inside a contact travels 20/30 cm: 15 of an 18-frame
    // contact's steps count (not those into its first frame and out of
    // its last).
    let per_frame = 20.0 / fps;
    assert!(
        m.slide_per_contact_frame > 0.75 * per_frame
            && m.slide_per_contact_frame <= per_frame + 1e-9,
        "{m:?}"
    );
    assert!(m.sliding_share > 0.8, "{m:?}");
    assert!(!m.planted_every_cycle || m.slowest_toe_speed_worst_cycle < 5.0);
}

#[test]
fn contacts_do_not_depend_on_the_length_unit() {
    let feet = two_feet(120, 30, 18, 140.0);
    let cm = report(&clip(30.0, &feet, 1.0), Some(30.0));
    let small = report(&clip(30.0, &feet, 0.2), Some(30.0));
    assert_eq!(cm.contacts, small.contacts);
    assert!((small.leg_length - 0.2 * cm.leg_length).abs() < 1e-9);
    assert!((small.thresholds.height - 0.2 * cm.thresholds.height).abs() < 1e-12);
}

#[test]
fn sinking_and_floating_are_measured_against_the_reference_floor() {
    let feet = two_feet(120, 30, 18, 140.0);
    let b = clip(30.0, &feet, 1.0);
    let own = report(&b, None);
    // The toe rests at 0: its own floor.
    assert!(own.floors.toe[0].abs() < 1e-9, "{:?}", own.floors);
    assert!(own.measures.deepest_toe_below_floor < 1e-9);
    let raised = own.floors.raised(2.5);
    let r = ground_report(
        &b,
        &FeetSpec::default(),
        &ContactOptions::default(),
        Some(&raised),
        None,
    )
    .unwrap();
    assert!((r.measures.deepest_toe_below_floor - 2.5).abs() < 1e-9);
    let lowered = own.floors.raised(-1.5);
    let r = ground_report(
        &b,
        &FeetSpec::default(),
        &ContactOptions::default(),
        Some(&lowered),
        None,
    )
    .unwrap();
    assert!(
        (r.measures.stance_float - 1.5).abs() < 1e-9,
        "{:?}",
        r.measures
    );
}

#[test]
fn a_one_frame_touch_is_dropped_and_a_one_frame_gap_is_filled() {
    let mut feet = two_feet(90, 30, 18, 140.0);
    // Left: a single-frame jolt in the middle of the first stance (its
    // speed breaks three frames), and a single-frame touch in the middle of
    // the first swing.
    feet[9][0][1] += 20.0;
    feet[24][0][1] = 8.0;
    let b = clip(30.0, &feet, 1.0);
    let r = report(&b, Some(30.0));
    let left = r.contacts.feet[0].foot();
    assert!(left[8..=10].iter().all(|&x| x), "gap filled");
    assert!(!left[24], "touch dropped");
}

#[test]
fn explicit_names_and_missing_feet() {
    let b = clip(30.0, &two_feet(30, 30, 18, 140.0), 1.0);
    let spec = FeetSpec {
        left: Some("Foot_R".into()),
        right: Some("Foot_L".into()),
    };
    let swapped = ground_report(&b, &spec, &ContactOptions::default(), None, None).unwrap();
    let plain = report(&b, None);
    assert_eq!(swapped.contacts.feet[0], plain.contacts.feet[1]);
    let bad = FeetSpec {
        left: Some("Nope".into()),
        right: None,
    };
    assert!(matches!(
        ground_report(&b, &bad, &ContactOptions::default(), None, None),
        Err(ContactError::UnknownJoint { .. })
    ));
    let mut no_feet = b.clone();
    for j in &mut no_feet.joints {
        j.name = j.name.replace("Foot", "Paw");
    }
    assert!(matches!(
        ground_report(
            &no_feet,
            &FeetSpec::default(),
            &ContactOptions::default(),
            None,
            None
        ),
        Err(ContactError::NoFoot { side: "left" })
    ));
    let short = b.slice_frames(0, 2);
    assert!(matches!(
        ground_report(
            &short,
            &FeetSpec::default(),
            &ContactOptions::default(),
            None,
            None
        ),
        Err(ContactError::TooShort { frames: 2 })
    ));
}
