//! The whole method against the synthetic walker (known period and lead-in)
//! and against clips that must be refused.

use super::*;
use crate::domain::bvh::Axis;
use crate::domain::motion::rotation::euler_twin;
use crate::domain::rng::SplitMix64;
use crate::domain::synth::{self, FootModel, StyleShift, SynthMotion, WalkerParams};

fn walk(fps: f64, period: f64, lead: usize, cycles: f64, noise: f64, seed: u64) -> Bvh {
    let params = WalkerParams {
        fps,
        period_frames: period,
        lead_in_frames: lead,
        frames: lead + (cycles * period).ceil() as usize,
        noise_deg: noise,
        seed,
        // Periods of seconds at 140 cm/s are strides no planted leg
        // reaches; the period, not the feet, is under test.
        feet: FootModel::Swinging,
        ..WalkerParams::default()
    };
    synth::walker(&params).expect("valid walker parameters")
}

fn options_up_to(max_period_s: f64) -> CycleOptions {
    CycleOptions {
        max_period_s,
        ..CycleOptions::default()
    }
}

/// Runs the grid of the acceptance test: fps 24, 30, 120; periods 24 to
/// 150 frames; lead-ins 0, 45, 100; returns the reports with their cases.
fn walker_grid(noise: f64, seed0: u64) -> Vec<(f64, f64, usize, CycleReport, usize)> {
    let mut out = Vec::new();
    let mut seed = seed0;
    for fps in [24.0, 30.0, 120.0] {
        for period in [24.0, 37.0, 61.5, 90.0, 150.0] {
            for lead in [0, 45, 100] {
                seed += 1;
                let clip = walk(fps, period, lead, 4.5, noise, seed);
                // 24 frames at 120 fps is 0.2 s, 150 at 24 fps is 6.25 s.
                let opts = CycleOptions {
                    min_period_s: 0.15,
                    ..options_up_to(6.5)
                };
                let report = find_cycle(&clip, &opts, &Never)
                    .unwrap_or_else(|e| panic!("fps {fps} period {period} lead {lead}: {e}"));
                out.push((fps, period, lead, report, clip.frames));
            }
        }
    }
    out
}

#[test]
fn synthetic_walks_give_the_true_period_and_a_start_after_the_lead_in() {
    for (fps, period, lead, report, frames) in walker_grid(0.1, 10) {
        let case = format!("fps {fps} period {period} lead {lead}: {report:?}");
        assert_period_within_a_frame(&report, period, &case);
        assert!(report.start_frame >= lead, "{case}");
        assert!(
            report.start_frame + report.period_frames <= frames,
            "{case}"
        );
        assert!(report.score > 0.95, "{case}");
        assert!((report.period_s - report.period_frames_refined / fps).abs() < 1e-12);
    }
}

#[test]
fn with_a_degree_of_noise_the_start_is_past_nine_tenths_of_the_lead_in() {
    // The walker's lead-in blends in with a smoothstep: past 0.9 of it the
    // motion is within 3% of its full amplitude, less than 1 degree of noise
    // on the smaller channels, so the boundary is only that sharp.
    for (fps, period, lead, report, _) in walker_grid(1.0, 100) {
        let case = format!("fps {fps} period {period} lead {lead}: {report:?}");
        assert!(
            (report.period_frames as f64 - period).abs() <= 1.0,
            "{case}"
        );
        assert!(report.start_frame * 10 >= lead * 9, "{case}");
    }
}

#[test]
fn a_non_integer_period_is_refined_to_a_fraction_of_a_frame() {
    let clip = walk(30.0, 37.4, 20, 5.0, 0.0, 1);
    let report = find_cycle(&clip, &CycleOptions::default(), &Never).expect("periodic");
    assert!(
        (report.period_frames_refined - 37.4).abs() < 0.25,
        "{report:?}"
    );
}

