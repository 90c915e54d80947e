//! Interpolation over frame index for seam repair: a Lagrange polynomial
//! through all input points, and a cubic spline (natural or clamped).
//!
//! The x axis is the frame index (any real, strictly increasing), the y axis
//! the channel value: unwrapped degrees for rotation channels, the file's
//! length unit for position channels.
//!
//! Which spline is the default: [`SplineEnds::Natural`]. It is the paper's
//! "3次 Spline" and needs nothing but the input points; a clamped spline
//! needs end slopes, which on motion capture must be estimated from
//! neighbouring frames and inherit their noise. Clamped ends are available
//! for callers that know the slopes (the seam editor can estimate them).
//!
//! ```
//! use motionsmith::domain::edit::interpolate::{lagrange, CubicSpline, SplineEnds};
//! let xs = [0.0, 1.0, 3.0];
//! let ys = [1.0, 2.0, 10.0]; // 1 + x^2
//! assert!((lagrange(&xs, &ys, 2.0).unwrap() - 5.0).abs() < 1e-12);
//! let s = CubicSpline::new(&[0.0, 1.0, 2.0], &[0.0, 2.0, 4.0], SplineEnds::Natural).unwrap();
//! assert!((s.eval(1.5) - 3.0).abs() < 1e-12);
//! ```

/// Why interpolation could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InterpolateError {
    #[error("interpolation needs at least {needed} points, got {got}")]
    TooFewPoints { needed: usize, got: usize },
    #[error("{xs} x values but {ys} y values")]
    LengthMismatch { xs: usize, ys: usize },
    #[error("x values must increase strictly; x[{index}] does not")]
    NotIncreasing { index: usize },
    #[error("point {index} is not finite")]
    NonFinite { index: usize },
}

fn check(xs: &[f64], ys: &[f64], needed: usize) -> Result<(), InterpolateError> {
    if xs.len() != ys.len() {
        return Err(InterpolateError::LengthMismatch {
            xs: xs.len(),
            ys: ys.len(),
        });
    }
    if xs.len() < needed {
        return Err(InterpolateError::TooFewPoints {
            needed,
            got: xs.len(),
        });
    }
    for (index, (x, y)) in xs.iter().zip(ys).enumerate() {
        if !x.is_finite() || !y.is_finite() {
            return Err(InterpolateError::NonFinite { index });
        }
        if index > 0 && *x <= xs[index - 1] {
            return Err(InterpolateError::NotIncreasing { index });
        }
    }
    Ok(())
}

/// The Lagrange polynomial through every point `(xs[k], ys[k])`, evaluated
/// at `x`. With k points it has degree below k, so it reproduces any
/// polynomial of lower degree. Meant for the handful of points of a seam
/// (four by default); high degrees oscillate (Runge).
pub fn lagrange(xs: &[f64], ys: &[f64], x: f64) -> Result<f64, InterpolateError> {
    check(xs, ys, 1)?;
    Ok(lagrange_unchecked(xs, ys, x))
}

fn lagrange_unchecked(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let mut sum = 0.0;
    for (k, (&xk, &yk)) in xs.iter().zip(ys).enumerate() {
        let mut basis = 1.0;
        for (l, &xl) in xs.iter().enumerate() {
            if l != k {
                basis *= (x - xl) / (xk - xl);
            }
        }
        sum += yk * basis;
    }
    sum
}

/// End conditions of a cubic spline.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SplineEnds {
    /// Zero second derivative at both ends (the default; see the module docs).
    #[default]
    Natural,
    /// Given first derivatives at the first and last point (y units per
    /// frame).
    Clamped { start_slope: f64, end_slope: f64 },
}

/// A cubic spline through strictly increasing knots: piecewise cubic, C2 at
/// every interior knot. Outside the knots it continues the end pieces.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Second derivative at each knot.
    m: Vec<f64>,
}

