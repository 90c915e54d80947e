//! Resampling a clip to another number of frames, keeping its duration.
//!
//! Two readings of a clip:
//! - [`resample`]: an open clip. Output frame k sits at source time
//!   `k * (n - 1) / (frames - 1)` (frames), so the first and last frames are
//!   kept and `frame_time` becomes `(n - 1) * frame_time / (frames - 1)`
//!   (the span from first to last frame is kept).
//! - [`resample_cycle`]: the clip is ONE PERIOD of a loop. Output frame k sits
//!   at source time `k * n / frames`, interpolating across the wrap from the
//!   last frame back to the first; `frame_time` becomes
//!   `n * frame_time / frames` (the period is kept). Every channel may carry
//!   a per-cycle drift (the root advancing; a multiple of 360 for angles): it
//!   is estimated from the steps next to the wrap and continued linearly.
//!
//! [`ResampleMethod::Cubic`] interpolates every channel (rotations unwrapped)
//! with a cubic spline: not-a-knot for open clips (reproduces cubic
//! polynomials exactly), periodic for cycles. [`ResampleMethod::Slerp`]
//! interpolates each joint's rotation as a quaternion (slerp between
//! neighbouring frames, which avoids Euler artefacts) and converts back to
//! the triple nearest the previous output frame; positions stay cubic.
//! Rotation channels come back inside (-180, 180].

use nalgebra::UnitQuaternion;

use crate::domain::bvh::Bvh;

use super::align::rotation_triples;
use super::error::MotionError;
use super::rotation::quat_to_euler;
use super::{clip_from_columns, unwrapped_columns};

/// Most output frames.
pub const MAX_RESAMPLE_FRAMES: usize = 1_000_000;

/// How rotation channels are interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ResampleMethod {
    /// Cubic spline on unwrapped angles.
    #[default]
    Cubic,
    /// Quaternion slerp per joint.
    Slerp,
}

fn check(bvh: &Bvh, frames: usize) -> Result<(), MotionError> {
    if bvh.frames == 0 {
        return Err(MotionError::EmptyClip);
    }
    if frames == 0 || frames > MAX_RESAMPLE_FRAMES {
        return Err(MotionError::BadFrameCount {
            frames,
            limit: MAX_RESAMPLE_FRAMES,
        });
    }
    Ok(())
}

/// Resamples an open clip to `frames` frames (see the module docs).
pub fn resample(bvh: &Bvh, frames: usize, method: ResampleMethod) -> Result<Bvh, MotionError> {
    check(bvh, frames)?;
    let n = bvh.frames;
    let times: Vec<f64> = if frames == 1 {
        vec![0.0]
    } else {
        (0..frames)
            .map(|k| (k * (n - 1)) as f64 / (frames - 1) as f64)
            .collect()
    };
    let cols: Vec<Vec<f64>> = unwrapped_columns(bvh)
        .iter()
        .map(|col| Spline::open(col).sample(&times))
        .collect();
    let mut out = finish(bvh, cols, &times, method, false);
    if frames > 1 && n > 1 {
        out.frame_time = bvh.frame_time * (n - 1) as f64 / (frames - 1) as f64;
    }
    Ok(out)
}

/// Resamples a clip that is one period of a loop to `frames` frames (see the
/// module docs).
pub fn resample_cycle(
    bvh: &Bvh,
    frames: usize,
    method: ResampleMethod,
) -> Result<Bvh, MotionError> {
    check(bvh, frames)?;
    let n = bvh.frames;
    let times: Vec<f64> = (0..frames)
        .map(|k| (k * n) as f64 / frames as f64)
        .collect();
    let rot = super::rotation_channels(bvh);
    let cols: Vec<Vec<f64>> = unwrapped_columns(bvh)
        .iter()
        .enumerate()
        .map(|(c, col)| {
            let mut drift = cycle_drift(col);
            if rot.binary_search(&c).is_ok() {
                drift = 360.0 * (drift / 360.0).round();
            }
            Spline::periodic(col, drift).sample(&times)
        })
        .collect();
    let mut out = finish(bvh, cols, &times, method, true);
    out.frame_time = bvh.frame_time * n as f64 / frames as f64;
    Ok(out)
}

