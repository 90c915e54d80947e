//! Loop and connect at capture scale: a 36,000-frame clip (20 minutes at
//! 30 fps, 22 joints x 6 channels) and a typical 300-frame clip. All seam
//! methods are scored on every call, as `method: auto` does.
//!
//! `cargo bench --bench edit`

use criterion::{Criterion, criterion_group, criterion_main};
use motionsmith::domain::bvh::Bvh;
use motionsmith::domain::edit::{
    BlendOptions, ConnectOptions, LoopOptions, blend, connect, loop_clip,
};
use motionsmith::domain::synth::{SynthMotion, WalkerParams, walker};
use std::hint::black_box;
use std::time::Duration;

fn clip(frames: usize, motion: SynthMotion, seed: u64) -> Bvh {
    walker(&WalkerParams {
        frames,
        motion,
        period_frames: 33.3,
        heading_deg: 180.0,
        noise_deg: 0.3,
        seed,
        ..WalkerParams::default()
    })
    .expect("walker")
}

fn edit(c: &mut Criterion) {
    let mut group = c.benchmark_group("edit");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    for frames in [36_000, 300] {
        let walk = clip(frames, SynthMotion::Walk, 1);
        let run = clip(frames, SynthMotion::Run, 2);
        group.bench_function(format!("loop_{frames}_frames_auto_cycles_1"), |b| {
            b.iter(|| {
                black_box(loop_clip(black_box(&walk), &LoopOptions::default()).expect("loop"))
            })
        });
        group.bench_function(format!("connect_{frames}_plus_{frames}_frames_auto"), |b| {
            b.iter(|| {
                black_box(
                    connect(
                        black_box(&walk),
                        black_box(&run),
                        &ConnectOptions::default(),
                    )
                    .expect("connect"),
                )
            })
        });
        group.bench_function(format!("blend_{frames}_frames_two_clips"), |b| {
            b.iter(|| {
                black_box(
                    blend(&[(&walk, 1.0), (&run, 1.0)], &BlendOptions::default()).expect("blend"),
                )
            })
        });
    }
    let cycle = clip(33, SynthMotion::Walk, 3);
    group.bench_function("loop_33_frame_cycle_auto_cycles_3", |b| {
        let o = LoopOptions {
            cycles: 3,
            ..LoopOptions::default()
        };
        b.iter(|| black_box(loop_clip(black_box(&cycle), &o).expect("loop")))
    });
    group.finish();
}

criterion_group!(benches, edit);
criterion_main!(benches);
