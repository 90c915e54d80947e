//! PCA at studio-library scale and the gait-model pipeline.
//!
//! - a random 3000 x 10000 matrix, top 20 components by the randomized path
//!   (target: under 3 s on one core), and the exact Gram path at the size
//!   of the real walk set;
//! - with `MOTIONSMITH_DATA`: analyze of the 175 real walks end to end
//!   (parse, cycle, resample, PCA, features; target under 1 s), and
//!   emphasize and score of one walk with a cached model through the router
//!   (target under 5 ms), printing the memory of the cached model.
//!
//! `cargo bench --bench pca`

#[allow(dead_code)]
#[path = "../tests/common/data.rs"]
mod data;
#[path = "common/router.rs"]
mod router;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use motionsmith::cache::model_bytes;
use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::domain::gait::{self, FeatureParams, TrainingClip, TrainingOptions};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::pca::{PcaParams, Solver};
use motionsmith::domain::rng::SplitMix64;
use nalgebra::DMatrix;
use std::hint::black_box;

use data::{LabelledWalk, data_dir, labelled_walks};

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

/// The real walks with their labels, by file name.
fn real_walks() -> Option<Vec<LabelledWalk>> {
    Some(labelled_walks(&data_dir()?))
}

fn gait(c: &mut Criterion) {
    let Some(walks) = real_walks() else { return };
    let mut group = c.benchmark_group("gait");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(15));
    let train_all = |walks: &[LabelledWalk]| {
        let clips: Vec<TrainingClip> = walks
            .iter()
            .map(|w| TrainingClip {
                name: w.name.clone(),
                bvh: bvh::parse(&w.text, &BvhLimits::default()).expect("parse"),
                labels: w.labels.clone(),
            })
            .collect();
        gait::train(
            &clips,
            &TrainingOptions::default(),
            &FeatureParams::default(),
            &Never,
        )
        .expect("train")
    };
    group.bench_function("analyze_175_walks_end_to_end", |b| {
        b.iter(|| black_box(train_all(black_box(&walks))))
    });

    let model = train_all(&walks);
    let export = serde_json::to_vec(&model).expect("export");
    eprintln!(
        "cached model of the 175 walks: about {} bytes in memory, {} bytes exported as JSON",
        model_bytes(&model),
        export.len()
    );
    let client = router::Client::new();
    let send = |uri: &str, body: &serde_json::Value| client.post(uri, body);
    let id = client.analyze(&walks);
    let walk = &walks
        .iter()
        .find(|w| w.name.contains("normal"))
        .expect("a normal walk")
        .text;
    let emphasize = serde_json::json!({
        "model_id": id, "bvh": walk,
        "features": [{"attribute": "gender", "toward": "female", "amount": 3}],
    });
    group.bench_function("emphasize_one_walk_cached_model_via_router", |b| {
        b.iter(|| black_box(send("/v1/emphasize", &emphasize)))
    });
    // As before ground contact: no foot locking, no contact report.
    let mut unlocked = emphasize.clone();
    unlocked["foot_lock"] = serde_json::json!(false);
    unlocked["contacts"] = serde_json::json!(false);
    group.bench_function(
        "emphasize_one_walk_cached_model_via_router_without_foot_lock",
        |b| b.iter(|| black_box(send("/v1/emphasize", &unlocked))),
    );
    // The same walk already cut to one cycle: what the model costs without
    // cycle extraction.
    let parsed = bvh::parse(walk, &BvhLimits::default()).expect("walk");
    let cut = gait::cycle_of("walk", &parsed, gait::CycleMode::Auto, &Never).expect("cycle");
    let cut_text = bvh::write(&cut.bvh);
    let emphasize_cut = serde_json::json!({
        "model_id": id, "bvh": cut_text, "cycle": "whole",
        "features": [{"attribute": "gender", "toward": "female", "amount": 3}],
    });
    group.bench_function("emphasize_one_cut_cycle_cached_model_via_router", |b| {
        b.iter(|| black_box(send("/v1/emphasize", &emphasize_cut)))
    });
    let score_cut = serde_json::json!({"model_id": id, "bvh": cut_text, "cycle": "whole"});
    group.bench_function("score_one_cut_cycle_cached_model_via_router", |b| {
        b.iter(|| black_box(send("/v1/score", &score_cut)))
    });
    group.bench_function("cycle_extraction_of_one_walk", |b| {
        b.iter(|| {
            black_box(
                gait::cycle_of("walk", black_box(&parsed), gait::CycleMode::Auto, &Never)
                    .expect("cycle"),
            )
        })
    });
    let score = serde_json::json!({"model_id": id, "bvh": walk});
    group.bench_function("score_one_walk_cached_model_via_router", |b| {
        b.iter(|| black_box(send("/v1/score", &score)))
    });
    group.finish();
}

criterion_group!(benches, pca, gait);
criterion_main!(benches);