/// Replaces rotation triples by slerped ones when asked, then rewraps.
fn finish(
    bvh: &Bvh,
    mut cols: Vec<Vec<f64>>,
    times: &[f64],
    method: ResampleMethod,
    cyclic: bool,
) -> Bvh {
    if method == ResampleMethod::Slerp {
        let n = bvh.frames;
        for (j, order, c) in rotation_triples(bvh) {
            let quats = super::rotation::joint_quaternions(bvh, j);
            let mut prev = [bvh.value(0, c[0]), bvh.value(0, c[1]), bvh.value(0, c[2])];
            for (k, &t) in times.iter().enumerate() {
                let i = (t.floor() as usize).min(n - 1);
                let frac = t - i as f64;
                let next = if cyclic {
                    (i + 1) % n
                } else {
                    (i + 1).min(n - 1)
                };
                let q = slerp(&quats[i], &quats[next], frac);
                let e = quat_to_euler(order, &q, Some(prev));
                for a in 0..3 {
                    cols[c[a]][k] = e[a];
                }
                prev = e;
            }
        }
    }
    let mut out = clip_from_columns(bvh, cols);
    // Without channels the columns cannot carry the frame count.
    out.frames = times.len();
    out
}

/// Shortest-arc slerp (q and -q are the same rotation).
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    if t == 0.0 {
        return *a;
    }
    let b = if a.coords.dot(&b.coords) < 0.0 {
        UnitQuaternion::new_unchecked(-b.into_inner())
    } else {
        *b
    };
    a.try_slerp(&b, t, 1e-12).unwrap_or(b)
}

/// Per-cycle drift of a series holding one period: the sum of all steps,
/// with the unseen wrap step (last -> next cycle's first) interpolated from
/// its neighbouring steps (cubic midpoint rule when there are enough).
pub fn cycle_drift(series: &[f64]) -> f64 {
    let n = series.len();
    if n < 3 {
        return 0.0;
    }
    let d = |i: usize| series[i + 1] - series[i];
    let wrap_step = if n >= 5 {
        (9.0 * (d(n - 2) + d(0)) - (d(n - 3) + d(1))) / 16.0
    } else {
        0.5 * (d(n - 2) + d(0))
    };
    series[n - 1] - series[0] + wrap_step
}

/// A cubic spline through samples at 0, 1, ..., n - 1 (frames).
pub struct Spline {
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
    /// Per-period drift for periodic splines (`None` for open ones).
    drift: Option<f64>,
}

impl Spline {
    /// Not-a-knot spline (a single parabola for 3 samples, a line for 2).
    pub fn open(y: &[f64]) -> Spline {
        let n = y.len();
        let mut m = vec![0.0; n];
        let r = |i: usize| 6.0 * (y[i + 1] - 2.0 * y[i] + y[i - 1]);
        if n == 3 {
            let c = y[0] - 2.0 * y[1] + y[2];
            m.fill(c);
        } else if n >= 4 {
            // Not-a-knot at knots 1 and n-2 turns the first and last rows
            // into 6 M_1 = r_1 and 6 M_{n-2} = r_{n-2}; the rows between are
            // tridiagonal (1, 4, 1) with those two known.
            m[1] = r(1) / 6.0;
            m[n - 2] = r(n - 2) / 6.0;
            if n > 4 {
                let inner: Vec<usize> = (2..n - 2).collect();
                let mut rhs: Vec<f64> = inner.iter().map(|&i| r(i)).collect();
                rhs[0] -= m[1];
                let last = rhs.len() - 1;
                rhs[last] -= m[n - 2];
                let sol = solve_tridiagonal_141(&rhs);
                for (k, &i) in inner.iter().enumerate() {
                    m[i] = sol[k];
                }
            }
            m[0] = 2.0 * m[1] - m[2];
            m[n - 1] = 2.0 * m[n - 2] - m[n - 3];
        }
        Spline {
            y: y.to_vec(),
            m,
            drift: None,
        }
    }

