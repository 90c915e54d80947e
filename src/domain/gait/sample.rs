//! Sampling individuals from a gait model (issue 16): component scores and
//! a cycle duration drawn from the training set's distribution, optionally
//! conditioned on attribute axes and on speed, deterministic from a seed.
//!
//! The distribution is the Gaussian with the mean and covariance of the
//! training rows `[s_1 .. s_k, duration_s]` (scores and cycle duration of
//! every training clip). With mean centring the scores' covariance is the
//! diagonal of the per-component variances, so this is the per-component
//! draw; it also carries how the cycle duration goes with the components
//! (slow walkers walk differently), and stays right for the uncentred
//! model, whose scores are correlated.
//!
//! Standard normals come from a Latin hypercube (each of the `count`
//! draws of one dimension falls in its own of `count` equal-probability
//! strata, the strata shuffled per dimension), a batch spanning it evenly,
//! then each dimension's batch is centred and scaled to unit variance, so
//! the variance of each component over a batch is the model's (a Latin
//! hypercube's own batch of 50 still varies by up to +-60% on a component
//! of 16, from its tail strata).
//!
//! A draw is a walk only on the model's phase: its vector must be read
//! from its own start by the alignment that scoring uses
//! ([`super::vectorise::series_phase`]), as every training row is. Draws
//! far out on components 1, 2 and 3 together (about 1 in 1500 on the 175
//! shared walks: seed 3's draw 43 at +2.3, +1.7 and +1.6 standard
//! deviations) correlate with the mean walk as well about a third of a
//! cycle later as at their start, so scoring reads them from there, as
//! another walk. Such draws are redrawn (new standard normals from the
//! same generator, the batch moment-matched again) until none is left, at
//! most `MAX_REDRAWS` (8) rounds.
//!
//! Conditioning on features fixes linear functions of the draw (the
//! position on an attribute axis, in standard deviations; the speed): each
//! draw `y` is moved to `y + S W (W' S W)^-1 (t - W' y - b)`, which turns a
//! draw of the Gaussian into a draw of the Gaussian given `W' y + b = t`,
//! with targets `t` drawn from `N(amount, spread^2)` (stratified too).

use serde::{Deserialize, Serialize};

use crate::domain::rng::SplitMix64;

use super::emphasize::{MAX_AMOUNT, SPEED_RANGE, feature_axis};
use super::model::{GaitModel, TrainingError};
use super::score::EmphasisError;
use super::vectorise::whole_frame_phase;

/// Most individuals in one request.
pub const MAX_COUNT: usize = 100;

/// Rounds of redrawing the draws off the model's phase (see [`sample`]).
const MAX_REDRAWS: usize = 8;
/// Whether a draw's walk is on the model's phase: read from its own start,
/// to the nearest frame, by the alignment score uses ([`super::best_phase`]; its
/// whole-frame step, which is all the check needs: a draw on the phase is
/// found within 1e-4 frames of it, the one seen off it 11 frames away).
struct PhaseCheck<'m> {
    model: &'m GaitModel,
    /// The mean walk's part outside the kept components (see
    /// `WalkBase::residual`).
    residual: Vec<f64>,
}

impl<'m> PhaseCheck<'m> {
    fn new(model: &'m GaitModel) -> Result<Self, EmphasisError> {
        let (_, residual) = model
            .pca
            .decompose(&model.mean_vector)
            .map_err(TrainingError::from)?;
        Ok(PhaseCheck { model, residual })
    }

    fn holds(&self, scores: &[f64]) -> bool {
        let Ok(fit) = self.model.pca.reconstruct(scores) else {
            return true;
        };
        let x: Vec<f64> = fit.iter().zip(&self.residual).map(|(a, b)| a + b).collect();
        whole_frame_phase(&x, &self.model.mean_vector, self.model.frames) == 0
    }
}

/// One standard normal draw, not stratified (a redraw).
fn fresh_normal(rng: &mut SplitMix64) -> f64 {
    normal_quantile(rng.next_f64().clamp(1e-12, 1.0 - 1e-12))
}

/// A condition on one attribute: its position on the axis toward `toward`
/// has mean `amount` and standard deviation `spread` (both in standard
/// deviations of the training clips' projections on that axis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureCondition {
    pub attribute: String,
    pub toward: String,
    pub amount: f64,
    pub spread: f64,
}

/// Which way a speed condition points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pace {
    /// Shorter cycles than the training mean.
    Fast,
    /// Longer cycles.
    Slow,
}

