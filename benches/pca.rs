//! PCA at studio-library scale: a random 3000 x 10000 matrix, top 20
//! components by the randomized path (target: under 3 s on one core), and the
//! exact Gram path at the size of the real walk set (175 x 2000).
//!
//! `cargo bench --bench pca`

use criterion::{Criterion, criterion_group, criterion_main};
use motionsmith::domain::pca::{PcaParams, Solver};
use motionsmith::domain::rng::SplitMix64;
use nalgebra::DMatrix;
use std::hint::black_box;
use std::time::Duration;

fn random_matrix(n: usize, p: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = SplitMix64::new(seed);
    DMatrix::from_fn(n, p, |_, _| rng.normal())
}

fn pca(c: &mut Criterion) {
    let mut group = c.benchmark_group("pca");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    let big = random_matrix(3000, 10_000, 1);
    group.bench_function("randomized_3000x10000_top20", |b| {
        let params = PcaParams::new(20).solver(Solver::Randomized);
        b.iter(|| black_box(params.fit(black_box(&big)).expect("fit")))
    });
    drop(big);
    let walks = random_matrix(175, 2000, 2);
    group.bench_function("exact_175x2000_top20", |b| {
        let params = PcaParams::new(20).solver(Solver::Exact);
        b.iter(|| black_box(params.fit(black_box(&walks)).expect("fit")))
    });
    group.finish();
}

criterion_group!(benches, pca);
criterion_main!(benches);
