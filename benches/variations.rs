//! Sampled walkers of the model of the 175 real walks (issue 16): 50
//! variations of 4 cycles, foot-locked, through the router with a cached
//! model (server time; target under 200 ms), and the sampling alone.
//!
//! `MOTIONSMITH_DATA=../shared/data cargo bench --bench variations`

#[allow(dead_code)]
#[path = "../tests/common/data.rs"]
mod data;
#[path = "common/router.rs"]
mod router;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use motionsmith::domain::gait::{self, SampleRequest};

use data::{data_dir, labelled_walks, walks_model};

fn variations(c: &mut Criterion) {
    let Some(root) = data_dir() else { return };
    let mut group = c.benchmark_group("variations");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    let (_, model) = walks_model(&root);
    let request = SampleRequest {
        count: 50,
        seed: 1,
        ..SampleRequest::default()
    };
    group.bench_function("sample_50_individuals", |b| {
        b.iter(|| black_box(gait::sample(black_box(model), &request).expect("sample")))
    });

    let client = router::Client::new();
    let send = |uri: &str, body: &serde_json::Value| client.post(uri, body);
    let id = client.analyze(&labelled_walks(&root));
    let body = serde_json::json!({"model_id": id, "count": 50, "seed": 1, "cycles": 4});
    let bytes = send("/v1/variations", &body).len();
    eprintln!("50 variations of 4 cycles: {bytes} bytes of JSON");
    group.bench_function("variations_50x4_cached_model_via_router", |b| {
        b.iter(|| black_box(send("/v1/variations", &body)))
    });
    let female = serde_json::json!({
        "model_id": id, "count": 50, "seed": 1, "cycles": 4,
        "features": [{"attribute": "gender", "toward": "female", "amount": 1.5, "spread": 0.5}],
    });
    group.bench_function("variations_50x4_toward_female_via_router", |b| {
        b.iter(|| black_box(send("/v1/variations", &female)))
    });
    group.finish();
}

criterion_group!(benches, variations);
criterion_main!(benches);
