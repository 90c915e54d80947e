//! Principal component analysis of an N x P data matrix (N observations as
//! rows, P variables as columns) with P in the thousands.
//!
//! The P x P covariance is never formed. Small sets go through the N x N
//! Gram matrix and a dense symmetric eigen-decomposition (exact); large sets
//! through a randomized range finder with power iterations (Halko, Martinsson
//! and Tropp), whose cost is a handful of N x P x (k + oversampling) products.
//! Centring is implicit on the randomized path, so the input is never copied.
//!
//! ```
//! use motionsmith::domain::pca::{PcaParams, Centering};
//! use nalgebra::DMatrix;
//! let x = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 2.0, 4.0, 3.0, 6.0]);
//! let model = PcaParams::new(1).fit(&x).unwrap();
//! assert!((model.explained_variance_ratio[0] - 1.0).abs() < 1e-12);
//! assert_eq!(model.centering, Centering::Mean);
//! ```

use nalgebra::{DMatrix, Dyn, SymmetricEigen, ViewStorage};
use serde::{Deserialize, Serialize};

use crate::domain::rng::SplitMix64;

/// Whether the column means are removed before the decomposition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Centering {
    /// Standard PCA: components describe variation around the mean.
    #[default]
    Mean,
    /// The paper's formulation: no centring, so component 1 is close to the
    /// average observation.
    None,
}

/// How the decomposition is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Exact for N <= [`EXACT_MAX_ROWS`], randomized above.
    #[default]
    Auto,
    /// N x N Gram matrix and a dense symmetric eigen-decomposition.
    Exact,
    /// Randomized range finder with power iterations.
    Randomized,
}

/// Largest N for which `Solver::Auto` takes the exact Gram path: the dense
/// eigen-decomposition grows as N^3 (40 s and more at N = 3000 here).
pub const EXACT_MAX_ROWS: usize = 500;

/// Parameters of a fit, apart from the fitted model.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaParams {
    /// Number of components to keep (capped by the rank bound of the data).
    pub components: usize,
    pub centering: Centering,
    pub solver: Solver,
    /// Extra random directions of the range finder beyond `components`.
    pub oversampling: usize,
    /// Power iterations of the range finder (sharpen a slowly decaying spectrum).
    pub power_iterations: usize,
    /// Seed of the random test matrix (the result is deterministic).
    pub seed: u64,
}

impl PcaParams {
    pub fn new(components: usize) -> Self {
        PcaParams {
            components,
            centering: Centering::Mean,
            solver: Solver::Auto,
            oversampling: 10,
            power_iterations: 4,
            seed: 0x5eed_09ca,
        }
    }

    pub fn centering(mut self, centering: Centering) -> Self {
        self.centering = centering;
        self
    }

    pub fn solver(mut self, solver: Solver) -> Self {
        self.solver = solver;
        self
    }

    /// Fits the model to `data` (N rows of P variables).
    pub fn fit(&self, data: &DMatrix<f64>) -> Result<PcaModel, PcaError> {
        let (n, p) = data.shape();
        if n == 0 || p == 0 {
            return Err(PcaError::Empty { rows: n, cols: p });
        }
        if let Some(pos) = data.iter().position(|v| !v.is_finite()) {
            return Err(PcaError::NonFinite {
                row: pos % n,
                col: pos / n,
            });
        }
        if self.components == 0 {
            return Err(PcaError::NoComponents);
        }
        let mean: Vec<f64> = match self.centering {
            Centering::Mean => data.column_iter().map(|c| c.sum() / n as f64).collect(),
            Centering::None => vec![0.0; p],
        };
        let rank_bound = match self.centering {
            Centering::Mean => n.saturating_sub(1),
            Centering::None => n,
        }
        .min(p);
        if rank_bound == 0 {
            return Err(PcaError::TooFewRows { rows: n });
        }
        let k = self.components.min(rank_bound);
        let total: f64 = data
            .column_iter()
            .zip(&mean)
            .map(|(c, m)| c.iter().map(|v| (v - m) * (v - m)).sum::<f64>())
            .sum();
        let exact = match self.solver {
            Solver::Exact => true,
            Solver::Randomized => false,
            Solver::Auto => n <= EXACT_MAX_ROWS,
        };
        let (sigma2, vectors) = if exact {
            exact_decomposition(data, &mean, k)
        } else {
            randomized_decomposition(data, &mean, k, self)
        };
        finish(data, mean, self.centering, total, sigma2, vectors)
    }
}

/// A fitted PCA: mean, orthonormal components, variances and training scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PcaModel {
    pub centering: Centering,
    /// Column means removed before projecting (zeros for `Centering::None`).
    pub mean: Vec<f64>,
    /// Unit-length component vectors (k of length P), strongest first. The
    /// sign is fixed so that each vector's largest-magnitude entry is positive.
    pub components: Vec<Vec<f64>>,
    /// Squared singular values of the centred data, one per component.
    pub singular_values_squared: Vec<f64>,
    /// Variance of the training scores on each component: sigma^2 / (N - 1)
    /// with mean centring, sigma^2 / N (second moment) without.
    pub explained_variance: Vec<f64>,
    /// Share of the total sum of squares (over all P variables, not only the
    /// kept components) explained by each component.
    pub explained_variance_ratio: Vec<f64>,
    /// Total sum of squares of the centred data.
    pub total_sum_squares: f64,
    /// Scores of the training rows: N rows of k values.
    pub scores: Vec<Vec<f64>>,
}

