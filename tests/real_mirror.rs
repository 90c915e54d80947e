//! Mirroring and phase-aligned blending on the shared Bandai Namco clips
//! (issue 16's acceptance): every clip mirrored twice comes back, a
//! mirrored right-hand wave waves with the left arm, a mirrored walk keeps
//! its gender and age scores, and two walks started half a cycle apart
//! blend with their feet planted once their phases are aligned.
//!
//! Run with `--nocapture` for the measured numbers.

#[allow(dead_code)]
mod common;

use std::path::Path;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::contact::{
    ContactOptions, FeetSpec, FootLockOptions, common_floor, foot_lock, foot_tracks,
    ground_report_of,
};
use motionsmith::domain::cycle::{CycleOptions, extract_cycle, find_cycle};
use motionsmith::domain::edit::{BlendAlign, BlendOptions, ClipAlignment, blend};
use motionsmith::domain::gait::{self, CycleMode};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::mirror::{MirrorOptions, mirror};

use common::data::{STYLES, clips_in, data_dir, style_path, train_default, training_walks};

fn parse(text: &str) -> Bvh {
    bvh::parse(text, &BvhLimits::default()).expect("a real clip parses")
}

fn read(path: &Path) -> Bvh {
    parse(&std::fs::read_to_string(path).expect("readable"))
}

#[test]
fn every_real_clip_mirrored_twice_is_itself_within_1e_9_degrees() {
    let Some(root) = data_dir() else { return };
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for content in ["walk", "run", "wave-right-hand"] {
        for path in clips_in(&root.join(content)) {
            let clip = read(&path);
            let (once, report) = mirror(&clip, &MirrorOptions::default()).expect("mirror");
            assert_eq!(
                report.pairs.len(),
                8,
                "{}: {:?}",
                path.display(),
                report.pairs
            );
            assert!(report.unmatched.is_empty());
            let (twice, _) = mirror(&once, &MirrorOptions::default()).expect("mirror back");
            let off = twice
                .values
                .iter()
                .zip(&clip.values)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(off <= 1e-9, "{}: off by {off}", path.display());
            worst = worst.max(off);
            count += 1;
        }
    }
    eprintln!("{count} clips mirrored twice: largest difference {worst:e} (degrees or cm)");
    assert_eq!(count, 175 + 14 + 14);
}

/// Channels of the cycle extractor's choice on the left and right arms.
fn arm_channels(used: &[String]) -> (usize, usize) {
    let arm = |side: &str| {
        used.iter()
            .filter(|c| {
                ["Shoulder_", "UpperArm_", "LowerArm_", "Hand_"]
                    .iter()
                    .any(|j| c.starts_with(&format!("{j}{side}.")))
            })
            .count()
    };
    (arm("L"), arm("R"))
}

#[test]
fn a_mirrored_right_hand_wave_cycles_on_left_arm_channels() {
    let Some(root) = data_dir() else { return };
    let mut shares = Vec::new();
    for path in clips_in(&root.join("wave-right-hand")) {
        let clip = read(&path);
        let (mirrored, _) = mirror(&clip, &MirrorOptions::default()).expect("mirror");
        // The share of the energy that measures one limb (README).
        let o = CycleOptions {
            energy_share: 0.9,
            ..CycleOptions::default()
        };
        let before = find_cycle(&clip, &o, &Never).expect("cycle of the wave");
        let after = find_cycle(&mirrored, &o, &Never).expect("cycle of the mirror");
        let (l0, r0) = arm_channels(&before.channels_used);
        let (l1, r1) = arm_channels(&after.channels_used);
        let share = l1 as f64 / after.channels_used.len() as f64;
        eprintln!(
            "{}: wave uses {} channels ({l0} left arm, {r0} right arm), its mirror {} ({l1} left, {r1} right)",
            path.display(),
            before.channels_used.len(),
            after.channels_used.len(),
        );
        assert!(r0 >= l0, "the wave itself is right-handed");
        // The arms trade places channel for channel.
        assert_eq!((l1, r1), (r0, l0), "mirror: {:?}", after.channels_used);
        // The same period: mirroring moves no time.
        assert!((before.period_frames as i64 - after.period_frames as i64).abs() <= 1);
        shares.push(share);
    }
    shares.sort_by(f64::total_cmp);
    eprintln!(
        "left-arm share of the mirrored waves' cycle channels: min {:.2}, median {:.2}",
        shares[0],
        shares[shares.len() / 2]
    );
    assert!(shares[shares.len() / 2] >= 0.5, "{shares:?}");
}

