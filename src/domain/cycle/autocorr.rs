//! Windowed normalised autocorrelation of many channels at once.
//!
//! For a start frame S and a lag tau, channel k's coefficient is the Pearson
//! correlation of `x[S..M-tau]` with `x[S+tau..M]`. Means and variances of
//! both windows come from prefix sums; the lagged products
//! `C(S, tau) = sum_{i >= S} x[i] x[i+tau]` are kept as a running state that
//! moves one frame at a time (O(K L) per frame) or a whole block at a time by
//! FFT cross-correlation (O(K N log N) per block of about 3 L frames).

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// The kept channels, centred, with the prefix sums the Pearson terms need.
pub(super) struct Signals {
    /// `cols[k][f]`: channel k minus its clip mean (centring keeps the
    /// prefix-sum variances free of cancellation for angles far from zero).
    pub cols: Vec<Vec<f64>>,
    p1: Vec<Vec<f64>>,
    p2: Vec<Vec<f64>>,
    /// `p1` and `p2` read backwards (`q1[k][t] = p1[k][frames - t]`), so the
    /// lag loop of [`LagSums::mean_curve`] walks every array forwards and
    /// vectorises.
    q1: Vec<Vec<f64>>,
    q2: Vec<Vec<f64>>,
    /// Per channel: a window whose per-sample variance is below this is
    /// treated as constant (coefficient 0) rather than amplifying rounding.
    var_floor: Vec<f64>,
    pub frames: usize,
}

impl Signals {
    /// `cols` must all have the same length.
    pub fn new(cols: &[Vec<f64>]) -> Signals {
        let frames = cols.first().map_or(0, Vec::len);
        let mut centred = Vec::with_capacity(cols.len());
        let mut p1 = Vec::with_capacity(cols.len());
        let mut p2 = Vec::with_capacity(cols.len());
        let mut var_floor = Vec::with_capacity(cols.len());
        for col in cols {
            let mean = col.iter().sum::<f64>() / frames.max(1) as f64;
            let x: Vec<f64> = col.iter().map(|v| v - mean).collect();
            let mut s1 = Vec::with_capacity(frames + 1);
            let mut s2 = Vec::with_capacity(frames + 1);
            let (mut a, mut b) = (0.0, 0.0);
            s1.push(0.0);
            s2.push(0.0);
            for &v in &x {
                a += v;
                b += v * v;
                s1.push(a);
                s2.push(b);
            }
            var_floor.push(1e-10 * (b / frames.max(1) as f64) + 1e-300);
            centred.push(x);
            p1.push(s1);
            p2.push(s2);
        }
        let reversed = |p: &Vec<Vec<f64>>| -> Vec<Vec<f64>> {
            p.iter()
                .map(|v| v.iter().rev().copied().collect())
                .collect()
        };
        let (q1, q2) = (reversed(&p1), reversed(&p2));
        Signals {
            cols: centred,
            p1,
            p2,
            q1,
            q2,
            var_floor,
            frames,
        }
    }

    pub fn channels(&self) -> usize {
        self.cols.len()
    }

    /// Pearson coefficient of channel `k` at start `s` and lag `tau`, given
    /// the lagged product sum `c = C(s, tau)`. Needs `s + tau < frames`.
    #[inline]
    pub fn pearson(&self, k: usize, s: usize, tau: usize, c: f64) -> f64 {
        let m = self.frames;
        let n = (m - s - tau) as f64;
        let (p1, p2) = (&self.p1[k], &self.p2[k]);
        let sa = p1[m - tau] - p1[s];
        let sb = p1[m] - p1[s + tau];
        let va = p2[m - tau] - p2[s] - sa * sa / n;
        let vb = p2[m] - p2[s + tau] - sb * sb / n;
        let floor = self.var_floor[k] * n;
        if va <= floor || vb <= floor {
            return 0.0;
        }
        ((c - sa * sb / n) / (va * vb).sqrt()).clamp(-1.0, 1.0)
    }