    /// Periodic spline through one period `y` whose continuation is
    /// `y[i + n] = y[i] + drift`.
    pub fn periodic(y: &[f64], drift: f64) -> Spline {
        let n = y.len();
        // Detrend so the samples are truly periodic; the trend is linear, so
        // it has no second derivative.
        let z: Vec<f64> = (0..n).map(|i| y[i] - drift * i as f64 / n as f64).collect();
        let at = |i: isize| z[i.rem_euclid(n as isize) as usize];
        let r: Vec<f64> = (0..n as isize)
            .map(|i| 6.0 * (at(i + 1) - 2.0 * at(i) + at(i - 1)))
            .collect();
        // The cyclic (1, 4, 1) system is strictly diagonally dominant: Jacobi
        // iteration halves the error each sweep.
        let mut m = vec![0.0; n];
        let mut next = vec![0.0; n];
        for _ in 0..80 {
            for i in 0..n {
                let lo = m[(i + n - 1) % n];
                let hi = m[(i + 1) % n];
                next[i] = (r[i] - lo - hi) / 4.0;
            }
            std::mem::swap(&mut m, &mut next);
        }
        Spline {
            y: y.to_vec(),
            m,
            drift: Some(drift),
        }
    }

    /// The spline's value at source time `t` (frames). Open splines are
    /// extended by their end pieces; knots give their sample exactly.
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.y.len();
        if n == 0 {
            return 0.0;
        }
        match self.drift {
            Some(drift) => {
                let cycles = (t / n as f64).floor();
                let local = t - cycles * n as f64;
                let i = (local.floor() as usize).min(n - 1);
                let u = local - i as f64;
                let base = cycles * drift;
                if u == 0.0 {
                    return base + self.y[i];
                }
                let (y1, m1) = if i + 1 == n {
                    (self.y[0] + drift, self.m[0])
                } else {
                    (self.y[i + 1], self.m[i + 1])
                };
                base + piece(self.y[i], y1, self.m[i], m1, u)
            }
            None => {
                if n == 1 {
                    return self.y[0];
                }
                let i = (t.floor().max(0.0) as usize).min(n - 2);
                let u = t - i as f64;
                if u == 0.0 {
                    return self.y[i];
                }
                piece(self.y[i], self.y[i + 1], self.m[i], self.m[i + 1], u)
            }
        }
    }

    /// Values at several times.
    pub fn sample(&self, times: &[f64]) -> Vec<f64> {
        times.iter().map(|&t| self.eval(t)).collect()
    }
}

/// One cubic piece on [0, 1] from its end values and second derivatives.
fn piece(y0: f64, y1: f64, m0: f64, m1: f64, u: f64) -> f64 {
    let v = 1.0 - u;
    m0 * v * v * v / 6.0 + m1 * u * u * u / 6.0 + (y0 - m0 / 6.0) * v + (y1 - m1 / 6.0) * u
}

/// Solves the (1, 4, 1) tridiagonal system (Thomas algorithm).
fn solve_tridiagonal_141(rhs: &[f64]) -> Vec<f64> {
    let n = rhs.len();
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    let mut denom = 4.0;
    c[0] = 1.0 / denom;
    d[0] = rhs[0] / denom;
    for i in 1..n {
        denom = 4.0 - c[i - 1];
        c[i] = 1.0 / denom;
        d[i] = (rhs[i] - d[i - 1]) / denom;
    }
    let mut x = vec![0.0; n];
    x[n - 1] = d[n - 1];
    for i in (0..n - 1).rev() {
        x[i] = d[i] - c[i] * x[i + 1];
    }
    x
}