impl CubicSpline {
    /// Fits the spline; needs at least two points.
    pub fn new(xs: &[f64], ys: &[f64], ends: SplineEnds) -> Result<CubicSpline, InterpolateError> {
        check(xs, ys, 2)?;
        if let SplineEnds::Clamped {
            start_slope,
            end_slope,
        } = ends
            && (!start_slope.is_finite() || !end_slope.is_finite())
        {
            return Err(InterpolateError::NonFinite { index: 0 });
        }
        let n = xs.len();
        let h: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
        let slope: Vec<f64> = (0..n - 1).map(|k| (ys[k + 1] - ys[k]) / h[k]).collect();
        // Tridiagonal system for the knot second derivatives:
        // sub[k] m[k-1] + diag[k] m[k] + sup[k] m[k+1] = rhs[k].
        let mut sub = vec![0.0; n];
        let mut diag = vec![1.0; n];
        let mut sup = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        for k in 1..n - 1 {
            sub[k] = h[k - 1];
            diag[k] = 2.0 * (h[k - 1] + h[k]);
            sup[k] = h[k];
            rhs[k] = 6.0 * (slope[k] - slope[k - 1]);
        }
        if let SplineEnds::Clamped {
            start_slope,
            end_slope,
        } = ends
        {
            diag[0] = 2.0 * h[0];
            sup[0] = h[0];
            rhs[0] = 6.0 * (slope[0] - start_slope);
            sub[n - 1] = h[n - 2];
            diag[n - 1] = 2.0 * h[n - 2];
            rhs[n - 1] = 6.0 * (end_slope - slope[n - 2]);
        }
        let m = solve_tridiagonal(&sub, &diag, &sup, &rhs);
        Ok(CubicSpline {
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            m,
        })
    }

    fn piece(&self, x: f64) -> usize {
        let last = self.xs.len() - 2;
        // First knot at or after x, minus one, kept inside the pieces.
        self.xs[1..=last].partition_point(|&k| k <= x).min(last)
    }

    /// Value, first and second derivative of piece `k` at `x`.
    fn on_piece(&self, k: usize, x: f64) -> [f64; 3] {
        let h = self.xs[k + 1] - self.xs[k];
        let a = (self.xs[k + 1] - x) / h;
        let b = (x - self.xs[k]) / h;
        let (m0, m1) = (self.m[k], self.m[k + 1]);
        let value = a * self.ys[k]
            + b * self.ys[k + 1]
            + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let slope = (self.ys[k + 1] - self.ys[k]) / h - (3.0 * a * a - 1.0) * h * m0 / 6.0
            + (3.0 * b * b - 1.0) * h * m1 / 6.0;
        [value, slope, a * m0 + b * m1]
    }

    /// Value at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        self.on_piece(self.piece(x), x)[0]
    }

    /// First derivative at `x` (y units per frame).
    pub fn derivative(&self, x: f64) -> f64 {
        self.on_piece(self.piece(x), x)[1]
    }

    /// Second derivative at `x` (y units per frame squared).
    pub fn second_derivative(&self, x: f64) -> f64 {
        self.on_piece(self.piece(x), x)[2]
    }
}

/// Thomas algorithm; the spline systems are diagonally dominant, so no
/// pivoting is needed.
fn solve_tridiagonal(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[f64]) -> Vec<f64> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    c[0] = sup[0] / diag[0];
    d[0] = rhs[0] / diag[0];
    for k in 1..n {
        let denom = diag[k] - sub[k] * c[k - 1];
        c[k] = sup[k] / denom;
        d[k] = (rhs[k] - sub[k] * d[k - 1]) / denom;
    }
    let mut x = vec![0.0; n];
    x[n - 1] = d[n - 1];
    for k in (0..n - 1).rev() {
        x[k] = d[k] - c[k] * x[k + 1];
    }
    x
}

/// A monotone piecewise cubic Hermite curve (Fritsch and Carlson's
/// slopes, weighted harmonic means of the neighbouring secants): between
/// two knots it never leaves their range, so a seam bridged with it
/// cannot dip below both sides. C1, not C2.
#[derive(Debug, Clone, PartialEq)]
pub struct MonotoneCubic {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// First derivative at each knot (y units per x unit).
    slopes: Vec<f64>,
}

impl MonotoneCubic {
    /// Fits the curve; needs at least two points.
    pub fn new(xs: &[f64], ys: &[f64]) -> Result<MonotoneCubic, InterpolateError> {
        check(xs, ys, 2)?;
        let n = xs.len();
        let h: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
        let secant: Vec<f64> = (0..n - 1).map(|k| (ys[k + 1] - ys[k]) / h[k]).collect();
        let mut slopes = vec![0.0; n];
        slopes[0] = secant[0];
        slopes[n - 1] = secant[n - 2];
        for k in 1..n - 1 {
            let (a, b) = (secant[k - 1], secant[k]);
            // A local extremum or a flat side: a flat tangent keeps the
            // curve inside the knots' range.
            if a * b > 0.0 {
                let (w1, w2) = (2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]);
                slopes[k] = (w1 + w2) / (w1 / a + w2 / b);
            }
        }
        Ok(MonotoneCubic {
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            slopes,
        })
    }

    /// Value at `x`; outside the knots, the end value (flat).
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.xs.len();
        if x <= self.xs[0] {
            return self.ys[0];
        }
        if x >= self.xs[n - 1] {
            return self.ys[n - 1];
        }
        let k = self.xs[1..].partition_point(|&v| v <= x).min(n - 2);
        let h = self.xs[k + 1] - self.xs[k];
        let t = (x - self.xs[k]) / h;
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.ys[k]
            + (t3 - 2.0 * t2 + t) * h * self.slopes[k]
            + (-2.0 * t3 + 3.0 * t2) * self.ys[k + 1]
            + (t3 - t2) * h * self.slopes[k + 1]
    }
}