#[test]
fn a_synthetic_run_and_a_wave_of_the_right_hand_are_found() {
    // (motion, period, frames, lead-in frames, noise in degrees)
    let found = |motion, period_frames: f64, frames, lead_in_frames, noise_deg| {
        let clip = synth::walker(&WalkerParams {
            motion,
            period_frames,
            frames,
            lead_in_frames,
            noise_deg,
            ..WalkerParams::default()
        })
        .expect("valid");
        let report = find_cycle(&clip, &CycleOptions::default(), &Never).expect("periodic");
        assert!(
            (report.period_frames as f64 - period_frames).abs() <= 1.0,
            "{motion:?}: {report:?}"
        );
        report
    };
    found(SynthMotion::Run, 21.0, 140, 30, 0.5);
    let report = found(SynthMotion::WaveRightHand, 40.0, 220, 40, 0.3);
    let right_arm = report
        .channels_used
        .iter()
        .filter(|l| {
            ["Shoulder_R.", "UpperArm_R.", "LowerArm_R.", "Hand_R."]
                .iter()
                .any(|j| l.starts_with(j))
        })
        .count();
    assert!(
        right_arm * 2 > report.channels_used.len(),
        "{:?}",
        report.channels_used
    );
}

#[test]
fn a_cmu_skeleton_at_120_fps_is_found_too() {
    let clip = synth::walker(&WalkerParams {
        lead_in_frames: 60,
        frames: 60 + 4 * 128,
        noise_deg: 0.5,
        ..WalkerParams::cmu()
    })
    .expect("valid");
    let report = find_cycle(&clip, &CycleOptions::default(), &Never).expect("periodic");
    assert!(
        (report.period_frames as f64 - 128.0).abs() <= 1.0,
        "{report:?}"
    );
    assert!(report.start_frame >= 60);
}

#[test]
fn the_extracted_clip_is_the_reported_frames_of_the_input() {
    let clip = walk(30.0, 32.0, 40, 4.0, 0.5, 3);
    let (cycle, report) = extract_cycle(&clip, &CycleOptions::default(), &Never).expect("periodic");
    assert_eq!(cycle.frames, report.period_frames);
    assert_eq!(cycle.joints, clip.joints);
    assert_eq!(cycle.frame(0), clip.frame(report.start_frame));
    assert_eq!(
        cycle.frame(cycle.frames - 1),
        clip.frame(report.start_frame + report.period_frames - 1)
    );
}

#[test]
fn synthetic_cycles_close_and_the_cut_adjustment_keeps_the_score() {
    for (i, period) in [28.0, 33.3, 41.7].into_iter().enumerate() {
        let clip = walk(30.0, period, 30, 5.0, 0.5, 40 + i as u64);
        let report = find_cycle(&clip, &CycleOptions::default(), &Never).expect("periodic");
        assert!(report.seam_ratio <= 3.0, "{report:?}");
        let plain = find_cycle(
            &clip,
            &CycleOptions {
                refine_cut: false,
                ..CycleOptions::default()
            },
            &Never,
        )
        .expect("periodic");
        assert_eq!(plain.start_frame, report.search_start_frame);
        assert_eq!(plain.period_frames, report.search_period_frames);
        assert!(report.score >= plain.score - CycleOptions::default().cut_score_tolerance);
        assert!(report.start_frame.abs_diff(plain.start_frame) <= 2);
        assert!(report.period_frames.abs_diff(plain.period_frames) <= 1);
    }
}

#[test]
fn the_curve_is_returned_on_request_and_peaks_at_the_period() {
    let clip = walk(30.0, 32.0, 0, 4.0, 0.5, 5);
    let opts = CycleOptions {
        include_curve: true,
        refine_cut: false,
        ..CycleOptions::default()
    };
    let report = find_cycle(&clip, &opts, &Never).expect("periodic");
    let curve = report.curve.as_ref().expect("asked for");
    assert!((curve[0] - 1.0).abs() < 1e-9);
    assert!((curve[report.period_frames] - report.score).abs() < 1e-9);
    assert!(
        curve[report.period_frames / 2] < 0.0,
        "half a stride is anti-correlated"
    );
    assert_eq!(
        find_cycle(&clip, &CycleOptions::default(), &Never)
            .expect("periodic")
            .curve,
        None
    );
}