    /// Spread ratio of the cycle `[s, s+tau)` and the next one: the square
    /// root of the smaller over the larger of their variances summed over
    /// channels (degrees squared, so the large, clean channels dominate).
    /// 1 for a steady motion, lower while it grows from a stand or fades.
    /// Where the clip ends before the next cycle does (a clip of about two
    /// cycles), the next cycle is what remains and variances are per frame.
    /// Needs `s + tau < frames`.
    pub fn spread_ratio(&self, s: usize, tau: usize) -> f64 {
        let next_end = (s + 2 * tau).min(self.frames);
        let next_len = next_end - s - tau;
        // Equal windows compare sums (as the ranking always has); only a
        // short next cycle needs the per-frame scale.
        let scale = if next_len == tau {
            1.0
        } else {
            tau as f64 / next_len as f64
        };
        let (mut v1, mut v2) = (0.0, 0.0);
        for (p1, p2) in self.p1.iter().zip(&self.p2) {
            let var = |a: usize, b: usize| {
                let s1 = p1[b] - p1[a];
                (p2[b] - p2[a] - s1 * s1 / (b - a) as f64).max(0.0)
            };
            v1 += var(s, s + tau);
            v2 += var(s + tau, next_end);
        }
        v2 *= scale;
        let hi = v1.max(v2);
        if hi <= 0.0 {
            0.0
        } else {
            (v1.min(v2) / hi).sqrt()
        }
    }

    /// Lagged product sum computed directly (O(frames)); for spot checks.
    pub fn lag_sum(&self, k: usize, s: usize, tau: usize) -> f64 {
        let x = &self.cols[k];
        x[s..self.frames - tau]
            .iter()
            .zip(&x[s + tau..])
            .map(|(a, b)| a * b)
            .sum()
    }

    /// The mean coefficient over channels at one (start, lag), directly.
    pub fn mean_at(&self, s: usize, tau: usize) -> f64 {
        let k = self.channels();
        (0..k)
            .map(|c| self.pearson(c, s, tau, self.lag_sum(c, s, tau)))
            .sum::<f64>()
            / k as f64
    }
}

/// `C_k(start, tau)` for every channel k and every lag `0..=lags`.
#[derive(Clone)]
pub(super) struct LagSums {
    pub start: usize,
    lags: usize,
    sums: Vec<f64>,
}

impl LagSums {
    /// The empty state: start at the end of the clip, every sum zero.
    pub fn at_end(sig: &Signals, lags: usize) -> LagSums {
        LagSums {
            start: sig.frames,
            lags,
            sums: vec![0.0; sig.channels() * (lags + 1)],
        }
    }

    fn row(&self, k: usize) -> &[f64] {
        &self.sums[k * (self.lags + 1)..(k + 1) * (self.lags + 1)]
    }

    /// Moves the start one frame earlier.
    pub fn step_down(&mut self, sig: &Signals) {
        let i = self.start - 1;
        self.add_products(sig, i, 1.0);
        self.start = i;
    }

    /// Moves the start one frame later (exact inverse of `step_down`).
    pub fn step_up(&mut self, sig: &Signals) {
        let i = self.start;
        self.add_products(sig, i, -1.0);
        self.start = i + 1;
    }

    fn add_products(&mut self, sig: &Signals, i: usize, sign: f64) {
        let width = self.lags + 1;
        let reach = (sig.frames - i).min(width);
        for (k, x) in sig.cols.iter().enumerate() {
            let xi = sign * x[i];
            let row = &mut self.sums[k * width..k * width + reach];
            for (acc, &v) in row.iter_mut().zip(&x[i..i + reach]) {
                *acc += xi * v;
            }
        }
    }

