//! Retargeting one real walk of 300 frames (a Bandai Namco clip, cut to
//! 300 frames; the synthetic Bandai-like walker when `MOTIONSMITH_DATA` is
//! unset) onto the CMU-like and Mixamo-like skeletons, with and without
//! foot locking.
//!
//! `MOTIONSMITH_DATA=/path/to/data cargo bench --bench retarget`

use criterion::{Criterion, criterion_group, criterion_main};
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::humanoid;
use motionsmith::domain::retarget::{RestPose, RetargetOptions, retarget};
use motionsmith::domain::synth::{WalkerParams, mixamo_like, walker};
use std::hint::black_box;

const FRAMES: usize = 300;

fn source() -> Bvh {
    let real = std::env::var_os("MOTIONSMITH_DATA").and_then(|d| {
        let path =
            std::path::Path::new(&d).join("bandai-namco-2/walk/dataset-2_walk_active_001.bvh");
        let text = std::fs::read_to_string(path).ok()?;
        bvh::parse(&text, &BvhLimits::default()).ok()
    });
    match real {
        Some(clip) if clip.frames >= FRAMES => clip.slice_frames(0, FRAMES),
        _ => walker(&WalkerParams {
            frames: FRAMES,
            ..WalkerParams::default()
        })
        .expect("walker"),
    }
}

fn retargeting(c: &mut Criterion) {
    let clip = source();
    let map = humanoid::find(&clip);
    let cmu = walker(&WalkerParams {
        frames: 1,
        ..WalkerParams::cmu()
    })
    .expect("walker");
    let mut group = c.benchmark_group("retarget");
    for (name, target) in [("cmu", cmu), ("mixamo", mixamo_like())] {
        let target_map = humanoid::find(&target);
        for (lock, o) in [
            ("unlocked", RetargetOptions::default()),
            ("locked", RetargetOptions::locked(RestPose::FirstFrame)),
        ] {
            group.bench_function(format!("walk_{FRAMES}_frames_to_{name}_{lock}"), |b| {
                b.iter(|| {
                    black_box(
                        retarget(black_box(&clip), &map, &target, &target_map, &o)
                            .expect("retarget"),
                    )
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, retargeting);
criterion_main!(benches);
