//! Mirror and phase-aligned blend (issue 16): a real walk mirrored, and
//! two real walk cycles blended with phase alignment (`align: auto`) and
//! without (`off`), two whole walks with time warping (`dtw`) and without.
//! Real clips from `$MOTIONSMITH_DATA`; synthetic walks without it.
//!
//! `MOTIONSMITH_DATA=../shared/data cargo bench --bench mirror`

use criterion::{Criterion, criterion_group, criterion_main};
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::cycle::{CycleOptions, extract_cycle};
use motionsmith::domain::edit::{BlendAlign, BlendOptions, blend};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::mirror::{MirrorOptions, mirror};
use motionsmith::domain::synth::{WalkerParams, walker};
use std::hint::black_box;
use std::path::PathBuf;

/// Two walks of different styles: real when the data is there.
fn walks() -> (Bvh, Bvh, &'static str) {
    let real = std::env::var_os("MOTIONSMITH_DATA").map(|d| {
        let dir = PathBuf::from(d).join("bandai-namco-2/walk");
        let read = |name: &str| {
            let text = std::fs::read_to_string(dir.join(name)).expect("walk");
            bvh::parse(&text, &BvhLimits::default()).expect("parses")
        };
        (
            read("dataset-2_walk_active_001.bvh"),
            read("dataset-2_walk_elderly_001.bvh"),
        )
    });
    match real {
        Some((a, b)) => (a, b, "real"),
        None => {
            let w = |phase: f64, period_frames: f64| {
                walker(&WalkerParams {
                    frames: 300,
                    phase,
                    period_frames,
                    noise_deg: 0.3,
                    ..WalkerParams::default()
                })
                .expect("walker")
            };
            (w(0.0, 32.0), w(0.5, 35.0), "synthetic")
        }
    }
}

fn bench(c: &mut Criterion) {
    let (a, b, kind) = walks();
    let cycle = |clip: &Bvh| {
        extract_cycle(clip, &CycleOptions::default(), &Never)
            .expect("cycle")
            .0
    };
    let (ca, cb) = (cycle(&a), cycle(&b));
    let mut group = c.benchmark_group("mirror");
    group.sample_size(20);
    group.bench_function(format!("mirror_{kind}_walk_{}_frames", a.frames), |bench| {
        bench.iter(|| black_box(mirror(black_box(&a), &MirrorOptions::default()).expect("mirror")))
    });
    let with = |align: BlendAlign| BlendOptions {
        align,
        ..BlendOptions::default()
    };
    for (name, align) in [("phase", BlendAlign::Auto), ("off", BlendAlign::Off)] {
        let o = with(align);
        group.bench_function(format!("blend_two_{kind}_cycles_align_{name}"), |bench| {
            bench.iter(|| black_box(blend(&[(&ca, 1.0), (&cb, 1.0)], &o).expect("blend")))
        });
    }
    for (name, align) in [
        ("steps", BlendAlign::Steps),
        ("dtw", BlendAlign::Dtw),
        ("off", BlendAlign::Off),
    ] {
        let o = with(align);
        group.bench_function(
            format!(
                "blend_two_{kind}_walks_{}_{}_frames_align_{name}",
                a.frames, b.frames
            ),
            |bench| bench.iter(|| black_box(blend(&[(&a, 1.0), (&b, 1.0)], &o).expect("blend"))),
        );
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
