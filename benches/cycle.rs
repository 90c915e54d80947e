//! Cycle extraction on the synthetic walker at capture scale: 1k, 4k, 16k
//! and 36k frames (36k is 20 minutes at 30 fps), 22 joints x 6 channels,
//! a 100-frame standing lead-in, 0.5 degrees of noise. With the default
//! options (end trimming on: three searches) and with the paper's literal
//! window to the clip's end (one search).
//!
//! `cargo bench --bench cycle`

use criterion::{Criterion, criterion_group, criterion_main};
use motionsmith::domain::bvh::Bvh;
use motionsmith::domain::cycle::{CycleOptions, find_cycle};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::synth::{WalkerParams, walker};
use std::hint::black_box;
use std::time::Duration;

fn clip(frames: usize) -> Bvh {
    walker(&WalkerParams {
        frames,
        lead_in_frames: 100,
        period_frames: 33.3,
        heading_deg: 180.0,
        noise_deg: 0.5,
        seed: 7,
        ..WalkerParams::default()
    })
    .expect("walker")
}

fn cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("cycle");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(8));
    let literal = CycleOptions {
        trim_end: false,
        ..CycleOptions::default()
    };
    for frames in [1_000, 4_000, 16_000, 36_000] {
        let walk = clip(frames);
        let check = find_cycle(&walk, &CycleOptions::default(), &Never).expect("periodic");
        assert!(
            (check.period_frames as f64 - 33.3).abs() <= 1.0,
            "{check:?}"
        );
        group.bench_function(format!("find_cycle_{frames}_frames_default"), |b| {
            b.iter(|| {
                black_box(
                    find_cycle(black_box(&walk), &CycleOptions::default(), &Never)
                        .expect("periodic"),
                )
            })
        });
        group.bench_function(format!("find_cycle_{frames}_frames_no_trim"), |b| {
            b.iter(|| black_box(find_cycle(black_box(&walk), &literal, &Never).expect("periodic")))
        });
    }
    group.finish();
}

criterion_group!(benches, cycle);
criterion_main!(benches);