impl PcaModel {
    pub fn variables(&self) -> usize {
        self.mean.len()
    }

    pub fn n_components(&self) -> usize {
        self.components.len()
    }

    /// Scores of one observation (length P) on every kept component.
    pub fn transform(&self, x: &[f64]) -> Result<Vec<f64>, PcaError> {
        self.check_len(x.len())?;
        Ok(self
            .components
            .iter()
            .map(|v| {
                v.iter()
                    .zip(x.iter().zip(&self.mean))
                    .map(|(vi, (xi, mi))| vi * (xi - mi))
                    .sum()
            })
            .collect())
    }

    /// The observation mean + sum_k s_k v_k (the part the model explains).
    pub fn reconstruct(&self, scores: &[f64]) -> Result<Vec<f64>, PcaError> {
        if scores.len() != self.components.len() {
            return Err(PcaError::LengthMismatch {
                expected: self.components.len(),
                found: scores.len(),
            });
        }
        let mut out = self.mean.clone();
        for (s, v) in scores.iter().zip(&self.components) {
            for (o, vi) in out.iter_mut().zip(v) {
                *o += s * vi;
            }
        }
        Ok(out)
    }

    /// Splits an observation into its scores and the residual outside the
    /// kept components (x = mean + sum_k s_k v_k + residual).
    pub fn decompose(&self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>), PcaError> {
        let scores = self.transform(x)?;
        let fit = self.reconstruct(&scores)?;
        let residual = x.iter().zip(&fit).map(|(a, b)| a - b).collect();
        Ok((scores, residual))
    }

    /// Loadings of component `c` (0-based): the vector scaled by the standard
    /// deviation of its scores, in the units of the variables.
    pub fn loadings(&self, c: usize) -> Option<Vec<f64>> {
        let v = self.components.get(c)?;
        let sd = self.explained_variance[c].sqrt();
        Some(v.iter().map(|x| x * sd).collect())
    }

    /// Per-variable importance of component `c` (0-based): the squared entries
    /// of its unit vector, so they sum to 1 (the paper's fig. 4, per variable).
    pub fn importance(&self, c: usize) -> Option<Vec<f64>> {
        Some(self.components.get(c)?.iter().map(|x| x * x).collect())
    }

    fn check_len(&self, found: usize) -> Result<(), PcaError> {
        if found != self.mean.len() {
            return Err(PcaError::LengthMismatch {
                expected: self.mean.len(),
                found,
            });
        }
        Ok(())
    }
}

/// Why a fit or projection failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PcaError {
    #[error("the data matrix is empty ({rows} rows x {cols} columns)")]
    Empty { rows: usize, cols: usize },
    #[error("value at row {row}, column {col} is not finite")]
    NonFinite { row: usize, col: usize },
    #[error("at least one component must be requested")]
    NoComponents,
    #[error("{rows} observation(s) leave no variance after centring")]
    TooFewRows { rows: usize },
    #[error("expected {expected} values, found {found}")]
    LengthMismatch { expected: usize, found: usize },
}

type StridedView<'a> = nalgebra::Matrix<f64, Dyn, Dyn, ViewStorage<'a, f64, Dyn, Dyn, Dyn, Dyn>>;

/// X^T viewed without copying (P x N).
fn transposed(data: &DMatrix<f64>) -> StridedView<'_> {
    let (n, p) = data.shape();
    StridedView::from_slice_with_strides(data.as_slice(), p, n, n, 1)
}

/// Dimensions above which nalgebra hands a product to its blocked gemm
/// kernel; below it, its fallback mishandles a strided left operand.
const GEMM_MIN_DIM: usize = 6;

/// A^T B. Large products go through the blocked kernel on a transposed view
/// (nalgebra's own `tr_mul` is a loop of dot products, several times slower).
fn tr_mul(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    if a.nrows().min(a.ncols()).min(b.ncols()) >= GEMM_MIN_DIM {
        transposed(a) * b
    } else {
        a.tr_mul(b)
    }
}

/// A A^T for a wide A.
fn gram(a: &DMatrix<f64>) -> DMatrix<f64> {
    if a.nrows().min(a.ncols()) >= GEMM_MIN_DIM {
        a * transposed(a)
    } else {
        a * a.transpose()
    }
}

/// (X - 1 mu^T) M, centring applied after the product.
fn centred_mul(data: &DMatrix<f64>, mean: &[f64], m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = data * m;
    for j in 0..m.ncols() {
        let shift: f64 = m.column(j).iter().zip(mean).map(|(a, b)| a * b).sum();
        out.column_mut(j).add_scalar_mut(-shift);
    }
    out
}

