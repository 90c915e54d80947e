//! Peak picking on the mean autocorrelation curve A(tau) by Savitzky-Golay
//! smoothed differentiation: a peak is a + to - zero crossing of the
//! smoothed first derivative.

/// How peaks of A(tau) are accepted. Lags are in frames.
#[derive(Debug, Clone, Copy)]
pub(super) struct PeakRule {
    pub min_period: usize,
    pub max_period: usize,
    /// Half width of the Savitzky-Golay window (2w+1 taps).
    pub half_window: usize,
    /// A peak must rise this far above the lowest point of A before it.
    pub prominence: f64,
    /// The peak near twice the first one replaces it when higher by this much.
    pub stride_margin: f64,
}

/// A chosen peak: its lag in frames and the height A(lag).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Peak {
    pub lag: usize,
    pub height: f64,
}

/// Savitzky-Golay first derivative (quadratic fit, 2w+1 points) of `a`,
/// using the symmetry A(-tau) = A(tau) of an autocorrelation at the start.
/// Defined for `tau` in `0..a.len() - w`.
pub(super) fn derivative(a: &[f64], w: usize) -> Vec<f64> {
    if a.len() <= w {
        return Vec::new();
    }
    // For a quadratic (or linear) fit the derivative weights are j / sum j^2.
    let norm: f64 = (1..=w).map(|j| 2.0 * (j * j) as f64).sum();
    (0..a.len() - w)
        .map(|t| {
            (1..=w)
                .map(|j| j as f64 * (a[t + j] - a[t.abs_diff(j)]))
                .sum::<f64>()
                / norm
        })
        .collect()
}

/// The lags of every + to - crossing of `d`, each moved to the highest raw
/// sample next to the crossing.
fn crossings(a: &[f64], d: &[f64]) -> impl Iterator<Item = usize> {
    (0..d.len().saturating_sub(1))
        .filter(move |&t| d[t] > 0.0 && d[t + 1] <= 0.0)
        .map(move |t| {
            let lo = t.saturating_sub(1);
            let hi = (t + 2).min(a.len() - 1);
            (lo..=hi).fold(t, |best, i| if a[i] > a[best] { i } else { best })
        })
}

/// The first prominent peak in `[min_period, max_period]`, with the stride
/// check: where a clearly higher peak sits near twice that lag (a leg-
/// symmetric motion repeats every step, a cycle is a stride), it wins.
#[cfg(test)]
pub(super) fn first_peak(a: &[f64], rule: &PeakRule) -> Option<Peak> {
    first_peak_reach(a, rule).map(|(peak, _)| peak)
}

/// [`first_peak`] with the largest lag its stride check looked for (before
/// the cap at `rule.max_period`): a caller that computed `a` only up to some
/// lag knows from it whether a longer curve could change the answer.
pub(super) fn first_peak_reach(a: &[f64], rule: &PeakRule) -> Option<(Peak, usize)> {
    let d = derivative(a, rule.half_window);
    let min_before =
        |p: usize, from: usize| a[from..=p].iter().copied().fold(f64::INFINITY, f64::min);
    let first = crossings(a, &d)
        .take_while(|&p| p <= rule.max_period)
        .find(|&p| p >= rule.min_period && a[p] - min_before(p, 0) >= rule.prominence)?;
    let mut best = Peak {
        lag: first,
        height: a[first],
    };
    let reach = (first / 4).max(rule.half_window).max(2);
    let lo = 2 * first - reach;
    let wanted = 2 * first + reach;
    let hi = wanted.min(rule.max_period);
    let double = crossings(a, &d)
        .skip_while(|&p| p < lo)
        .take_while(|&p| p <= hi)
        .filter(|&p| a[p] - min_before(p, first) >= rule.prominence)
        .fold(None::<usize>, |acc, p| match acc {
            Some(q) if a[q] >= a[p] => Some(q),
            _ => Some(p),
        });
    if let Some(p) = double
        && a[p] >= best.height + rule.stride_margin
    {
        best = Peak {
            lag: p,
            height: a[p],
        };
    }
    Some((best, wanted))
}

/// Sub-frame offset of a peak from the parabola through its neighbours,
/// in frames, within [-0.5, 0.5].
pub(super) fn parabolic_offset(a: &[f64], lag: usize) -> f64 {
    if lag == 0 || lag + 1 >= a.len() {
        return 0.0;
    }
    let (l, c, r) = (a[lag - 1], a[lag], a[lag + 1]);
    let curvature = l - 2.0 * c + r;
    if curvature >= 0.0 {
        return 0.0;
    }
    (0.5 * (l - r) / curvature).clamp(-0.5, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(min_period: usize, max_period: usize) -> PeakRule {
        PeakRule {
            min_period,
            max_period,
            half_window: 2,
            prominence: 0.1,
            stride_margin: 0.05,
        }
    }

    fn cosine_curve(period: f64, len: usize) -> Vec<f64> {
        (0..len)
            .map(|t| {
                (std::f64::consts::TAU * t as f64 / period).cos()
                    * (1.0 - t as f64 / (4.0 * len as f64))
            })
            .collect()
    }

    #[test]
    fn the_derivative_of_a_parabola_is_exact() {
        let a: Vec<f64> = (0..20).map(|t| 3.0 * (t as f64 - 7.0).powi(2)).collect();
        let d = derivative(&a, 3);
        for (t, v) in d.iter().enumerate().skip(3) {
            assert!((v - 6.0 * (t as f64 - 7.0)).abs() < 1e-9, "t {t}: {v}");
        }
    }

    #[test]
    fn the_first_peak_of_a_decaying_cosine_is_its_period() {
        let a = cosine_curve(31.0, 100);
        let p = first_peak(&a, &rule(8, 90)).expect("a peak");
        assert_eq!(p.lag, 31);
        let refined = 31.0 + parabolic_offset(&a, 31);
        assert!((refined - 31.0).abs() < 0.1, "{refined}");
    }

    #[test]
    fn a_peak_outside_the_period_range_is_not_taken() {
        let a = cosine_curve(31.0, 100);
        assert_eq!(first_peak(&a, &rule(8, 25)), None);
        // Below the minimum the next peak (twice the period) is the first one.
        assert_eq!(first_peak(&a, &rule(40, 90)).map(|p| p.lag), Some(62));
    }

    #[test]
    fn half_a_stride_gives_way_to_the_higher_peak_at_the_stride() {
        // A stride of 40 frames whose steps (20 frames) look alike but not the same.
        let a: Vec<f64> = (0..120)
            .map(|t| {
                let t = t as f64;
                0.4 * (std::f64::consts::TAU * t / 20.0).cos()
                    + 0.6 * (std::f64::consts::TAU * t / 40.0).cos()
            })
            .collect();
        let p = first_peak(&a, &rule(8, 90)).expect("a peak");
        assert_eq!(p.lag, 40);
        // With the maximum period below the stride the step is all there is.
        assert_eq!(first_peak(&a, &rule(8, 35)).map(|p| p.lag), Some(20));
    }

    #[test]
    fn a_flat_curve_has_no_peak() {
        let a = vec![1.0; 60];
        assert_eq!(first_peak(&a, &rule(5, 50)), None);
        let falling: Vec<f64> = (0..60).map(|t| 1.0 - t as f64 / 60.0).collect();
        assert_eq!(first_peak(&falling, &rule(5, 50)), None);
    }
}