    /// Moves the start earlier to `new_start` by adding the block's products,
    /// by FFT when the block is long enough to pay for it.
    pub fn extend_to(&mut self, sig: &Signals, new_start: usize, fft: &mut BlockFft) {
        let len = self.start - new_start;
        if len < 2 * fft.min_block || len + self.lags > fft.size {
            while self.start > new_start {
                self.step_down(sig);
            }
            return;
        }
        let width = self.lags + 1;
        let k_count = sig.channels();
        let mut k = 0;
        while k < k_count {
            let pair = (k + 1 < k_count).then_some(k + 1);
            let (r0, r1) = fft.block_products(sig, k, pair, new_start, self.start, self.lags);
            for (acc, v) in self.sums[k * width..(k + 1) * width].iter_mut().zip(r0) {
                *acc += v;
            }
            if let Some(k1) = pair {
                for (acc, v) in self.sums[k1 * width..(k1 + 1) * width].iter_mut().zip(r1) {
                    *acc += v;
                }
            }
            k += 2;
        }
        self.start = new_start;
    }

    /// The mean curve `A(tau) = mean_k F_k(start, tau)` for `tau` in `0..=upto`
    /// (`upto <= lags`, `start + upto < frames`).
    ///
    /// The same terms as [`Signals::pearson`], arranged so the inner loop
    /// over lags reads contiguous slices and has no branch (the constant-
    /// window test is a select): this loop is most of the extraction's time.
    pub fn mean_curve(&self, sig: &Signals, upto: usize) -> Vec<f64> {
        let s = self.start;
        let m = sig.frames;
        let len = upto + 1;
        // Window length M - S - tau and its inverse, shared by all channels.
        let n: Vec<f64> = (0..len).map(|tau| (m - s - tau) as f64).collect();
        let inv_n: Vec<f64> = n.iter().map(|v| 1.0 / v).collect();
        let mut a = vec![0.0; len];
        for k in 0..sig.channels() {
            let (p1, p2) = (&sig.p1[k], &sig.p2[k]);
            let window = Window {
                c: &self.row(k)[..len],
                // p1[M - tau], p1[S + tau] (and p2) for tau in 0..=upto.
                a1: &sig.q1[k][..len],
                a2: &sig.q2[k][..len],
                b1: &p1[s..s + len],
                b2: &p2[s..s + len],
                n: &n,
                inv_n: &inv_n,
                p1s: p1[s],
                p2s: p2[s],
                p1m: p1[m],
                p2m: p2[m],
                floor: sig.var_floor[k],
            };
            add_coefficients(&mut a, &window);
        }
        let inv = 1.0 / sig.channels() as f64;
        a.iter_mut().for_each(|v| *v *= inv);
        a
    }
}

/// One channel's terms of [`LagSums::mean_curve`] at one start, per lag.
struct Window<'a> {
    c: &'a [f64],
    a1: &'a [f64],
    a2: &'a [f64],
    b1: &'a [f64],
    b2: &'a [f64],
    n: &'a [f64],
    inv_n: &'a [f64],
    p1s: f64,
    p2s: f64,
    p1m: f64,
    p2m: f64,
    floor: f64,
}

/// Adds one channel's Pearson coefficients to `a`, lag by lag. Compiled
/// also for AVX and picked at run time where the CPU has it: square roots
/// and divisions are most of the extraction's time and AVX does four at
/// once. Only exactly rounded operations (no fused multiply-add), so every
/// CPU gives the same bits.
#[multiversion::multiversion(targets("x86_64+avx"))]
fn add_coefficients(a: &mut [f64], w: &Window) {
    let len = a.len();
    let (c, a1, a2, b1, b2) = (
        &w.c[..len],
        &w.a1[..len],
        &w.a2[..len],
        &w.b1[..len],
        &w.b2[..len],
    );
    let (n, inv_n) = (&w.n[..len], &w.inv_n[..len]);
    for tau in 0..len {
        let sa = a1[tau] - w.p1s;
        let sb = w.p1m - b1[tau];
        let va = a2[tau] - w.p2s - sa * sa * inv_n[tau];
        let vb = w.p2m - b2[tau] - sb * sb * inv_n[tau];
        let r = (c[tau] - sa * sb * inv_n[tau]) / (va * vb).sqrt();
        let keep = va > w.floor * n[tau] && vb > w.floor * n[tau];
        a[tau] += if keep { r.clamp(-1.0, 1.0) } else { 0.0 };
    }
}