/// The interpolation methods the seam editor offers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Interpolation {
    /// One polynomial through all input points.
    #[default]
    Lagrange,
    /// A cubic spline through the input points.
    Spline(SplineEnds),
    /// A monotone cubic through the input points (never overshoots them).
    Monotone,
}

/// Fits `method` through `(xs, ys)` and evaluates it at every `targets`
/// position.
pub fn interpolate(
    method: Interpolation,
    xs: &[f64],
    ys: &[f64],
    targets: &[f64],
) -> Result<Vec<f64>, InterpolateError> {
    match method {
        Interpolation::Lagrange => {
            check(xs, ys, 1)?;
            Ok(targets
                .iter()
                .map(|&t| lagrange_unchecked(xs, ys, t))
                .collect())
        }
        Interpolation::Spline(ends) => {
            let spline = CubicSpline::new(xs, ys, ends)?;
            Ok(targets.iter().map(|&t| spline.eval(t)).collect())
        }
        Interpolation::Monotone => {
            let curve = MonotoneCubic::new(xs, ys)?;
            Ok(targets.iter().map(|&t| curve.eval(t)).collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::rng::SplitMix64;

    fn poly(coefs: &[f64], x: f64) -> f64 {
        coefs.iter().rev().fold(0.0, |acc, c| acc * x + c)
    }

    #[test]
    fn lagrange_through_k_points_reproduces_every_polynomial_of_lower_degree() {
        let mut rng = SplitMix64::new(7);
        for k in 1..=6 {
            // Seam-like abscissae: two clusters of frames with a gap.
            let xs: Vec<f64> = (0..k)
                .map(|i| if i < k / 2 { i as f64 } else { i as f64 + 6.0 })
                .collect();
            for degree in 0..k {
                let coefs: Vec<f64> = (0..=degree).map(|_| rng.uniform(-3.0, 3.0)).collect();
                let ys: Vec<f64> = xs.iter().map(|&x| poly(&coefs, x)).collect();
                for t in 0..=40 {
                    let x = -2.0 + t as f64 * 0.35;
                    let got = lagrange(&xs, &ys, x).unwrap();
                    let want = poly(&coefs, x);
                    assert!(
                        (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                        "k {k} degree {degree} x {x}: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn lagrange_interpolates_its_input_points() {
        let xs = [-3.0, -2.0, 5.0, 6.0];
        let ys = [10.0, -4.0, 2.5, 170.0];
        for (x, y) in xs.iter().zip(&ys) {
            assert!((lagrange(&xs, &ys, *x).unwrap() - y).abs() < 1e-12);
        }
    }

    #[test]
    fn both_splines_reproduce_linear_data_exactly() {
        let xs = [0.0, 1.0, 2.5, 7.0, 8.0, 11.0];
        let ys: Vec<f64> = xs.iter().map(|x| 3.0 - 1.75 * x).collect();
        for ends in [
            SplineEnds::Natural,
            SplineEnds::Clamped {
                start_slope: -1.75,
                end_slope: -1.75,
            },
        ] {
            let s = CubicSpline::new(&xs, &ys, ends).unwrap();
            for t in 0..=120 {
                let x = -1.0 + t as f64 * 0.1;
                assert!(
                    (s.eval(x) - (3.0 - 1.75 * x)).abs() < 1e-12,
                    "{ends:?} at {x}"
                );
                assert!((s.derivative(x) + 1.75).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn spline_is_c2_at_the_knots_and_passes_through_them() {
        let mut rng = SplitMix64::new(11);
        let xs = [0.0, 1.0, 2.0, 8.0, 9.0, 10.0];
        let ys: Vec<f64> = xs.iter().map(|_| rng.uniform(-90.0, 90.0)).collect();
        for ends in [
            SplineEnds::Natural,
            SplineEnds::Clamped {
                start_slope: 4.0,
                end_slope: -2.0,
            },
        ] {
            let s = CubicSpline::new(&xs, &ys, ends).unwrap();
            for (k, &x) in xs.iter().enumerate() {
                assert!((s.eval(x) - ys[k]).abs() < 1e-9);
                if k == 0 || k == xs.len() - 1 {
                    continue;
                }
                // The pieces left and right of the knot agree in value and
                // in the first two derivatives.
                let (l, r) = (s.on_piece(k - 1, x), s.on_piece(k, x));
                for d in 0..3 {
                    assert!((l[d] - r[d]).abs() < 1e-9, "knot {k} derivative {d}");
                }
            }
            if ends == SplineEnds::Natural {
                assert!(s.second_derivative(0.0).abs() < 1e-9);
                assert!(s.second_derivative(10.0).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn clamped_spline_honours_its_end_slopes() {
        let xs = [0.0, 1.0, 7.0, 8.0];
        let ys = [5.0, 6.0, -3.0, 0.0];
        let s = CubicSpline::new(
            &xs,
            &ys,
            SplineEnds::Clamped {
                start_slope: 2.5,
                end_slope: -4.0,
            },
        )
        .unwrap();
        assert!((s.derivative(0.0) - 2.5).abs() < 1e-10);
        assert!((s.derivative(8.0) + 4.0).abs() < 1e-10);
    }

    #[test]
    fn clamped_spline_reproduces_a_cubic_given_its_true_slopes() {
        let f = |x: f64| 1.0 + x - 0.5 * x * x + 0.1 * x * x * x;
        let df = |x: f64| 1.0 - x + 0.3 * x * x;
        let xs = [0.0, 2.0, 3.0, 5.0];
        let ys: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
        let ends = SplineEnds::Clamped {
            start_slope: df(0.0),
            end_slope: df(5.0),
        };
        let s = CubicSpline::new(&xs, &ys, ends).unwrap();
        for t in 0..=50 {
            let x = t as f64 * 0.1;
            assert!((s.eval(x) - f(x)).abs() < 1e-10);
        }
    }

    #[test]
    fn the_monotone_cubic_stays_within_each_pair_of_knots_and_keeps_lines() {
        // A seam's input points: two frames each side of a wide gap, the
        // far side lower and rising (a walk's hips into a run's).
        let xs = [-15.0, -14.0, 12.0, 13.0];
        let ys = [88.0, 87.4, 80.0, 80.9];
        let curve = MonotoneCubic::new(&xs, &ys).unwrap();
        let lagrange_low = (-14..12)
            .map(|f| lagrange(&xs, &ys, f as f64).unwrap())
            .fold(f64::INFINITY, f64::min);
        assert!(lagrange_low < 78.0, "the polynomial dips: {lagrange_low}");
        for (k, w) in xs.windows(2).enumerate() {
            let (lo, hi) = (ys[k].min(ys[k + 1]), ys[k].max(ys[k + 1]));
            for t in 0..=40 {
                let x = w[0] + (w[1] - w[0]) * t as f64 / 40.0;
                let v = curve.eval(x);
                assert!(v >= lo - 1e-9 && v <= hi + 1e-9, "{x}: {v}");
            }
        }
        for (x, y) in xs.iter().zip(&ys) {
            assert!((curve.eval(*x) - y).abs() < 1e-12);
        }
        let line: Vec<f64> = xs.iter().map(|x| 2.0 - 0.5 * x).collect();
        let straight = MonotoneCubic::new(&xs, &line).unwrap();
        for t in -15..13 {
            let x = t as f64 + 0.25;
            assert!((straight.eval(x) - (2.0 - 0.5 * x)).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_points_are_typed_errors() {
        assert_eq!(
            CubicSpline::new(&[0.0], &[1.0], SplineEnds::Natural),
            Err(InterpolateError::TooFewPoints { needed: 2, got: 1 })
        );
        assert_eq!(
            lagrange(&[0.0, 0.0], &[1.0, 2.0], 0.5),
            Err(InterpolateError::NotIncreasing { index: 1 })
        );
        assert_eq!(
            lagrange(&[0.0, 1.0], &[1.0], 0.5),
            Err(InterpolateError::LengthMismatch { xs: 2, ys: 1 })
        );
        assert_eq!(
            interpolate(
                Interpolation::Lagrange,
                &[0.0, 1.0],
                &[f64::NAN, 1.0],
                &[0.5]
            ),
            Err(InterpolateError::NonFinite { index: 0 })
        );
    }
}
