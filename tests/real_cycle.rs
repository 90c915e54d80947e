//! Cycle extraction on the real Bandai Namco clips under `$MOTIONSMITH_DATA`
//! (175 walks from a stand, 14 runs, 14 right-hand waves). Prints the
//! distribution of periods by style and the seam ratios of the cuts (run
//! with `--nocapture` to see them).

#[allow(dead_code)]
mod common;

use std::collections::BTreeMap;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::cycle::{self, CycleOptions, CycleReport};
use motionsmith::domain::interrupt::Never;

use common::data::{clips_in, data_dir, file_name};

/// Every clip of one folder with its style (`dataset-2_walk_<style>_001.bvh`).
fn clips(sub: &str) -> Option<Vec<(String, String, Bvh)>> {
    let root = data_dir()?;
    let out = clips_in(&root.join(sub))
        .iter()
        .map(|path| {
            let name = file_name(path);
            let style = name.split('_').nth(2).unwrap_or("?").to_string();
            let text = std::fs::read_to_string(path).expect("clip is readable");
            let clip =
                bvh::parse(&text, &BvhLimits::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, style, clip)
        })
        .collect();
    Some(out)
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

fn is_right_arm(label: &str) -> bool {
    ["Shoulder_R.", "UpperArm_R.", "LowerArm_R.", "Hand_R."]
        .iter()
        .any(|j| label.starts_with(j))
}

#[test]
fn every_real_walk_has_a_stride_between_0_7_and_1_7_s_and_the_cut_closes() {
    let Some(walks) = clips("walk") else { return };
    assert_eq!(walks.len(), 175);
    let opts = CycleOptions::default();
    let mut by_style: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut seams = Vec::new();
    let mut search_seams = Vec::new();
    let mut bad = Vec::new();
    let mut reports = Vec::new();
    for (name, style, clip) in &walks {
        let report: CycleReport =
            cycle::find_cycle(clip, &opts, &Never).unwrap_or_else(|e| panic!("{name}: {e}"));
        if !(0.7..=1.7).contains(&report.period_s) {
            bad.push(format!(
                "{name}: {:.3} s from frame {}",
                report.period_s, report.start_frame
            ));
        }
        assert!(report.start_frame + report.period_frames <= clip.frames);
        by_style
            .entry(style.clone())
            .or_default()
            .push(report.period_s);
        seams.push(report.seam_ratio);
        search_seams.push(report.search_seam_ratio);
        reports.push(report);
    }
    closing_cuts("walks", &reports);
    for (style, periods) in by_style.iter_mut() {
        periods.sort_by(f64::total_cmp);
        eprintln!(
            "walk {style:>10}: n {:3}  period s min {:.3}  median {:.3}  max {:.3}",
            periods.len(),
            periods[0],
            quantile(periods, 0.5),
            periods[periods.len() - 1]
        );
    }
    let mut all: Vec<f64> = by_style.values().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    eprintln!(
        "walk        all: n {:3}  period s min {:.3}  median {:.3}  max {:.3}",
        all.len(),
        all[0],
        quantile(&all, 0.5),
        all[all.len() - 1]
    );
    seams.sort_by(f64::total_cmp);
    search_seams.sort_by(f64::total_cmp);
    eprintln!(
        "seam ratio: median {:.2}, 95th percentile {:.2}, max {:.2} (before the cut adjustment: {:.2}, {:.2}, {:.2})",
        quantile(&seams, 0.5),
        quantile(&seams, 0.95),
        seams[seams.len() - 1],
        quantile(&search_seams, 0.5),
        quantile(&search_seams, 0.95),
        search_seams[search_seams.len() - 1]
    );
    assert!(bad.is_empty(), "periods outside 0.7..1.7 s: {bad:#?}");
    let closing = seams.iter().filter(|&&r| r <= 3.0).count();
    assert_eq!(
        closing,
        seams.len(),
        "only {closing} of {} cuts close (seam ratio <= 3)",
        seams.len()
    );
}

/// Seam ratios of a set's reports: how many close (at most 3), the worst,
/// printed; and every report's warning says exactly when it does not close.
fn closing_cuts(set: &str, reports: &[CycleReport]) -> usize {
    let mut worst: f64 = 0.0;
    let mut widened = 0;
    for r in reports {
        worst = worst.max(r.seam_ratio);
        widened += usize::from(r.closing_search.is_some());
        assert_eq!(r.open_seam.is_some(), r.seam_ratio > 3.0, "{r:?}");
        if let Some(open) = &r.open_seam {
            assert!(!open.jumps.is_empty(), "{r:?}");
        }
    }
    let closing = reports.iter().filter(|r| r.seam_ratio <= 3.0).count();
    eprintln!(
        "{set}: {closing} of {} cuts close (seam ratio <= 3), worst {worst:.2}; the wider search ran on {widened}",
        reports.len()
    );
    closing
}

#[test]
fn at_least_13_of_the_14_real_runs_have_a_stride_between_0_45_and_1_s() {
    let Some(runs) = clips("run") else { return };
    assert_eq!(runs.len(), 14);
    let mut good = 0;
    let mut reports = Vec::new();
    for (name, _, clip) in &runs {
        match cycle::find_cycle(clip, &CycleOptions::default(), &Never) {
            Ok(r) => {
                eprintln!(
                    "{name}: {} frames, period {:.3} s from frame {}, score {:.3}, seam {:.2}",
                    clip.frames, r.period_s, r.start_frame, r.score, r.seam_ratio
                );
                if (0.45..=1.0).contains(&r.period_s) {
                    good += 1;
                }
                reports.push(r);
            }
            Err(e) => eprintln!("{name}: {} frames, {e}", clip.frames),
        }
    }
    assert!(good >= 13, "{good} of 14 runs in range");
    assert_eq!(closing_cuts("runs", &reports), 14);
}

#[test]
fn two_strides_cut_from_each_real_run_give_the_runs_period() {
    let Some(runs) = clips("run") else { return };
    for (name, _, clip) in &runs {
        let whole = cycle::find_cycle(clip, &CycleOptions::default(), &Never)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (start, period) = (whole.start_frame, whole.period_frames);
        // Two strides from the cycle's start, or the last two of the clip
        // where the cycle starts late.
        let from = start.min(clip.frames.saturating_sub(2 * period));
        let short = clip.slice_frames(from, from + 2 * period);
        let r = cycle::find_cycle(&short, &CycleOptions::default(), &Never)
            .unwrap_or_else(|e| panic!("{name}: two strides from frame {from}: {e}"));
        eprintln!(
            "{name}: two strides of {period} frames from frame {from}: period {} frames (refined {:.2})",
            r.period_frames, r.period_frames_refined
        );
        assert!(
            r.period_frames.abs_diff(period) <= 2,
            "{name}: {period} frames in the whole clip, {r:?} in two strides"
        );
    }
}

#[test]
fn real_right_hand_waves_use_mostly_the_right_arm_and_mostly_find_a_period() {
    let Some(waves) = clips("wave-right-hand") else {
        return;
    };
    assert_eq!(waves.len(), 14);
    let mut good = 0;
    let (mut arm_total, mut used_total, mut arm_majority) = (0, 0, 0);
    let mut reports = Vec::new();
    for (name, _, clip) in &waves {
        match cycle::find_cycle(clip, &CycleOptions::default(), &Never) {
            Ok(r) => {
                let arm = r.channels_used.iter().filter(|l| is_right_arm(l)).count();
                eprintln!(
                    "{name}: period {:.3} s from frame {} (stretch ends {} of {}), score {:.3}, seam {:.2}, {arm} of {} channels on the right arm",
                    r.period_s,
                    r.start_frame,
                    r.end_frame,
                    clip.frames,
                    r.score,
                    r.seam_ratio,
                    r.channels_used.len()
                );
                // The four right-arm joints have 11 moving rotation channels.
                assert!(arm >= 7, "{name}: {:?}", r.channels_used);
                arm_total += arm;
                used_total += r.channels_used.len();
                if arm * 2 > r.channels_used.len() {
                    arm_majority += 1;
                }
                if (0.3..=2.5).contains(&r.period_s) {
                    good += 1;
                }
                reports.push(r);
            }
            Err(e) => eprintln!("{name}: {e}"),
        }
    }
    eprintln!(
        "right arm: {arm_total} of {used_total} channels used; the majority in {arm_majority} of 14 waves"
    );
    assert!(arm_total * 2 > used_total, "{arm_total} of {used_total}");
    assert!(good >= 12, "{good} of 14 waves with a period in 0.3..2.5 s");
    assert!(closing_cuts("waves", &reports) >= 13);
}

#[test]
fn with_an_energy_share_of_0_9_the_waves_are_measured_on_the_waving_arm() {
    let Some(waves) = clips("wave-right-hand") else {
        return;
    };
    let opts = CycleOptions {
        energy_share: 0.9,
        ..CycleOptions::default()
    };
    let (mut arm_total, mut used_total, mut arm_majority, mut good) = (0, 0, 0, 0);
    for (name, _, clip) in &waves {
        let Ok(r) = cycle::find_cycle(clip, &opts, &Never) else {
            continue;
        };
        let arm = r.channels_used.iter().filter(|l| is_right_arm(l)).count();
        // At least half of every wave's channels are the waving arm's (10 of
        // 27 in the worst wave when every channel over epsilon is kept).
        assert!(
            arm * 2 >= r.channels_used.len(),
            "{name}: {:?}",
            r.channels_used
        );
        arm_total += arm;
        used_total += r.channels_used.len();
        arm_majority += usize::from(arm * 2 > r.channels_used.len());
        good += usize::from((0.3..=2.5).contains(&r.period_s));
    }
    eprintln!(
        "energy share 0.9: right arm {arm_total} of {used_total}; the majority in {arm_majority} of 14"
    );
    assert!(
        arm_total * 3 >= used_total * 2,
        "{arm_total} of {used_total}"
    );
    assert!(
        arm_majority >= 11,
        "the right arm is the majority in {arm_majority} of 14"
    );
    assert!(good >= 12, "{good} of 14 waves with a period in 0.3..2.5 s");
}