/// (X - 1 mu^T)^T M.
fn centred_tr_mul(data: &DMatrix<f64>, mean: &[f64], m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = tr_mul(data, m);
    for j in 0..m.ncols() {
        let colsum = m.column(j).sum();
        for (o, mu) in out.column_mut(j).iter_mut().zip(mean) {
            *o -= mu * colsum;
        }
    }
    out
}

/// Eigenpairs of a symmetric matrix, largest eigenvalue first.
fn sorted_eigen(g: DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let eig = SymmetricEigen::new(g);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let values = order.iter().map(|&i| eig.eigenvalues[i].max(0.0)).collect();
    let vectors = DMatrix::from_columns(
        &order
            .iter()
            .map(|&i| eig.eigenvectors.column(i).into_owned())
            .collect::<Vec<_>>(),
    );
    (values, vectors)
}

/// Exact path: eigen-decomposition of the N x N Gram matrix of centred rows.
/// Returns sigma^2 and the P x k right singular vectors.
fn exact_decomposition(data: &DMatrix<f64>, mean: &[f64], k: usize) -> (Vec<f64>, DMatrix<f64>) {
    let mut xc = data.clone();
    for (mut col, m) in xc.column_iter_mut().zip(mean) {
        col.add_scalar_mut(-m);
    }
    let (values, u) = sorted_eigen(gram(&xc));
    let u = u.columns(0, k).into_owned();
    let v = tr_mul(&xc, &u);
    (values[..k].to_vec(), normalise_columns(v))
}

/// Randomized path: range finder Q (N x l) with power iterations, then the
/// small l x l problem Q^T Xc Xc^T Q.
fn randomized_decomposition(
    data: &DMatrix<f64>,
    mean: &[f64],
    k: usize,
    params: &PcaParams,
) -> (Vec<f64>, DMatrix<f64>) {
    let (n, p) = data.shape();
    let l = (k + params.oversampling).min(n).min(p);
    let mut rng = SplitMix64::new(params.seed);
    let omega = DMatrix::from_fn(p, l, |_, _| rng.normal());
    let mut q = orthonormal(centred_mul(data, mean, &omega));
    for _ in 0..params.power_iterations {
        let z = orthonormal(centred_tr_mul(data, mean, &q));
        q = orthonormal(centred_mul(data, mean, &z));
    }
    // B^T = Xc^T Q (P x l); B B^T = (B^T)^T B^T is l x l.
    let bt = centred_tr_mul(data, mean, &q);
    let small = tr_mul(&bt, &bt);
    let (values, w) = sorted_eigen(small);
    let w = w.columns(0, k).into_owned();
    let v = bt * w;
    (values[..k].to_vec(), normalise_columns(v))
}

fn orthonormal(m: DMatrix<f64>) -> DMatrix<f64> {
    m.qr().q()
}

/// Scales each column to unit length; a zero column stays zero.
fn normalise_columns(mut v: DMatrix<f64>) -> DMatrix<f64> {
    for mut col in v.column_iter_mut() {
        let norm = col.norm();
        if norm > 0.0 {
            col /= norm;
        }
    }
    v
}

/// Drops numerically null components, fixes signs and computes the scores.
fn finish(
    data: &DMatrix<f64>,
    mean: Vec<f64>,
    centering: Centering,
    total: f64,
    sigma2: Vec<f64>,
    vectors: DMatrix<f64>,
) -> Result<PcaModel, PcaError> {
    let n = data.nrows();
    let top = sigma2.first().copied().unwrap_or(0.0);
    // Eigenvalues below this are rounding noise of the Gram products.
    let floor = top * 1e-20 + f64::MIN_POSITIVE;
    let keep = sigma2.iter().take_while(|&&s| s > floor).count();
    if keep == 0 {
        return Err(PcaError::TooFewRows { rows: n });
    }
    let mut components: Vec<Vec<f64>> = Vec::with_capacity(keep);
    for c in 0..keep {
        let mut v: Vec<f64> = vectors.column(c).iter().copied().collect();
        let lead = v
            .iter()
            .copied()
            .max_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap_or(0.0);
        if lead < 0.0 {
            v.iter_mut().for_each(|x| *x = -*x);
        }
        components.push(v);
    }
    let vmat = DMatrix::from_fn(mean.len(), keep, |i, j| components[j][i]);
    let score_mat = centred_mul(data, &mean, &vmat);
    let scores = (0..n)
        .map(|i| score_mat.row(i).iter().copied().collect())
        .collect();
    let sigma2 = sigma2[..keep].to_vec();
    let denom = match centering {
        Centering::Mean => (n.max(2) - 1) as f64,
        Centering::None => n as f64,
    };
    Ok(PcaModel {
        centering,
        explained_variance: sigma2.iter().map(|s| s / denom).collect(),
        explained_variance_ratio: sigma2
            .iter()
            .map(|s| if total > 0.0 { s / total } else { 0.0 })
            .collect(),
        singular_values_squared: sigma2,
        total_sum_squares: total,
        mean,
        components,
        scores,
    })
}

#[cfg(test)]
mod tests;