#[test]
fn a_mirrored_walk_keeps_its_gender_and_age_scores() {
    let Some(root) = data_dir() else { return };
    let clips = training_walks(&root);
    let model = train_default(&clips);
    // Scored as training cuts them (a cycle from wherever the
    // autocorrelation peaks), and phase-matched: the mirror of the cycle
    // cut half a stride later (whose left foot does what the original's
    // right foot did at the same moment of the cycle) against the cut.
    let attributes = ["gender", "age"];
    let mut default_cut: Vec<Vec<f64>> = vec![Vec::new(), Vec::new()];
    let mut matched: Vec<Vec<f64>> = vec![Vec::new(), Vec::new()];
    let cut_options = CycleOptions {
        trim_end: false,
        ..CycleOptions::default()
    };
    for clip in &clips {
        let (mirrored, _) = mirror(&clip.bvh, &MirrorOptions::default()).expect("mirror");
        let a = gait::score(&model, &clip.bvh, None, &Never).expect("score");
        let b = gait::score(&model, &mirrored, None, &Never).expect("score mirror");
        let (cut, later) = cycle_and_half_later(&clip.bvh, &cut_options);
        let (later_mirrored, _) = mirror(&later, &MirrorOptions::default()).expect("mirror");
        let whole = Some(CycleMode::Whole);
        let c = gait::score(&model, &cut, whole, &Never).expect("score cut");
        let d = gait::score(&model, &later_mirrored, whole, &Never).expect("score");
        for (k, attribute) in attributes.iter().enumerate() {
            let value = |s: &gait::ClipScore| s.features[*attribute].value;
            default_cut[k].push((value(&a) - value(&b)).abs());
            matched[k].push((value(&c) - value(&d)).abs());
        }
    }
    let spread = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[v.len() * 9 / 10], v[v.len() - 1])
    };
    for (k, attribute) in attributes.iter().enumerate() {
        let (m0, p0, w0) = spread(&mut default_cut[k]);
        let (m1, p1, w1) = spread(&mut matched[k]);
        eprintln!(
            "{attribute}: |mirrored - original| over 175 walks, SD (median / 90th / max): \
             cut where training cuts {m0:.3} / {p0:.3} / {w0:.3}; phase-matched {m1:.3} / {p1:.3} / {w1:.3}"
        );
        assert!(m1 <= 0.2, "{attribute}: phase-matched median {m1:.3} SD");
    }
}

/// Slide per contact frame of one clip on its own floor (cm), and whether
/// both feet plant (a toe slower than 5 cm/s, with contacts): a blend out
/// of phase has no contact frame, so no slide either.
fn slide(clip: &Bvh) -> f64 {
    feet(clip).0
}

fn feet(clip: &Bvh) -> (f64, bool) {
    let tracks = foot_tracks(clip, &FeetSpec::default()).expect("feet");
    let r =
        ground_report_of(&tracks, &ContactOptions::default(), None, None, None).expect("contacts");
    let m = &r.measures;
    let plants = m.contact_frames > 0 && m.slowest_toe_speed_worst_cycle < 5.0;
    (m.slide_per_contact_frame, plants)
}

/// One cycle of the walk, and one cycle of it cut half a period later.
fn cycle_and_half_later(clip: &Bvh, o: &CycleOptions) -> (Bvh, Bvh) {
    let (cycle, report) = extract_cycle(clip, o, &Never).expect("cycle");
    let t = report.period_frames;
    let start = report.start_frame + t / 2;
    let start = if start + t <= clip.frames {
        start
    } else {
        report.start_frame - t / 2
    };
    (cycle, clip.slice_frames(start, start + t))
}

/// `blend` foot-locked on both inputs' floor, as `POST /v1/blend` answers
/// by default.
fn locked(blend: &Bvh, a: &Bvh, b: &Bvh) -> Bvh {
    let feet = FeetSpec::default();
    let floor = common_floor(&[a, b], &feet).expect("feet");
    let (out, _) = foot_lock(
        blend,
        &feet,
        Some(&floor),
        None,
        &FootLockOptions::default(),
    )
    .expect("foot lock");
    out
}

fn blend_two(a: &Bvh, b: &Bvh, align: BlendAlign) -> (Bvh, Option<(f64, bool)>) {
    let o = BlendOptions {
        align,
        ..BlendOptions::default()
    };
    let (out, report) = blend(&[(a, 1.0), (b, 1.0)], &o).expect("blend");
    let shift = match report.alignment[1] {
        ClipAlignment::Phase {
            fraction,
            by_strikes,
            ..
        } => Some((fraction, by_strikes)),
        _ => None,
    };
    (out, shift)
}