/// FFT plans and scratch for block cross-correlations of one size.
pub(super) struct BlockFft {
    size: usize,
    /// Blocks shorter than this are summed directly.
    min_block: usize,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    buf: Vec<Complex<f64>>,
    spec: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    out: Vec<Complex<f64>>,
}

impl BlockFft {
    /// The block length that makes an FFT of the smallest power of two above
    /// `block + lags` efficient: about three times the lag range.
    pub fn block_len(lags: usize) -> usize {
        Self::size_for(lags) - lags
    }

    fn size_for(lags: usize) -> usize {
        (4 * (lags + 1)).next_power_of_two().max(64)
    }

    pub fn new(lags: usize) -> BlockFft {
        let size = Self::size_for(lags);
        let mut planner = FftPlanner::new();
        let forward = planner.plan_fft_forward(size);
        let inverse = planner.plan_fft_inverse(size);
        let scratch_len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        let zero = Complex::new(0.0, 0.0);
        BlockFft {
            size,
            // Below about log2(size) frames per lag the direct sum is cheaper.
            min_block: (size.trailing_zeros() as usize * 2).max(8),
            forward,
            inverse,
            buf: vec![zero; size],
            spec: vec![zero; size],
            scratch: vec![zero; scratch_len],
            out: vec![zero; size],
        }
    }

    /// Spectrum of the cross-correlation `r(tau) = sum_{i in block} x[i] x[i+tau]`
    /// for channel `k` over frames `[s0, s1)`, written into `self.spec`.
    fn cross_spectrum(&mut self, sig: &Signals, k: usize, s0: usize, s1: usize, lags: usize) {
        let n = self.size;
        let x = &sig.cols[k];
        let reach = (s1 + lags).min(sig.frames);
        // Pack the block (real part) and the block plus its lag reach
        // (imaginary part) into one complex transform.
        for (i, z) in self.buf.iter_mut().enumerate() {
            let f = s0 + i;
            let re = if f < s1 { x[f] } else { 0.0 };
            let im = if f < reach { x[f] } else { 0.0 };
            *z = Complex::new(re, im);
        }
        self.forward
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        for m in 0..n {
            let zm = self.buf[m];
            let zc = self.buf[(n - m) % n].conj();
            let a = (zm + zc) * 0.5;
            let c = (zm - zc) * Complex::new(0.0, -0.5);
            self.spec[m] = a.conj() * c;
        }
    }

