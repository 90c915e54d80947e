//! Linear resampling of one series: open stretches keep their ends, cycles
//! continue across the wrap with their drift.

use motionsmith::domain::motion::{self, resample_cycle_linear, resample_linear};
use motionsmith::domain::synth::WalkerParams;

use super::walk;

#[test]
fn open_resampling_reproduces_a_line_exactly_and_keeps_both_ends() {
    let n = 50;
    let line: Vec<f64> = (0..n).map(|f| 3.0 - 0.7 * f as f64).collect();
    for frames in [2usize, 17, 50, 97, 301] {
        let out = resample_linear(&line, frames);
        assert_eq!(out.len(), frames);
        assert_eq!(out[0], line[0]);
        assert!((out[frames - 1] - line[n - 1]).abs() < 1e-12);
        for (k, v) in out.iter().enumerate() {
            let t = (k * (n - 1)) as f64 / (frames - 1) as f64;
            assert!((v - (3.0 - 0.7 * t)).abs() < 1e-9, "frames {frames} k {k}");
        }
    }
}

#[test]
fn resampling_to_the_same_length_is_the_identity_and_one_sample_repeats() {
    let clip = walk(WalkerParams::default());
    for col in motion::continuous_euler(&clip) {
        assert_eq!(resample_linear(&col, col.len()), col);
        assert_eq!(resample_cycle_linear(&col, col.len(), 0.0), col);
    }
    assert_eq!(resample_linear(&[4.0], 3), vec![4.0; 3]);
    assert_eq!(resample_linear(&[4.0, 9.0], 1), vec![4.0]);
}

#[test]
fn a_cycle_resampled_at_twice_the_rate_keeps_every_sample_and_continues_with_its_drift() {
    let cycle: Vec<f64> = (0..30)
        .map(|f| 5.0 * f as f64 + 10.0 * (f as f64 * std::f64::consts::TAU / 30.0).sin())
        .collect();
    let drift = 150.0;
    let twice = resample_cycle_linear(&cycle, 60, drift);
    for (k, v) in cycle.iter().enumerate() {
        assert_eq!(twice[2 * k], *v);
    }
    // The last new sample lies halfway to the next cycle's first frame.
    assert!((twice[59] - 0.5 * (cycle[29] + cycle[0] + drift)).abs() < 1e-12);
    // A drifting line resampled as a cycle is the same line, finer.
    let line: Vec<f64> = (0..30).map(|f| 2.0 * f as f64).collect();
    let finer = resample_cycle_linear(&line, 45, 60.0);
    for (k, v) in finer.iter().enumerate() {
        assert!((v - 2.0 * k as f64 * 30.0 / 45.0).abs() < 1e-9);
    }
}
