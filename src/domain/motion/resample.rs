//! Linear resampling of one channel series to another number of frames,
//! keeping its duration. Two readings of a series:
//! - [`resample_linear`]: an open stretch. Output frame k sits at source
//!   time `k * (n - 1) / (frames - 1)` (frames): the first and last frames
//!   are kept.
//! - [`resample_cycle_linear`]: ONE PERIOD of a loop. Output frame k sits at
//!   source time `k * n / frames`, and the frame after the last is the first
//!   plus the cycle's `drift` (the root advancing a stride; 0 for angles).
//!
//! Both interpolate linearly between neighbouring frames: blending and the
//! gait vectors are defined on these samples. (Seam repair has its own
//! interpolants in `edit::interpolate`.)
//!
//! ```
//! use motionsmith::domain::motion::{resample_cycle_linear, resample_linear};
//! assert_eq!(resample_linear(&[0.0, 10.0], 3), vec![0.0, 5.0, 10.0]);
//! assert_eq!(resample_cycle_linear(&[0.0, 10.0], 4, 20.0), vec![0.0, 5.0, 10.0, 15.0]);
//! ```

/// Resamples an open series to `frames` samples spanning the same first and
/// last frame (values in the series' units). A single sample, or a single
/// output frame, repeats the first value.
pub fn resample_linear(series: &[f64], frames: usize) -> Vec<f64> {
    let len = series.len();
    if len == frames {
        return series.to_vec();
    }
    if len == 1 || frames == 1 {
        return vec![series[0]; frames];
    }
    let scale = (len - 1) as f64 / (frames - 1) as f64;
    (0..frames)
        .map(|f| {
            let u = f as f64 * scale;
            let k = (u.floor() as usize).min(len - 2);
            let t = u - k as f64;
            series[k] + (series[k + 1] - series[k]) * t
        })
        .collect()
}

/// Samples one cycle of `series.len()` frames at `frames` evenly spaced
/// phases, linearly, treating frame `len` as `series[0] + drift` (`drift`
/// in the series' units per cycle).
pub fn resample_cycle_linear(series: &[f64], frames: usize, drift: f64) -> Vec<f64> {
    resample_cycle_linear_from(series, frames, 0.0, drift)
}

/// [`resample_cycle_linear`] read from phase `start` (frames of the series,
/// taken modulo the cycle's length) on: output frame `i` is the cycle at
/// `start + i * len / frames`, frames read past the cycle's end being
/// `drift` higher.
pub fn resample_cycle_linear_from(
    series: &[f64],
    frames: usize,
    start: f64,
    drift: f64,
) -> Vec<f64> {
    let t_len = series.len();
    let period = t_len as f64;
    let start = start.rem_euclid(period);
    (0..frames)
        .map(|i| {
            let mut t = start + i as f64 * period / frames as f64;
            let wrapped = t >= period;
            if wrapped {
                t -= period;
            }
            let i0 = (t.floor() as usize).min(t_len - 1);
            let w = t - i0 as f64;
            let next = if i0 + 1 < t_len {
                series[i0 + 1]
            } else {
                series[0] + drift
            };
            let v = series[i0] * (1.0 - w) + next * w;
            if wrapped && drift != 0.0 {
                v + drift
            } else {
                v
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cycle_read_from_a_whole_frame_is_the_cycle_rotated_and_drift_carries_over_the_wrap() {
        let series = [0.0, 10.0, 30.0, 60.0];
        assert_eq!(
            resample_cycle_linear_from(&series, 4, 1.0, 0.0),
            vec![10.0, 30.0, 60.0, 0.0]
        );
        // One cycle later is `drift` higher: the frames read after the wrap.
        assert_eq!(
            resample_cycle_linear_from(&series, 4, 2.0, 100.0),
            vec![30.0, 60.0, 100.0, 110.0]
        );
        // Half a frame on, between neighbours; negative starts wrap.
        assert_eq!(
            resample_cycle_linear_from(&series, 4, 0.5, 0.0),
            vec![5.0, 20.0, 45.0, 30.0]
        );
        assert_eq!(
            resample_cycle_linear_from(&series, 4, -1.0, 0.0),
            resample_cycle_linear_from(&series, 4, 3.0, 0.0)
        );
        assert_eq!(
            resample_cycle_linear(&series, 8, 4.0),
            resample_cycle_linear_from(&series, 8, 0.0, 4.0)
        );
    }
}