#[test]
fn walks_started_half_a_cycle_apart_blend_with_planted_feet_once_aligned() {
    let Some(root) = data_dir() else { return };
    let o = CycleOptions::default();
    let (mut same_on, mut same_off, mut two_on, mut two_off) = (vec![], vec![], vec![], vec![]);
    let mut two_locked = vec![];
    let (mut plants_off, mut two_plants, mut two_plants_off) = (0, 0, 0);
    for (k, style) in STYLES.iter().enumerate() {
        let other = STYLES[(k + 1) % STYLES.len()];
        let a = read(&style_path(&root, "walk", style));
        let b = read(&style_path(&root, "walk", other));
        let (a_cycle, a_late) = cycle_and_half_later(&a, &o);
        let (b_cycle, b_late) = cycle_and_half_later(&b, &o);
        // One walk and itself half a cycle later: the shift is half a
        // cycle, and the aligned blend is the walk again.
        let (on, shift) = blend_two(&a_cycle, &a_late, BlendAlign::Auto);
        let (off, _) = blend_two(&a_cycle, &a_late, BlendAlign::Off);
        let (fraction, by_strikes) = shift.expect("two cut cycles align by phase");
        let input = slide(&a_cycle);
        let t = a_cycle.frames as f64;
        eprintln!(
            "{style} and itself half a cycle later ({t} frames): shift {fraction:.3} (strikes: {by_strikes}); \
             slide, plants: {:?} aligned, {:?} unaligned, input {input:.3} cm/contact frame",
            feet(&on),
            feet(&off)
        );
        assert!(feet(&on).1, "{style}: the aligned blend plants");
        plants_off += usize::from(feet(&off).1);
        assert!(
            (fraction - 0.5).abs() * t <= 1.5,
            "{style}: shift {fraction}"
        );
        same_on.push(slide(&on) / input);
        same_off.push(slide(&off) / input);
        // Two styles, the second started half a cycle after its own cut.
        let input = 0.5 * (slide(&a_cycle) + slide(&b_cycle));
        let (on, shift) = blend_two(&a_cycle, &b_late, BlendAlign::Auto);
        let (off, _) = blend_two(&a_cycle, &b_late, BlendAlign::Off);
        let (fraction, by_strikes) = shift.expect("phase");
        eprintln!(
            "{style} + {other} half a cycle later: shift {fraction:.3} (strikes: {by_strikes}); \
             slide, plants: {:?} aligned, {:?} unaligned, inputs {input:.3}",
            feet(&on),
            feet(&off)
        );
        two_plants += usize::from(feet(&on).1);
        two_plants_off += usize::from(feet(&off).1);
        two_on.push(slide(&on) / input);
        two_off.push(slide(&off) / input);
        two_locked.push(slide(&locked(&on, &a_cycle, &b_late)) / input);
    }
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "slide over the inputs', worst: one walk {:.2}x aligned, {:.2}x unaligned; \
         two styles {:.2}x aligned, {:.2}x unaligned, {:.2}x aligned and foot-locked",
        worst(&same_on),
        worst(&same_off),
        worst(&two_on),
        worst(&two_off),
        worst(&two_locked)
    );
    eprintln!(
        "blends that plant: one walk 7 of 7 aligned, {plants_off} of 7 unaligned; \
         two styles {two_plants} of 7 aligned, {two_plants_off} of 7 unaligned"
    );
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    // The bound, on the worst pair: a walk and itself half a cycle
    // later, as blended (the shifted clip's wrap lands mid-clip and keeps
    // its stance on its footprint); two styles as answered (foot-locked).
    // Unlocked, active + elderly slides 2.1x: the elderly walk keeps its
    // heel down twice as long, so the blend's heel rises at half speed.
    assert!(worst(&same_on) <= 1.5, "one walk: {same_on:?}");
    assert!(
        worst(&two_locked) <= 1.5,
        "two styles, locked: {two_locked:?}"
    );
    assert!(median(&mut same_on) <= 1.5, "one walk: {same_on:?}");
    assert!(median(&mut two_on) <= 1.5, "two styles: {two_on:?}");
    // Turned onto one heading, every pair plants (3 of 7 did, unturned).
    assert_eq!(two_plants, 7);
    assert!(two_plants > two_plants_off);
}
