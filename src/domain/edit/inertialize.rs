//! Inertialization-style seam repair (after Bollo, GDC 2018, and Holden's
//! looping write-up, 2022): instead of replacing frames by a curve through
//! input points, add to each side of the seam an offset that is half the
//! value and velocity mismatch at the seam and decays to zero, with zero
//! velocity, over a fixed number of frames. Both sides then meet at the seam
//! with the same value and the same velocity (the mean of the two sides'),
//! and the untouched frames are joined with a continuous velocity.
//!
//! The decay is a cubic Hermite segment in frame time; the seam sits half a
//! frame after the last frame before it.

/// Cubic Hermite basis functions on [0, 1].
fn h00(u: f64) -> f64 {
    2.0 * u * u * u - 3.0 * u * u + 1.0
}
fn h10(u: f64) -> f64 {
    u * u * u - 2.0 * u * u + u
}
fn h01(u: f64) -> f64 {
    3.0 * u * u - 2.0 * u * u * u
}
fn h11(u: f64) -> f64 {
    u * u * u - u * u
}

/// The decay of an offset that is `x0` with velocity `v0` (per frame) at
/// frame 0 and fades to zero value and zero velocity at frame `frames`:
/// its value `k` frames on (0 from `frames` on, and for `frames` <= 0).
/// The curve [`inertialize`] uses on the start side of a seam.
pub(crate) fn decaying_offset(x0: f64, v0: f64, k: f64, frames: f64) -> f64 {
    if !(frames > 0.0 && k < frames) {
        return 0.0;
    }
    let u = (k / frames).max(0.0);
    x0 * h00(u) + frames * v0 * h10(u)
}

/// Offsets the `m` frames before `seam` and the `n` frames from `seam` on
/// of `y` (one continuous series; `seam` is the first frame after the
/// seam). Needs `2 <= seam`, `seam + 2 <= y.len()`, `m <= seam` and
/// `seam + n <= y.len()`; the caller checks.
pub(crate) fn inertialize(y: &mut [f64], seam: usize, m: usize, n: usize) {
    let s = seam;
    let v_end = y[s - 1] - y[s - 2];
    let v_start = y[s + 1] - y[s];
    // Each side extrapolated to the seam point, half a frame away.
    let at_seam_end = y[s - 1] + 0.5 * v_end;
    let at_seam_start = y[s] - 0.5 * v_start;
    let dx = at_seam_start - at_seam_end;
    let dv = v_start - v_end;
    let seam_t = s as f64 - 0.5;
    // End side: zero at frame s - m - 1, +dx/2 and +dv/2 at the seam.
    let te = m as f64 + 0.5;
    for (f, v) in y.iter_mut().enumerate().take(s).skip(s - m) {
        let u = (f as f64 - (seam_t - te)) / te;
        *v += 0.5 * dx * h01(u) + te * 0.5 * dv * h11(u);
    }
    // Start side: -dx/2 and -dv/2 at the seam, zero at frame s + n.
    let ts = n as f64 + 0.5;
    for (f, v) in y.iter_mut().enumerate().take(s + n).skip(s) {
        let u = (f as f64 - seam_t) / ts;
        *v += -0.5 * dx * h00(u) - ts * 0.5 * dv * h10(u);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_series_without_a_seam_is_left_as_it_is() {
        let mut y: Vec<f64> = (0..20).map(|f| 3.0 - 0.5 * f as f64).collect();
        let before = y.clone();
        inertialize(&mut y, 10, 3, 3);
        for (a, b) in y.iter().zip(&before) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn a_step_becomes_a_velocity_continuous_ramp_confined_to_the_window() {
        let mut y = vec![0.0; 20];
        for v in &mut y[10..] {
            *v = 12.0;
        }
        inertialize(&mut y, 10, 4, 4);
        // Untouched outside the window.
        assert!(y[..6].iter().all(|&v| v == 0.0));
        assert!(y[14..].iter().all(|&v| v == 12.0));
        // Symmetric about the seam and monotone.
        for k in 0..4 {
            assert!((y[9 - k] + y[10 + k] - 12.0).abs() < 1e-12);
        }
        assert!(y.windows(2).all(|w| w[1] >= w[0]));
        // No step is larger than a third of the jump.
        let steps: Vec<f64> = y.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(steps.iter().all(|&s| s < 4.0), "{steps:?}");
    }

    #[test]
    fn a_decaying_offset_starts_at_its_value_and_velocity_and_ends_flat_at_zero() {
        let (x0, v0, frames) = (4.0, -0.5, 10.0);
        assert_eq!(decaying_offset(x0, v0, 0.0, frames), x0);
        let h = 1e-6;
        let slope = (decaying_offset(x0, v0, h, frames) - x0) / h;
        assert!((slope - v0).abs() < 1e-4, "{slope}");
        let end = decaying_offset(x0, v0, frames - h, frames);
        assert!(end.abs() < 1e-9, "{end}");
        assert_eq!(decaying_offset(x0, v0, frames, frames), 0.0);
        assert_eq!(decaying_offset(x0, v0, 3.0, 0.0), 0.0);
    }

    #[test]
    fn a_velocity_mismatch_is_split_between_the_sides() {
        // Slope 1 before, slope 3 after, meeting at the seam point.
        let mut y: Vec<f64> = (0..20)
            .map(|f| {
                let t = f as f64 - 9.5;
                if t < 0.0 { t } else { 3.0 * t }
            })
            .collect();
        inertialize(&mut y, 10, 5, 5);
        let across = y[10] - y[9];
        assert!((across - 2.0).abs() < 0.2, "step across the seam {across}");
    }
}