#[test]
fn an_euler_twin_flip_does_not_shrink_the_channel_selection() {
    let clip = walk(30.0, 32.0, 0, 5.0, 0.5, 6);
    let mut flipped = clip.clone();
    let head = flipped.joint_index("Head").expect("Head");
    let first = flipped.channel_offsets()[head] + 3;
    for f in 40..70 {
        let row = flipped.frame_mut(f);
        let t = euler_twin([row[first], row[first + 1], row[first + 2]]);
        for i in 0..3 {
            row[first + i] = crate::domain::motion::wrap_degrees(t[i]);
        }
    }
    let a = find_cycle(&clip, &CycleOptions::default(), &Never).expect("periodic");
    let b = find_cycle(&flipped, &CycleOptions::default(), &Never).expect("periodic");
    assert_eq!(a.channels_used, b.channels_used);
    assert_eq!(a.period_frames, b.period_frames);
}

#[test]
fn steps_that_look_alike_do_not_halve_the_stride() {
    // Mostly step-periodic channels (a symmetric pair summed), with a small
    // stride component: the first peak is a step, the cycle is a stride.
    let period = 36.0;
    let cols: Vec<Vec<f64>> = (0..4)
        .map(|k| {
            (0..200)
                .map(|f| {
                    let w = std::f64::consts::TAU * f as f64 / period;
                    20.0 * (2.0 * w + k as f64).sin() + 9.0 * (w + 0.5 * k as f64).sin()
                })
                .collect()
        })
        .collect();
    let report =
        find_cycle_in_columns(&cols, 1.0 / 30.0, &CycleOptions::default()).expect("periodic");
    assert_eq!(report.period_frames, 36);
    assert_eq!(
        report.channels_used,
        vec!["column 0", "column 1", "column 2", "column 3"]
    );
}

#[test]
fn independent_noise_on_every_channel_is_not_periodic() {
    let mut rng = SplitMix64::new(77);
    let cols: Vec<Vec<f64>> = (0..30)
        .map(|_| (0..300).map(|_| 10.0 * rng.normal()).collect())
        .collect();
    let err =
        find_cycle_in_columns(&cols, 1.0 / 30.0, &CycleOptions::default()).expect_err("noise");
    assert_not_periodic(&err);
}

#[test]
fn a_single_slow_sweep_of_every_joint_is_not_periodic() {
    let mut clip = walk(30.0, 32.0, 0, 8.0, 0.0, 1);
    let frames = clip.frames;
    for c in crate::domain::motion::rotation_channels(&clip) {
        let series: Vec<f64> = (0..frames)
            .map(|f| {
                10.0 + 60.0
                    * (std::f64::consts::PI * f as f64 / frames as f64).sin()
                    * (1.0 + c as f64 / 100.0)
            })
            .collect();
        clip.set_channel_series(c, &series);
    }
    let err = find_cycle(&clip, &CycleOptions::default(), &Never).expect_err("a sweep");
    assert_not_periodic(&err);
}

#[test]
fn a_clip_too_short_for_two_cycles_says_so() {
    // Two cycles of the shortest period (0.25 s, 8 frames at 30 fps) is the least.
    let clip = walk(30.0, 32.0, 0, 0.45, 0.0, 1);
    match find_cycle(&clip, &CycleOptions::default(), &Never) {
        Err(CycleError::TooShort { frames, needed }) => {
            assert_eq!(frames, 15);
            assert_eq!(needed, 16);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        find_cycle_in_columns(&[], 1.0 / 30.0, &CycleOptions::default()),
        Err(CycleError::TooShort { frames: 0, .. })
    ));
}