/// A condition on the cycle duration: `amount` standard deviations of the
/// training cycle durations toward `toward`, with a spread of `spread`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedCondition {
    pub toward: Pace,
    pub amount: f64,
    pub spread: f64,
}

/// What to sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampleRequest {
    pub count: usize,
    pub seed: u64,
    pub features: Vec<FeatureCondition>,
    pub speed: Option<SpeedCondition>,
}

/// One sampled individual.
#[derive(Debug, Clone, PartialEq)]
pub struct Individual {
    /// Scores on each kept component.
    pub scores: Vec<f64>,
    /// Cycle duration, seconds.
    pub duration_s: f64,
    /// Where its walk starts in its cycle, as a fraction in [0, 1).
    pub phase: f64,
}

/// The inverse of the standard normal distribution function, by Acklam's
/// rational approximation (relative error below 1.2e-9), for `p` in (0, 1).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let poly = |coef: &[f64], x: f64| coef.iter().fold(0.0, |acc, c| acc * x + c);
    let tail = |q: f64| {
        let r = (-2.0 * q.ln()).sqrt();
        poly(&C, r) / (poly(&D, r) * r + 1.0)
    };
    if p < LOW {
        tail(p)
    } else if p > 1.0 - LOW {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        poly(&A, r) * q / (poly(&B, r) * r + 1.0)
    }
}

/// `count` standard normal draws in each of `dims` dimensions, `[draw][dim]`,
/// from a Latin hypercube.
fn stratified_normals(rng: &mut SplitMix64, count: usize, dims: usize) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; dims]; count];
    let n = count as f64;
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..count).collect();
        for i in (1..count).rev() {
            strata.swap(i, rng.below(i as u64 + 1) as usize);
        }
        for (row, &s) in out.iter_mut().zip(&strata) {
            // Keep p off 0 and 1, where the quantile is infinite.
            let p = ((s as f64 + rng.next_f64()) / n).clamp(1e-12, 1.0 - 1e-12);
            row[d] = normal_quantile(p);
        }
    }
    out
}

