//! Loop, connect and blend on the shared Bandai Namco clips. Needs
//! `MOTIONSMITH_DATA` (the folder holding `bandai-namco-2/`); without it
//! every test says it is skipped and passes.

#[allow(dead_code)]
mod common;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::cycle::{CycleOptions, extract_cycle};
use motionsmith::domain::edit::{
    BlendOptions, ConnectOptions, LoopOptions, SeamMethod, blend, connect, loop_clip,
};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::motion::{
    continuous_euler, motion_root, root_position_channels, rotation_channels,
};

use common::data::{STYLES, clips_in, data_dir, style_path};

fn load(path: &std::path::Path) -> Bvh {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bvh::parse_bytes(&bytes, &BvhLimits::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn clip(dir: &std::path::Path, content: &str, style: &str) -> Bvh {
    load(&style_path(dir, content, style))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Rotation channels whose range is at least a tenth of the largest.
fn moving(cols: &[Vec<f64>], rotations: &[usize]) -> Vec<usize> {
    let range = |c: usize| {
        let (lo, hi) = cols[c]
            .iter()
            .fold((f64::MAX, f64::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
        hi - lo
    };
    let top = rotations.iter().map(|&c| range(c)).fold(0.0, f64::max);
    rotations
        .iter()
        .copied()
        .filter(|&c| range(c) >= 0.1 * top)
        .collect()
}

/// Fraction of the moving rotation channels whose step into `frame` is at
/// most 2.5 times their median step plus 0.5 degree.
fn calm_fraction(out: &Bvh, frame: usize) -> f64 {
    let cols = continuous_euler(out);
    let chans = moving(&cols, &rotation_channels(out));
    let ok = chans
        .iter()
        .filter(|&&c| {
            let steps: Vec<f64> = cols[c].windows(2).map(|w| (w[1] - w[0]).abs()).collect();
            (cols[c][frame] - cols[c][frame - 1]).abs() <= 2.5 * median(steps) + 0.5
        })
        .count();
    ok as f64 / chans.len() as f64
}

fn horizontal_distance(bvh: &Bvh, a: usize, b: usize) -> f64 {
    let root = root_position_channels(bvh);
    let layout = bvh.channel_layout();
    root.iter()
        .filter(|&&c| layout[c].1.axis != motionsmith::domain::bvh::Axis::Y)
        .map(|&c| (bvh.value(b, c) - bvh.value(a, c)).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn every_walk_loops_three_cycles_without_a_seam_jump_and_keeps_walking() {
    let Some(dir) = data_dir() else { return };
    let paths = clips_in(&dir.join("walk"));
    assert_eq!(paths.len(), 175);
    let mut worst = (1.0f64, String::new());
    for path in &paths {
        let walk = load(path);
        let (cycle, _) = extract_cycle(&walk, &CycleOptions::default(), &Never)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let o = LoopOptions {
            cycles: 3,
            ..LoopOptions::default()
        };
        let (out, report) =
            loop_clip(&cycle, &o).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let len = cycle.frames;
        assert_eq!(out.frames, 3 * len);
        assert_ne!(report.method, SeamMethod::Auto);
        for seam in [len, 2 * len] {
            let calm = calm_fraction(&out, seam);
            if calm < worst.0 {
                worst = (calm, path.display().to_string());
            }
            assert!(
                calm >= 0.9,
                "{}: seam {seam}: only {calm:.2} of the channels are calm",
                path.display()
            );
        }
        let one = horizontal_distance(&cycle, 0, len - 1);
        let three = horizontal_distance(&out, 0, 3 * len - 1);
        assert!(
            three >= 2.4 * one,
            "{}: three cycles {three:.1}, one {one:.1}",
            path.display()
        );
    }
    println!("worst calm fraction {:.3} ({})", worst.0, worst.1);
}

fn check_connect(first: &Bvh, second: &Bvh, what: &str) {
    let (out, report) = connect(first, second, &ConnectOptions::default())
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let seam = report.seam_frame;
    assert_eq!(seam, first.frames);
    assert!((3..=30).contains(&report.m), "{what}: m {}", report.m);
    let root = motion_root(&out);
    let offsets = out.channel_offsets();
    for (p, ch) in out.joints[root].channels.iter().enumerate() {
        if !ch.is_position() {
            continue;
        }
        let s = out.channel_series(offsets[root] + p);
        let steps: Vec<f64> = s.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        let step = steps[seam - 1];
        assert!(
            step <= 3.0 * median(steps.clone()),
            "{what}: root {ch} steps {step:.3} at the seam"
        );
    }
    let calm = calm_fraction(&out, seam);
    assert!(
        calm >= 0.9,
        "{what}: only {calm:.2} of the channels are calm at the seam"
    );
    println!(
        "{what}: m {} method {} calm {calm:.2}",
        report.m,
        report.method.name()
    );
}

#[test]
fn run_walk_and_wave_clips_connect_without_a_jump() {
    let Some(dir) = data_dir() else { return };
    for style in STYLES {
        let walk = clip(&dir, "walk", style);
        let run = clip(&dir, "run", style);
        let wave = clip(&dir, "wave-right-hand", style);
        check_connect(&run, &walk, &format!("run -> walk ({style})"));
        check_connect(&walk, &wave, &format!("walk -> wave ({style})"));
        check_connect(&walk, &run, &format!("walk -> run ({style})"));
    }
}

#[test]
fn a_real_walk_blended_with_itself_or_with_weight_zero_is_the_walk() {
    let Some(dir) = data_dir() else { return };
    let walk = clip(&dir, "walk", "normal");
    let other = clip(&dir, "walk", "elderly");
    for (pair, what) in [
        ([(&walk, 1.0), (&walk, 1.0)], "itself"),
        ([(&walk, 1.0), (&other, 0.0)], "weight zero"),
    ] {
        let (out, _) = blend(&pair, &BlendOptions::default()).unwrap();
        assert_eq!(out.frames, walk.frames, "{what}");
        for (k, (a, b)) in out.values.iter().zip(&walk.values).enumerate() {
            let diff = (a - b).abs();
            // 180 and -180 are the same angle.
            let diff = diff.min((diff - 360.0).abs());
            assert!(diff < 1e-6, "{what}: value {k}: {a} vs {b}");
        }
    }
}
