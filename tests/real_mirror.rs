//! Mirroring and phase-aligned blending on the shared Bandai Namco clips
//! (issue 16's acceptance): every clip mirrored twice comes back, a
//! mirrored right-hand wave waves with the left arm, a mirrored walk keeps
//! its gender and age scores on a model trained with the mirrors, and two walks started half a cycle apart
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
use motionsmith::domain::gait::{self, training_cycle_options};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::mirror::{MirrorOptions, MirrorReport, mirror};
use motionsmith::domain::motion::world_positions;
use motionsmith::ops::analyze::with_mirrors;

use common::data::{STYLES, clips_in, data_dir, style_path, train_default, training_walks};

fn parse(text: &str) -> Bvh {
    bvh::parse(text, &BvhLimits::default()).expect("a real clip parses")
}

fn read(path: &Path) -> Bvh {
    parse(&std::fs::read_to_string(path).expect("readable"))
}

/// Largest distance (cm) between a joint of the mirrored clip and its
/// partner's world position in the clip reflected by the report's axis.
fn world_misfit(clip: &Bvh, mirrored: &Bvh, report: &MirrorReport) -> f64 {
    let index = |name: &str| clip.joint_index(name).expect("a reported joint");
    let mut partner: Vec<usize> = (0..clip.joints.len()).collect();
    for (l, r) in &report.pairs {
        let (l, r) = (index(l), index(r));
        partner[l] = r;
        partner[r] = l;
    }
    let axis = report.axis.index();
    let (a, b) = (world_positions(clip), world_positions(mirrored));
    let mut worst: f64 = 0.0;
    for (pa, pb) in a.iter().zip(&b) {
        for (j, q) in pb.iter().enumerate() {
            let mut p = pa[partner[j]];
            p[axis] = -p[axis];
            let d = (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt();
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn every_real_clip_mirrored_twice_is_itself_within_1e_9_degrees_and_once_is_its_reflection() {
    let Some(root) = data_dir() else { return };
    let mut worst: f64 = 0.0;
    let mut world: f64 = 0.0;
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
            world = world.max(world_misfit(&clip, &once, &report));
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
    eprintln!(
        "{count} clips mirrored twice: largest difference {worst:e} (degrees or cm); \
         mirrored once, joints off their partners' reflected world positions by {world:e} cm at most"
    );
    assert!(world <= 1e-9, "{world}");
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

/// The style of a walk named `walk/dataset-2_walk_<style>_NNN.bvh`.
fn style_of(name: &str) -> &str {
    name.split('_').nth(2).unwrap_or("")
}

#[test]
fn a_mirrored_walk_keeps_its_gender_and_age_scores_on_the_mirror_augmented_model() {
    let Some(root) = data_dir() else { return };
    let clips = training_walks(&root);
    // The model of the 175 walks learns the walks' own one-sidedness: the
    // gender axis separates feminine from masculine walks, and the
    // feminine walks hold the left elbow bent (52 degrees on average
    // against 24 on the right), so the axis reads part of "female" off the
    // left arm and a mirrored feminine walk scores up to 0.73 SD more
    // male; age separates elderly from youthful walks, whose left elbows
    // are bent 7 and 16 degrees more than the right, up to 0.47 SD. The
    // walks that move more than 0.2 SD are the 27 feminine and the 27
    // youthful ones (and one active walk on gender): the styles with the
    // most one-sided arms. The mirror is exact (world positions reflected
    // to 2e-13 cm, the same cycle cut on every walk), so the fix is the
    // model's: trained with each walk's mirror too (analyze's
    // `mirror: true`), it has no side to prefer, and every walk and its
    // mirror score within 0.013 SD on gender and 0.049 on age.
    let one_sided = train_default(&clips);
    let augmented = train_default(&with_mirrors(clips.clone()).expect("mirrors"));
    let attributes = ["gender", "age"];
    let mut gaps: [[Vec<(f64, String)>; 2]; 2] = Default::default();
    let o = training_cycle_options();
    for clip in &clips {
        let (mirrored, _) = mirror(&clip.bvh, &MirrorOptions::default()).expect("mirror");
        // The same cut: the mirror permutes channels and flips signs,
        // which leaves the autocorrelation as it was.
        let (_, cut) = extract_cycle(&clip.bvh, &o, &Never).expect("cycle");
        let (_, cut_mirrored) = extract_cycle(&mirrored, &o, &Never).expect("cycle");
        assert_eq!(
            (cut.start_frame, cut.period_frames),
            (cut_mirrored.start_frame, cut_mirrored.period_frames),
            "{}",
            clip.name
        );
        for (m, model) in [&one_sided, &augmented].into_iter().enumerate() {
            let a = gait::score(model, &clip.bvh, None, &Never).expect("score");
            let b = gait::score(model, &mirrored, None, &Never).expect("score mirror");
            for (k, attribute) in attributes.iter().enumerate() {
                let gap = (b.features[*attribute].value - a.features[*attribute].value).abs();
                gaps[m][k].push((gap, clip.name.clone()));
            }
        }
    }
    for (m, label) in ["175 walks", "175 walks and their mirrors"]
        .iter()
        .enumerate()
    {
        for (k, attribute) in attributes.iter().enumerate() {
            let v = &mut gaps[m][k];
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            let over: Vec<&str> = v
                .iter()
                .filter(|g| g.0 > 0.2)
                .map(|g| style_of(&g.1))
                .collect();
            let mut styles: Vec<(&str, usize)> = Vec::new();
            for s in &over {
                match styles.iter_mut().find(|(n, _)| n == s) {
                    Some(e) => e.1 += 1,
                    None => styles.push((s, 1)),
                }
            }
            eprintln!(
                "model of {label}, {attribute}: |mirrored - original| SD median {:.3} / 90th {:.3} / max {:.3} ({}); \
                 above 0.2: {} walks {styles:?}",
                v[v.len() / 2].0,
                v[v.len() * 9 / 10].0,
                v[v.len() - 1].0,
                v[v.len() - 1].1,
                over.len(),
            );
        }
    }
    for (k, attribute) in attributes.iter().enumerate() {
        let (worst, name) = &gaps[1][k][gaps[1][k].len() - 1];
        assert!(*worst <= 0.2, "{attribute}: {name} moves {worst:.3} SD");
        // The one-sided model: the median walk keeps its scores, the
        // one-armed styles do not.
        assert!(gaps[0][k][gaps[0][k].len() / 2].0 <= 0.2, "{attribute}");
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