#[test]
fn a_still_pose_has_no_moving_channels() {
    let cols = vec![vec![12.0; 120]; 6];
    assert_eq!(
        find_cycle_in_columns(&cols, 1.0 / 30.0, &CycleOptions::default()),
        Err(CycleError::NoMovingChannels)
    );
}

#[test]
fn bad_options_and_bad_columns_are_refused_with_the_field_named() {
    let cols = vec![vec![0.0; 100]; 2];
    let bad = |opts: CycleOptions| match find_cycle_in_columns(&cols, 1.0 / 30.0, &opts) {
        Err(CycleError::InvalidOption { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let d = CycleOptions::default;
    assert_eq!(
        bad(CycleOptions {
            epsilon: 0.0,
            ..d()
        }),
        "epsilon"
    );
    assert_eq!(
        bad(CycleOptions {
            epsilon: f64::NAN,
            ..d()
        }),
        "epsilon"
    );
    assert_eq!(
        bad(CycleOptions {
            min_period_s: -1.0,
            ..d()
        }),
        "min_period_s"
    );
    assert_eq!(
        bad(CycleOptions {
            max_period_s: 0.1,
            ..d()
        }),
        "max_period_s"
    );
    assert_eq!(
        bad(CycleOptions {
            threshold: 2.0,
            ..d()
        }),
        "threshold"
    );
    assert_eq!(
        bad(CycleOptions {
            min_period_s: 1000.0,
            max_period_s: 1000.0,
            ..d()
        }),
        "min_period_s"
    );
    let ragged = vec![vec![0.0; 100], vec![0.0; 99]];
    assert!(matches!(
        find_cycle_in_columns(&ragged, 1.0 / 30.0, &d()),
        Err(CycleError::RaggedColumns {
            column: 1,
            len: 99,
            expected: 100
        })
    ));
    let mut nan = vec![vec![0.0; 100]; 2];
    nan[1][7] = f64::NAN;
    assert!(matches!(
        find_cycle_in_columns(&nan, 1.0 / 30.0, &d()),
        Err(CycleError::NonFinite {
            column: 1,
            frame: 7
        })
    ));
}

#[test]
fn a_huge_period_range_on_a_long_clip_stays_bounded() {
    // max_period_s far beyond the clip: lags are capped by half the clip.
    let clip = walk(30.0, 30.0, 0, 12.0, 0.3, 8);
    let report = find_cycle(&clip, &options_up_to(1.0e6), &Never).expect("periodic");
    assert!(
        (report.period_frames as f64 - 30.0).abs() <= 1.0,
        "{report:?}"
    );
}

#[test]
fn a_large_non_periodic_ending_is_trimmed_off_the_analysed_stretch() {
    // A 24-frame oscillation for 160 frames, then the limb swings far away
    // and stays there (lowering the arm after a wave).
    let cols: Vec<Vec<f64>> = (0..3)
        .map(|k| {
            (0..220)
                .map(|f| {
                    let w = std::f64::consts::TAU * f as f64 / 24.0 + k as f64;
                    let away = if f < 160 {
                        0.0
                    } else {
                        150.0 * ((f - 160) as f64 / 30.0).min(1.0)
                    };
                    15.0 * w.sin() + away
                })
                .collect()
        })
        .collect();
    let trimmed =
        find_cycle_in_columns(&cols, 1.0 / 30.0, &CycleOptions::default()).expect("periodic");
    assert_eq!(trimmed.period_frames, 24, "{trimmed:?}");
    // The stretch leaves out the swing away and still holds two cycles.
    assert!(trimmed.end_frame <= 175, "{trimmed:?}");
    assert!(trimmed.end_frame - trimmed.start_frame >= 48, "{trimmed:?}");
    assert!(trimmed.start_frame + trimmed.period_frames <= 160);
    let literal = CycleOptions {
        trim_end: false,
        ..CycleOptions::default()
    };
    let whole = find_cycle_in_columns(&cols, 1.0 / 30.0, &literal);
    assert!(
        whole
            .as_ref()
            .map_or(true, |r| r.end_frame == 220 && r.score < trimmed.score),
        "{whole:?}"
    );
}

/// Says stop after a given number of questions.
struct StopAfter(std::sync::atomic::AtomicUsize);

impl Interrupt for StopAfter {
    fn interrupted(&self) -> bool {
        use std::sync::atomic::Ordering;
        self.0
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
            .is_err()
    }
}

#[test]
fn an_interrupt_stops_the_search_and_no_interrupt_changes_nothing() {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let clip = walk(30.0, 33.0, 20, 6.0, 0.2, 77);
    let opts = CycleOptions::default();
    let plain = find_cycle(&clip, &opts, &Never).expect("a cycle");
    // Allowed to run to the end: the same answer as without an interrupt.
    let patient = StopAfter(AtomicUsize::new(usize::MAX));
    assert_eq!(find_cycle(&clip, &opts, &patient), Ok(plain.clone()));
    // A raised flag stops at the first check; a budget of a few start
    // frames stops part way.
    let flag = AtomicBool::new(true);
    assert_eq!(
        find_cycle(&clip, &opts, &flag),
        Err(CycleError::Interrupted)
    );
    let impatient = StopAfter(AtomicUsize::new(5));
    assert_eq!(
        extract_cycle(&clip, &opts, &impatient).map(|(_, r)| r),
        Err(CycleError::Interrupted)
    );
}

/// The cut's length and the refined period are both within a frame of
/// `period`.
fn assert_period_within_a_frame(report: &CycleReport, period: f64, case: &str) {
    assert!(
        (report.period_frames as f64 - period).abs() <= 1.0,
        "{case}"
    );
    assert!(
        (report.period_frames_refined - period).abs() <= 1.0,
        "{case}"
    );
}

/// The refusal of a clip without a periodic motion.
fn assert_not_periodic(err: &CycleError) {
    assert!(
        matches!(
            err,
            CycleError::NotPeriodic { .. } | CycleError::NoPeak { .. }
        ),
        "{err:?}"
    );
}

/// A walk whose frames go over from `from` to `to` (same skeleton, period
/// and length) between the frames `fade[0]` and `fade[1]`, value by value:
/// a slow drift when the fade spans the clip, a change of style mid-clip
/// when it is short.
fn crossfade(from: &WalkerParams, to: &WalkerParams, fade: [usize; 2]) -> Bvh {
    let a = synth::walker(from).expect("valid walker parameters");
    let b = synth::walker(to).expect("valid walker parameters");
    let mut out = a.clone();
    let span = (fade[1] - fade[0]).max(1) as f64;
    for f in 0..out.frames {
        let w = (f.saturating_sub(fade[0]) as f64 / span).min(1.0);
        let (ra, rb) = (a.frame(f), b.frame(f));
        for (c, v) in out.frame_mut(f).iter_mut().enumerate() {
            *v = (1.0 - w) * ra[c] + w * rb[c];
        }
    }
    out
}

/// The walks that make closing hard, at 24, 30 and 120 fps, with a stride of
/// about 1.1 s: (name, true period in frames, clip).
fn hard_to_close() -> Vec<(String, f64, Bvh)> {
    let mut out = Vec::new();
    for (fps, period) in [(24.0, 26.5), (30.0, 33.0), (120.0, 132.0)] {
        let base = WalkerParams {
            fps,
            period_frames: period,
            lead_in_frames: (period * 0.8) as usize,
            frames: (period * 7.0) as usize,
            noise_deg: 0.2,
            seed: fps as u64,
            ..WalkerParams::default()
        };
        let frames = base.frames;
        // Amplitude from 0.8 to 1.2 of the walker's over the whole clip.
        let drift = crossfade(
            &WalkerParams {
                amplitude_scale: 0.8,
                ..base.clone()
            },
            &WalkerParams {
                amplitude_scale: 1.2,
                ..base.clone()
            },
            [base.lead_in_frames, frames],
        );
        out.push((format!("drift at {fps} fps"), period, drift));
        // Arms lower and knees more bent from the middle on, over a third of
        // a stride.
        let styled = WalkerParams {
            styles: vec![
                StyleShift::new("UpperArm_L", Axis::Z, 8.0),
                StyleShift::new("UpperArm_R", Axis::Z, -8.0),
                StyleShift::new("LowerLeg_L", Axis::X, 6.0),
                StyleShift::new("LowerLeg_R", Axis::X, 6.0),
                StyleShift::new("Spine", Axis::X, 5.0),
            ],
            ..base.clone()
        };
        let middle = frames / 2;
        let change = crossfade(&base, &styled, [middle, middle + (period / 3.0) as usize]);
        out.push((format!("style change at {fps} fps"), period, change));
        let noisy = synth::walker(&WalkerParams {
            noise_deg: 1.0,
            ..base.clone()
        })
        .expect("valid walker parameters");
        out.push((format!("1 degree of noise at {fps} fps"), period, noisy));
    }
    out
}

#[test]
fn walks_that_drift_change_style_or_are_noisy_give_a_closing_cut_and_their_period() {
    for (name, period, clip) in hard_to_close() {
        let report = find_cycle(&clip, &CycleOptions::default(), &Never)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let case = format!("{name}: {report:?}");
        assert!(report.seam_ratio <= 3.0, "{case}");
        assert!(report.open_seam.is_none(), "{case}");
        assert_period_within_a_frame(&report, period, &case);
    }
}

#[test]
fn a_seam_that_cannot_close_is_searched_wider_and_then_reported_with_its_channels() {
    // Two channels swing with a period of 24 frames; three climb 0.3 degree
    // a frame while they wobble with it: every cycle of those ends about 7
    // degrees above where it started, whatever the cut.
    let cols: Vec<Vec<f64>> = (0..5)
        .map(|k| {
            (0..200)
                .map(|f| {
                    let w = std::f64::consts::TAU * f as f64 / 24.0 + 0.7 * k as f64;
                    if k < 2 {
                        15.0 * w.sin()
                    } else {
                        0.3 * f as f64 + 3.0 * w.sin()
                    }
                })
                .collect()
        })
        .collect();
    let report =
        find_cycle_in_columns(&cols, 1.0 / 30.0, &CycleOptions::default()).expect("periodic");
    // The wider search may shorten the cut by a frame (a smaller climb).
    assert!(report.period_frames.abs_diff(24) <= 1, "{report:?}");
    assert!(
        (report.period_frames_refined - 24.0).abs() < 0.1,
        "{report:?}"
    );
    let tried = report
        .closing_search
        .as_ref()
        .expect("the wider search ran");
    assert!(tried.seam_ratio_before > 3.0, "{tried:?}");
    // Two frames either side of the cut's length at least (a sixteenth of 24).
    let [shortest, longest] = tried.period_frames;
    assert!(
        shortest <= 24 && longest >= 24 && longest - shortest >= 4,
        "{tried:?}"
    );
    assert!(
        tried.start_frames[1] - tried.start_frames[0] >= 48,
        "{tried:?}"
    );
    let open = report.open_seam.as_ref().expect("the seam stays open");
    assert_eq!(open.seam_ratio, report.seam_ratio);
    assert!(open.seam_ratio > 3.0 && open.limit == 3.0, "{open:?}");
    assert!(!open.jumps.is_empty(), "{open:?}");
    for pair in open.jumps.windows(2) {
        assert!(pair[0].ratio >= pair[1].ratio, "{open:?}");
    }
    let mut jumping: Vec<usize> = Vec::new();
    for jump in &open.jumps {
        let c: usize = jump.channel["column ".len()..]
            .parse()
            .expect("a column label");
        let (s, e) = (
            report.start_frame,
            report.start_frame + report.period_frames - 1,
        );
        assert!(
            (jump.step_deg - (cols[c][s] - cols[c][e])).abs() < 1e-9,
            "{jump:?}"
        );
        assert!(jump.step_deg < -4.0 && jump.ratio > 3.0, "{jump:?}");
        jumping.push(c);
    }
    jumping.sort_unstable();
    assert_eq!(jumping, vec![2, 3, 4], "{open:?}");
    // Without the cut adjustments nothing is searched, and the warning stays.
    let literal = CycleOptions {
        refine_cut: false,
        ..CycleOptions::default()
    };
    let plain = find_cycle_in_columns(&cols, 1.0 / 30.0, &literal).expect("periodic");
    assert!(plain.closing_search.is_none());
    assert!(plain.open_seam.is_some());
    // A limit above the seam ratio means no search and no warning.
    let lenient = CycleOptions {
        seam_ratio_limit: tried.seam_ratio_before + 1.0,
        ..CycleOptions::default()
    };
    let calm = find_cycle_in_columns(&cols, 1.0 / 30.0, &lenient).expect("periodic");
    assert!(
        calm.closing_search.is_none() && calm.open_seam.is_none(),
        "{calm:?}"
    );
}

#[test]
fn cuts_that_close_at_once_are_not_searched_further() {
    let clip = walk(30.0, 32.0, 20, 5.0, 0.3, 9);
    let report = find_cycle(&clip, &CycleOptions::default(), &Never).expect("periodic");
    assert!(report.seam_ratio <= 3.0, "{report:?}");
    assert_eq!((report.closing_search, report.open_seam), (None, None));
}

#[test]
fn the_first_1_4_s_of_a_120_fps_run_give_the_stride() {
    // 168 frames: two strides of 84 frames (0.7 s), or a little more than
    // two of the shorter ones.
    for (period, seed) in [(84.0, 1), (81.5, 2), (78.0, 3)] {
        let clip = synth::walker(&WalkerParams {
            motion: SynthMotion::Run,
            fps: 120.0,
            period_frames: period,
            frames: 168,
            noise_deg: 0.5,
            seed,
            ..WalkerParams::default()
        })
        .expect("valid");
        let report = find_cycle(&clip, &CycleOptions::default(), &Never)
            .unwrap_or_else(|e| panic!("period {period}: {e}"));
        assert!(
            (report.period_frames as f64 - period).abs() <= 2.0,
            "period {period}: {report:?}"
        );
        assert!(report.start_frame + report.period_frames <= 168);
    }
}

#[test]
fn a_clip_of_two_cycles_gives_its_period_down_to_twice_the_period_less_the_window() {
    // Two channels, period 25 frames at 30 fps, 50 frames in all.
    let columns = |frames: usize| -> Vec<Vec<f64>> {
        (0..2)
            .map(|k| {
                (0..frames)
                    .map(|f| {
                        let w = std::f64::consts::TAU * f as f64 / 25.0 + k as f64;
                        20.0 * w.sin() + 6.0 * (2.0 * w).cos()
                    })
                    .collect()
            })
            .collect()
    };
    let report = find_cycle_in_columns(&columns(50), 1.0 / 30.0, &CycleOptions::default())
        .expect("two cycles");
    assert_eq!(report.period_frames, 25, "{report:?}");
    assert_eq!(report.start_frame, 0, "{report:?}");
    // The windows at the peak may fall short of a cycle by the derivative's
    // half window (2 frames at 30 fps), no more: at 45 frames the period is
    // out of sight.
    let short = find_cycle_in_columns(&columns(46), 1.0 / 30.0, &CycleOptions::default())
        .expect("still two cycles less two frames");
    assert_eq!(short.period_frames, 25, "{short:?}");
    assert!(
        find_cycle_in_columns(&columns(45), 1.0 / 30.0, &CycleOptions::default())
            .map_or(true, |r| r.period_frames != 25)
    );
}
