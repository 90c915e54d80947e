use super::*;

/// N x P matrix = offset + planted rank-`r` structure with decaying scales
/// + small isotropic noise.
fn planted(n: usize, p: usize, scales: &[f64], noise: f64, seed: u64) -> DMatrix<f64> {
    let mut rng = SplitMix64::new(seed);
    let dirs: Vec<Vec<f64>> = scales
        .iter()
        .map(|_| (0..p).map(|_| rng.normal()).collect())
        .collect();
    let offset: Vec<f64> = (0..p).map(|_| rng.uniform(-5.0, 5.0)).collect();
    let mut m = DMatrix::zeros(n, p);
    for i in 0..n {
        let coefs: Vec<f64> = scales.iter().map(|s| s * rng.normal()).collect();
        for j in 0..p {
            let mut v = offset[j] + noise * rng.normal();
            for (c, d) in coefs.iter().zip(&dirs) {
                v += c * d[j];
            }
            m[(i, j)] = v;
        }
    }
    m
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[test]
fn components_are_orthonormal_and_ratios_stay_within_the_total() {
    let x = planted(40, 300, &[10.0, 6.0, 3.0], 0.1, 1);
    let model = PcaParams::new(10).fit(&x).unwrap();
    assert_eq!(model.n_components(), 10);
    for a in 0..10 {
        for b in 0..10 {
            let expected = if a == b { 1.0 } else { 0.0 };
            let d = dot(&model.components[a], &model.components[b]);
            assert!((d - expected).abs() < 1e-9, "v{a}.v{b} = {d}");
        }
    }
    let sum: f64 = model.explained_variance_ratio.iter().sum();
    assert!(sum <= 1.0 + 1e-12 && sum > 0.99, "sum of ratios {sum}");
    for w in model.explained_variance_ratio.windows(2) {
        assert!(w[0] >= w[1]);
    }
}

#[test]
fn a_rank_three_matrix_is_reconstructed_exactly_from_three_components() {
    let x = planted(25, 120, &[4.0, 2.0, 1.0], 0.0, 2);
    let model = PcaParams::new(3).fit(&x).unwrap();
    let ratio: f64 = model.explained_variance_ratio.iter().sum();
    assert!(
        (ratio - 1.0).abs() < 1e-10,
        "three components explain {ratio}"
    );
    for i in 0..25 {
        let row: Vec<f64> = x.row(i).iter().copied().collect();
        let (scores, residual) = model.decompose(&row).unwrap();
        let rnorm = residual.iter().map(|r| r * r).sum::<f64>().sqrt();
        assert!(rnorm < 1e-8, "row {i}: residual norm {rnorm}");
        for (a, b) in scores.iter().zip(&model.scores[i]) {
            assert!((a - b).abs() < 1e-8, "training score {b} vs transform {a}");
        }
    }
}

#[test]
fn explained_variance_is_the_variance_of_the_training_scores() {
    let x = planted(30, 80, &[5.0, 2.0], 0.3, 3);
    let model = PcaParams::new(4).fit(&x).unwrap();
    for c in 0..4 {
        let col: Vec<f64> = model.scores.iter().map(|s| s[c]).collect();
        let mean = col.iter().sum::<f64>() / 30.0;
        let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 29.0;
        assert!(mean.abs() < 1e-9, "scores of a centred fit have zero mean");
        let rel = (var - model.explained_variance[c]).abs() / var;
        assert!(
            rel < 1e-9,
            "component {c}: {var} vs {}",
            model.explained_variance[c]
        );
    }
}

#[test]
fn randomized_and_exact_paths_agree_on_a_decaying_spectrum() {
    let scales: Vec<f64> = (0..15).map(|i| 20.0 * 0.75f64.powi(i)).collect();
    let x = planted(300, 400, &scales, 0.05, 4);
    let exact = PcaParams::new(10).solver(Solver::Exact).fit(&x).unwrap();
    let fast = PcaParams::new(10)
        .solver(Solver::Randomized)
        .fit(&x)
        .unwrap();
    for c in 0..10 {
        let cos = dot(&exact.components[c], &fast.components[c]);
        assert!(cos > 1.0 - 1e-8, "component {c}: cos {cos}");
        let rel = (exact.explained_variance[c] - fast.explained_variance[c]).abs()
            / exact.explained_variance[c];
        assert!(rel < 1e-10, "component {c}: relative variance error {rel}");
    }
}

#[test]
fn without_centring_component_one_follows_the_mean_observation() {
    let x = planted(30, 100, &[1.0, 0.5], 0.05, 5);
    let model = PcaParams::new(3)
        .centering(Centering::None)
        .fit(&x)
        .unwrap();
    assert!(model.mean.iter().all(|&m| m == 0.0));
    let mean: Vec<f64> = x.column_iter().map(|c| c.mean()).collect();
    let norm = dot(&mean, &mean).sqrt();
    let cos = dot(&mean, &model.components[0]).abs() / norm;
    assert!(cos > 0.99, "cos with the mean {cos}");
    assert!(model.explained_variance_ratio[0] > 0.9);
}

#[test]
fn components_are_capped_by_the_rank_bound_of_the_data() {
    let x = planted(5, 50, &[3.0, 2.0, 1.0, 0.5, 0.2, 0.1], 0.01, 6);
    assert_eq!(PcaParams::new(20).fit(&x).unwrap().n_components(), 4);
    let none = PcaParams::new(20).centering(Centering::None);
    assert_eq!(none.fit(&x).unwrap().n_components(), 5);
}

#[test]
fn importance_sums_to_one_and_loadings_scale_by_the_score_deviation() {
    let x = planted(20, 60, &[3.0, 1.0], 0.1, 7);
    let model = PcaParams::new(2).fit(&x).unwrap();
    let imp = model.importance(1).unwrap();
    assert!((imp.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    let load = model.loadings(0).unwrap();
    let sd = model.explained_variance[0].sqrt();
    assert!((load[7] - model.components[0][7] * sd).abs() < 1e-12);
    assert!(model.importance(2).is_none());
}

#[test]
fn bad_input_gets_typed_errors() {
    let empty = DMatrix::<f64>::zeros(0, 4);
    assert_eq!(
        PcaParams::new(1).fit(&empty),
        Err(PcaError::Empty { rows: 0, cols: 4 })
    );
    let mut x = planted(4, 6, &[1.0], 0.1, 8);
    x[(2, 3)] = f64::NAN;
    assert_eq!(
        PcaParams::new(1).fit(&x),
        Err(PcaError::NonFinite { row: 2, col: 3 })
    );
    let one = planted(1, 6, &[1.0], 0.1, 8);
    assert_eq!(
        PcaParams::new(1).fit(&one),
        Err(PcaError::TooFewRows { rows: 1 })
    );
    let model = PcaParams::new(1)
        .fit(&planted(4, 6, &[1.0], 0.1, 8))
        .unwrap();
    assert_eq!(
        model.transform(&[0.0; 5]),
        Err(PcaError::LengthMismatch {
            expected: 6,
            found: 5
        })
    );
}

#[test]
fn a_model_survives_a_json_round_trip_exactly() {
    let model = PcaParams::new(3)
        .fit(&planted(12, 30, &[2.0, 1.0], 0.2, 9))
        .unwrap();
    let text = serde_json::to_string(&model).unwrap();
    let back: PcaModel = serde_json::from_str(&text).unwrap();
    assert_eq!(back, model);
}

#[test]
fn the_same_input_gives_bit_identical_models() {
    let x = planted(600, 50, &[5.0, 3.0, 1.0], 0.5, 10);
    let a = PcaParams::new(3).fit(&x).unwrap();
    let b = PcaParams::new(3).fit(&x).unwrap();
    assert_eq!(a, b);
}