    /// Block lagged products for channel `k` and optionally a second channel
    /// (both real results come out of one inverse transform).
    fn block_products(
        &mut self,
        sig: &Signals,
        k: usize,
        k1: Option<usize>,
        s0: usize,
        s1: usize,
        lags: usize,
    ) -> (Vec<f64>, Vec<f64>) {
        let n = self.size;
        self.cross_spectrum(sig, k, s0, s1, lags);
        self.out.copy_from_slice(&self.spec);
        if let Some(k1) = k1 {
            self.cross_spectrum(sig, k1, s0, s1, lags);
            let i = Complex::new(0.0, 1.0);
            for (o, s) in self.out.iter_mut().zip(&self.spec) {
                *o += i * s;
            }
        }
        self.inverse
            .process_with_scratch(&mut self.out, &mut self.scratch);
        let scale = 1.0 / n as f64;
        let r0 = self.out[..=lags].iter().map(|z| z.re * scale).collect();
        let r1 = self.out[..=lags].iter().map(|z| z.im * scale).collect();
        (r0, r1)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::domain::rng::SplitMix64;

    fn noisy_columns(channels: usize, frames: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = SplitMix64::new(seed);
        (0..channels)
            .map(|k| {
                (0..frames)
                    .map(|f| 40.0 * (f as f64 * 0.21 + k as f64).sin() + 170.0 + rng.normal())
                    .collect()
            })
            .collect()
    }

    /// Pearson coefficient written out with two-pass means, as the definition reads.
    pub(in crate::domain::cycle) fn direct_pearson(x: &[f64], s: usize, tau: usize) -> f64 {
        let a = &x[s..x.len() - tau];
        let b = &x[s + tau..];
        let n = a.len() as f64;
        let ma = a.iter().sum::<f64>() / n;
        let mb = b.iter().sum::<f64>() / n;
        let cov: f64 = a.iter().zip(b).map(|(p, q)| (p - ma) * (q - mb)).sum();
        let va: f64 = a.iter().map(|p| (p - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|q| (q - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    }

    #[test]
    fn block_fft_sums_match_frame_by_frame_sums() {
        let cols = noisy_columns(5, 900, 3);
        let sig = Signals::new(&cols);
        let lags = 60;
        let mut fft = BlockFft::new(lags);
        let block = BlockFft::block_len(lags);
        let mut by_block = LagSums::at_end(&sig, lags);
        let mut by_frame = LagSums::at_end(&sig, lags);
        let mut s = sig.frames;
        while s > 0 {
            let next = s.saturating_sub(block);
            by_block.extend_to(&sig, next, &mut fft);
            while by_frame.start > next {
                by_frame.step_down(&sig);
            }
            for (a, b) in by_block.sums.iter().zip(&by_frame.sums) {
                assert!((a - b).abs() < 1e-7 * (1.0 + b.abs()), "{a} vs {b}");
            }
            s = next;
        }
    }

    #[test]
    fn mean_curve_equals_the_pearson_definition_at_every_lag() {
        let cols = noisy_columns(4, 300, 9);
        let sig = Signals::new(&cols);
        let lags = 80;
        let mut sums = LagSums::at_end(&sig, lags);
        while sums.start > 37 {
            sums.step_down(&sig);
        }
        let a = sums.mean_curve(&sig, lags);
        for (tau, &v) in a.iter().enumerate() {
            let want = cols.iter().map(|x| direct_pearson(x, 37, tau)).sum::<f64>() / 4.0;
            assert!((v - want).abs() < 1e-9, "tau {tau}: {v} vs {want}");
        }
    }

    #[test]
    fn stepping_up_undoes_stepping_down() {
        let cols = noisy_columns(3, 200, 1);
        let sig = Signals::new(&cols);
        let mut sums = LagSums::at_end(&sig, 30);
        while sums.start > 50 {
            sums.step_down(&sig);
        }
        let before = sums.sums.clone();
        for _ in 0..10 {
            sums.step_down(&sig);
        }
        for _ in 0..10 {
            sums.step_up(&sig);
        }
        assert_eq!(sums.start, 50);
        for (a, b) in sums.sums.iter().zip(&before) {
            assert!((a - b).abs() < 1e-8, "{a} vs {b}");
        }
    }

    #[test]
    fn a_window_that_is_constant_has_coefficient_zero() {
        // Standing still for 100 frames, then moving: windows inside the
        // still part have no variance and must not yield NaN or noise.
        let mut col: Vec<f64> = vec![5.0; 100];
        col.extend((0..100).map(|f| (f as f64 * 0.3).sin()));
        let sig = Signals::new(&[col]);
        let lag = 150;
        assert_eq!(sig.pearson(0, 0, lag, sig.lag_sum(0, 0, lag)), 0.0);
        let moving = sig.pearson(0, 100, 21, sig.lag_sum(0, 100, 21));
        assert!(moving > 0.9, "{moving}");
    }
}