/// The draws of each dimension centred and scaled to mean 0 and variance 1
/// (N - 1) over the batch (left as they are for fewer than two draws): a
/// Latin hypercube's batch of 50 still has a sample variance anywhere in
/// about 0.8..1.6 per dimension (its tail strata reach to infinity), which
/// is then the model's variance exactly. The order, and so the strata, are
/// kept.
fn moment_matched(mut z: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = z.len();
    if n < 2 {
        return z;
    }
    for d in 0..z[0].len() {
        let mean = z.iter().map(|row| row[d]).sum::<f64>() / n as f64;
        let var = z.iter().map(|row| (row[d] - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sd = if var > 0.0 { var.sqrt() } else { 1.0 };
        for row in &mut z {
            row[d] = (row[d] - mean) / sd;
        }
    }
    z
}

/// Lower-triangular `l` with `l l' = s` for a symmetric positive
/// semi-definite `s` (row-major, m x m); columns of pivots that vanish
/// (a direction of no variance) are left zero.
fn psd_cholesky(s: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let m = s.len();
    let mut l = vec![vec![0.0; m]; m];
    let scale = (0..m)
        .map(|i| s[i][i].abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    for j in 0..m {
        let d = s[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d <= 1e-12 * scale {
            continue;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in j + 1..m {
            let v = s[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = v / ljj;
        }
    }
    l
}

/// Solves `a x = b` (small, dense) by Gaussian elimination with partial
/// pivoting; `None` when `a` is singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = a.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() <= 1e-9 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c].clone();
        for r in c + 1..n {
            let f = a[r][c] / pivot[c];
            for (v, p) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *v -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let tail: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - tail) / a[r][r];
    }
    Some(x)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The training rows `[scores.., duration_s]`: their mean and covariance
/// (N - 1). A model whose durations do not line up with its scores gets
/// the duration uncorrelated, from the speed statistics.
fn training_distribution(model: &GaitModel) -> (Vec<f64>, Vec<Vec<f64>>) {
    let k = model.pca.components.len();
    let rows = &model.pca.scores;
    let n = rows.len();
    let durations = &model.speed.durations_s;
    let with_durations = durations.len() == n;
    let row = |i: usize| -> Vec<f64> {
        let mut r = rows[i].clone();
        r.push(if with_durations {
            durations[i]
        } else {
            model.speed.mean_s
        });
        r
    };
    let m = k + 1;
    let mut mean = vec![0.0; m];
    for i in 0..n {
        for (a, v) in mean.iter_mut().zip(row(i)) {
            *a += v / n as f64;
        }
    }
    let mut cov = vec![vec![0.0; m]; m];
    let denominator = n.saturating_sub(1).max(1) as f64;
    for i in 0..n {
        let d: Vec<f64> = row(i).iter().zip(&mean).map(|(v, m)| v - m).collect();
        for a in 0..m {
            for b in 0..m {
                cov[a][b] += d[a] * d[b] / denominator;
            }
        }
    }
    if !with_durations || n < 2 {
        // Without per-clip durations: the components' own variances and
        // the speed statistics' spread.
        for (a, row) in cov.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v = if a != b {
                    0.0
                } else if a < k {
                    model.pca.explained_variance[a]
                } else {
                    model.speed.sd_s * model.speed.sd_s
                };
            }
        }
    }
    (mean, cov)
}

/// One linear condition `w . y + b` on a draw, with its target's mean and
/// spread.
struct Condition {
    w: Vec<f64>,
    b: f64,
    amount: f64,
    spread: f64,
}

fn check_amount(field: &'static str, what: &str, v: f64, low: f64) -> Result<(), EmphasisError> {
    if v.is_finite() && v >= low && v.abs() <= MAX_AMOUNT {
        Ok(())
    } else {
        Err(EmphasisError::OutOfRange {
            field,
            reason: format!("{what} {v} is not a finite number in {low}..={MAX_AMOUNT}"),
        })
    }
}

fn conditions(model: &GaitModel, req: &SampleRequest) -> Result<Vec<Condition>, EmphasisError> {
    let k = model.pca.components.len();
    let mut out = Vec::new();
    for (i, f) in req.features.iter().enumerate() {
        check_amount("features", "amount", f.amount, -MAX_AMOUNT)?;
        check_amount("features", "spread", f.spread, 0.0)?;
        if req.features[..i].iter().any(|g| g.attribute == f.attribute) {
            return Err(EmphasisError::OutOfRange {
                field: "features",
                reason: format!("attribute `{}` is conditioned twice", f.attribute),
            });
        }
        let (_, axis, sign) = feature_axis(model, &f.attribute, &f.toward)?;
        // value toward `toward` = sign (d . s - center) / scale.
        let mut w: Vec<f64> = axis
            .direction
            .iter()
            .map(|d| sign * d / axis.scale)
            .collect();
        w.resize(k + 1, 0.0);
        out.push(Condition {
            w,
            b: -sign * axis.center / axis.scale,
            amount: f.amount,
            spread: f.spread,
        });
    }
    if let Some(s) = &req.speed {
        check_amount("speed", "amount", s.amount, -MAX_AMOUNT)?;
        check_amount("speed", "spread", s.spread, 0.0)?;
        let sd = if model.speed.sd_s > 0.0 {
            model.speed.sd_s
        } else {
            return Err(EmphasisError::OutOfRange {
                field: "speed",
                reason: "the model's training cycles all last the same: no speed to condition on"
                    .into(),
            });
        };
        // value toward fast = (mean - duration) / sd.
        let sign = match s.toward {
            Pace::Fast => -1.0,
            Pace::Slow => 1.0,
        };
        let mut w = vec![0.0; k + 1];
        w[k] = sign / sd;
        out.push(Condition {
            w,
            b: -sign * model.speed.mean_s / sd,
            amount: s.amount,
            spread: s.spread,
        });
    }
    Ok(out)
}

/// Draws `req.count` individuals from `model`, deterministic from
/// `req.seed` (the same seed and request give the same individuals), each
/// on the model's phase (see the module docs).
pub fn sample(model: &GaitModel, req: &SampleRequest) -> Result<Vec<Individual>, EmphasisError> {
    if req.count == 0 || req.count > MAX_COUNT {
        return Err(EmphasisError::OutOfRange {
            field: "count",
            reason: format!("{} is outside 1..={MAX_COUNT}", req.count),
        });
    }
    let k = model.pca.components.len();
    let conds = conditions(model, req)?;
    let (mean, cov) = training_distribution(model);
    let l = psd_cholesky(&cov);
    let m = k + 1;
    // S w for each condition, and W' S W.
    let sw: Vec<Vec<f64>> = conds
        .iter()
        .map(|c| cov.iter().map(|row| dot(row, &c.w)).collect())
        .collect();
    let gram: Vec<Vec<f64>> = conds
        .iter()
        .map(|a| sw.iter().map(|s| dot(&a.w, s)).collect())
        .collect();
    if !conds.is_empty() && solve(gram.clone(), vec![0.0; conds.len()]).is_none() {
        return Err(EmphasisError::OutOfRange {
            field: "features",
            reason: "the conditions are not independent in this model (their axes coincide)".into(),
        });
    }
    let mut rng = SplitMix64::new(req.seed);
    let dims = m + conds.len();
    let mut z = stratified_normals(&mut rng, req.count, dims);
    let (low, high) = (
        model.speed.mean_s / SPEED_RANGE.1,
        model.speed.mean_s / SPEED_RANGE.0,
    );
    // One draw's scores and cycle duration from its standard normals.
    let draw = |zi: &[f64]| -> (Vec<f64>, f64) {
        let mut y: Vec<f64> = (0..m)
            .map(|a| mean[a] + (0..=a).map(|b| l[a][b] * zi[b]).sum::<f64>())
            .collect();
        if !conds.is_empty() {
            let gap: Vec<f64> = conds
                .iter()
                .enumerate()
                .map(|(j, c)| c.amount + c.spread * zi[m + j] - dot(&c.w, &y) - c.b)
                .collect();
            let lambda = solve(gram.clone(), gap).unwrap_or_else(|| vec![0.0; conds.len()]);
            for (s, l) in sw.iter().zip(&lambda) {
                for (v, sv) in y.iter_mut().zip(s) {
                    *v += l * sv;
                }
            }
        }
        let duration_s = y[k].clamp(low, high);
        y.truncate(k);
        (y, duration_s)
    };
    let on_phase = PhaseCheck::new(model)?;
    let mut draws: Vec<(Vec<f64>, f64)>;
    let mut redraws = 0;
    loop {
        draws = moment_matched(z.clone())
            .iter()
            .map(|zi| draw(zi))
            .collect();
        let off: Vec<usize> = (0..draws.len())
            .filter(|&i| !on_phase.holds(&draws[i].0))
            .collect();
        if off.is_empty() || redraws == MAX_REDRAWS {
            break;
        }
        redraws += 1;
        for i in off {
            z[i] = (0..dims).map(|_| fresh_normal(&mut rng)).collect();
        }
    }
    let out = draws
        .into_iter()
        .map(|(scores, duration_s)| Individual {
            scores,
            duration_s,
            phase: rng.next_f64(),
        })
        .collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_quantile_matches_known_values_and_is_odd() {
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_985),
            (0.841_344_746, 1.0),
            (0.001, -3.090_232_306),
            (1e-9, -5.997_807_015),
        ] {
            assert!((normal_quantile(p) - z).abs() < 1e-7, "{p}");
            assert!((normal_quantile(1.0 - p) + z).abs() < 1e-6, "{p}");
        }
    }

    #[test]
    fn stratified_draws_fill_every_stratum_once() {
        let mut rng = SplitMix64::new(3);
        let z = stratified_normals(&mut rng, 40, 3);
        for d in 0..3 {
            let mut sorted: Vec<f64> = z.iter().map(|row| row[d]).collect();
            sorted.sort_by(f64::total_cmp);
            for (s, v) in sorted.iter().enumerate() {
                let lo = normal_quantile((s as f64 / 40.0).max(1e-12));
                let hi = normal_quantile(((s + 1) as f64 / 40.0).min(1.0 - 1e-12));
                assert!(
                    *v >= lo - 1e-9 && *v <= hi + 1e-9,
                    "dim {d} stratum {s}: {v}"
                );
            }
        }
    }

    #[test]
    fn moment_matched_draws_have_mean_zero_and_variance_one_in_their_order() {
        let mut rng = SplitMix64::new(3);
        let z = stratified_normals(&mut rng, 50, 4);
        let matched = moment_matched(z.clone());
        for d in 0..4 {
            let col: Vec<f64> = matched.iter().map(|row| row[d]).collect();
            let mean = col.iter().sum::<f64>() / 50.0;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 49.0;
            assert!(
                mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12,
                "{mean} {var}"
            );
            // An increasing map of each dimension: the strata keep their order.
            for (i, j) in (0..50).zip(1..50) {
                let before = z[i][d].total_cmp(&z[j][d]);
                assert_eq!(before, matched[i][d].total_cmp(&matched[j][d]));
            }
        }
        assert_eq!(moment_matched(vec![vec![0.3]]), vec![vec![0.3]]);
    }

    #[test]
    fn the_psd_cholesky_rebuilds_its_matrix_and_skips_dead_directions() {
        // Rank 2 in 3 dimensions: the third row is the sum of the first two.
        let a = [[2.0, 1.0, 0.0], [1.0, 3.0, 1.0]];
        let rows = [a[0].to_vec(), a[1].to_vec(), vec![3.0, 4.0, 1.0]];
        let s: Vec<Vec<f64>> = (0..3)
            .map(|i| (0..3).map(|j| dot(&rows[i], &rows[j])).collect())
            .collect();
        let l = psd_cholesky(&s);
        for i in 0..3 {
            for j in 0..3 {
                let v = dot(&l[i], &l[j]);
                assert!((v - s[i][j]).abs() < 1e-9 * s[i][i].max(1.0), "{i} {j}");
            }
        }
        assert_eq!(l[2][2], 0.0);
    }

    #[test]
    fn solve_solves_and_refuses_singular_systems() {
        let x = solve(vec![vec![0.0, 2.0], vec![3.0, 1.0]], vec![4.0, 5.0]).expect("regular");
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
        assert!(solve(vec![vec![1.0, 2.0], vec![2.0, 4.0]], vec![1.0, 2.0]).is_none());
    }

    fn model() -> &'static GaitModel {
        static MODEL: std::sync::OnceLock<GaitModel> = std::sync::OnceLock::new();
        MODEL.get_or_init(|| {
            super::super::train(
                &super::super::tests::synthetic_set(),
                &super::super::TrainingOptions::default(),
                &super::super::FeatureParams::default(),
                &crate::domain::interrupt::Never,
            )
            .expect("train")
        })
    }

    fn toward_female(model: &GaitModel, scores: &[f64]) -> f64 {
        let g = &super::super::feature_scores(model, scores)["gender"];
        if g.toward == "female" {
            g.value
        } else {
            -g.value
        }
    }

    #[test]
    fn conditions_without_spread_put_every_individual_on_the_target() {
        let model = model();
        let req = SampleRequest {
            count: 12,
            seed: 5,
            features: vec![FeatureCondition {
                attribute: "gender".into(),
                toward: "female".into(),
                amount: 2.0,
                spread: 0.0,
            }],
            speed: Some(SpeedCondition {
                toward: Pace::Slow,
                amount: 1.0,
                spread: 0.0,
            }),
        };
        let people = sample(model, &req).expect("sample");
        assert_eq!(people.len(), 12);
        let want_s = model.speed.mean_s + model.speed.sd_s;
        for p in &people {
            assert!((toward_female(model, &p.scores) - 2.0).abs() < 1e-9);
            assert!((p.duration_s - want_s).abs() < 1e-9, "{}", p.duration_s);
            assert!((0.0..1.0).contains(&p.phase));
        }
        // The rest still varies: the individuals are not one person.
        assert_ne!(people[0].scores, people[1].scores);
        assert_eq!(people, sample(model, &req).expect("again"));
        let other = SampleRequest {
            seed: 6,
            ..req.clone()
        };
        assert_ne!(people, sample(model, &other).expect("other seed"));
    }

    #[test]
    fn bad_requests_are_out_of_range_errors() {
        let model = model();
        let female = |amount: f64, spread: f64| FeatureCondition {
            attribute: "gender".into(),
            toward: "female".into(),
            amount,
            spread,
        };
        let cases = [
            (0, vec![]),
            (MAX_COUNT + 1, vec![]),
            (3, vec![female(1.0, -0.5)]),
            (3, vec![female(f64::NAN, 0.5)]),
            (3, vec![female(1.0, 0.0), female(2.0, 0.0)]),
        ];
        for (count, features) in cases {
            let req = SampleRequest {
                count,
                seed: 1,
                features,
                speed: None,
            };
            assert!(
                matches!(sample(model, &req), Err(EmphasisError::OutOfRange { .. })),
                "{req:?}"
            );
        }
        let unknown = SampleRequest {
            count: 2,
            features: vec![FeatureCondition {
                attribute: "height".into(),
                ..female(1.0, 0.0)
            }],
            ..SampleRequest::default()
        };
        assert!(matches!(
            sample(model, &unknown),
            Err(EmphasisError::UnknownAttribute { .. })
        ));
    }

    /// The synthetic model's walk base and `count` individuals of `seed`.
    fn base_and_people(
        count: usize,
        seed: u64,
    ) -> (super::super::WalkBase<'static>, Vec<Individual>) {
        let model = model();
        let base = super::super::WalkBase::new(model).expect("base");
        let people = sample(
            model,
            &SampleRequest {
                count,
                seed,
                ..SampleRequest::default()
            },
        )
        .expect("sample");
        (base, people)
    }

    #[test]
    fn a_walk_is_whole_cycles_from_its_phase() {
        let (base, people) = base_and_people(3, 2);
        let feet = crate::domain::contact::FeetSpec::default();
        for p in &people {
            let walk = base.walk(p, 3, &feet, None).expect("walk");
            assert_eq!(walk.bvh.frames, 3 * walk.cycle_frames);
            assert!(walk.phase_offset_frames < walk.cycle_frames);
            assert_eq!(walk.score.scores.len(), p.scores.len());
            // Whole cycles: a cycle later, every rotation repeats.
            let layout = walk.bvh.channel_layout();
            for c in (0..layout.len()).filter(|&c| layout[c].1.is_rotation()) {
                let t = walk.cycle_frames;
                let d = walk.bvh.value(0, c) - walk.bvh.value(t, c);
                assert!(d.abs() < 1e-6, "channel {c}: {d}");
            }
        }
        assert!(base.walk(&people[0], 0, &feet, None).is_err());
    }

    #[test]
    fn a_walk_drawn_for_its_lock_scores_back_its_report_once_locked() {
        use crate::domain::contact::{self, FeetSpec, FootLockOptions};
        let model = model();
        let (base, people) = base_and_people(12, 3);
        let feet = FeetSpec::default();
        let floors = contact::common_floor(&[base.reference_cycle()], &feet);
        let options = FootLockOptions {
            release_s: super::super::WALK_RELEASE_S,
            ..FootLockOptions::default()
        };
        let lock = super::super::WalkLock {
            floors: floors.as_ref(),
            options: &options,
        };
        // RMS over the walkers and components (standard deviations of each
        // component) of the locked walk's scores minus the report.
        let error = |lock_aware: bool| {
            let mut sum = 0.0;
            for p in &people {
                let walk = base
                    .walk(p, 3, &feet, lock_aware.then_some(lock))
                    .expect("walk");
                let n = walk.cycle_frames as f64;
                let (locked, _) =
                    contact::foot_lock(&walk.bvh, &feet, lock.floors, Some(n), &options)
                        .expect("lock");
                let read =
                    super::super::score(model, &locked, None, &crate::domain::interrupt::Never)
                        .expect("score");
                for ((a, b), v) in walk
                    .score
                    .scores
                    .iter()
                    .zip(&read.scores)
                    .zip(&model.pca.explained_variance)
                {
                    sum += (a - b).powi(2) / v;
                }
            }
            (sum / (people.len() * model.pca.components.len()) as f64).sqrt()
        };
        let (plain, drawn_for_lock) = (error(false), error(true));
        eprintln!(
            "locked walk to report RMS: {plain:.4} sd drawn plainly, {drawn_for_lock:.4} sd drawn for the lock"
        );
        // Measured: 1.31 sd drawn plainly, 0.40 drawn for the lock.
        assert!(drawn_for_lock <= 0.5 * plain, "{drawn_for_lock} vs {plain}");
    }

    #[test]
    fn a_walk_reports_the_scores_that_score_reads_back() {
        let model = model();
        let (base, people) = base_and_people(40, 5);
        let f = model.frames;
        let frame_time = base.reference_cycle().frame_time;
        let feet = crate::domain::contact::FeetSpec::default();
        for p in &people {
            // One cycle of F frames from phase zero: no resampling, so the
            // walk scored whole is the walk's vector exactly.
            let one = Individual {
                duration_s: f as f64 * frame_time,
                phase: 0.0,
                ..p.clone()
            };
            let walk = base.walk(&one, 1, &feet, None).expect("walk");
            assert_eq!(walk.cycle_frames, f);
            let read = super::super::score(
                model,
                &walk.bvh,
                Some(super::super::CycleMode::Whole),
                &crate::domain::interrupt::Never,
            )
            .expect("score");
            for (a, b) in walk.score.scores.iter().zip(&read.scores) {
                assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{a} {b}");
            }
            // Draws from the components of rows on the model's phase are on
            // it (the phase condition is linear), so the report is the draw.
            let drawn = model.pca.reconstruct(&p.scores).expect("reconstruct");
            let phase = super::super::best_phase(&drawn, &model.mean_vector, f);
            assert!(phase.min(f as f64 - phase) < 1e-5, "phase {phase}");
            for (a, b) in walk.score.scores.iter().zip(&p.scores) {
                assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{a} {b}");
            }
        }
    }
}
