//! Output throughput of the clip writers on the 175 real walks (when
//! `MOTIONSMITH_DATA` is set; else a synthetic set of 175 walkers): BVH
//! lossless, BVH portable, GLB and glTF JSON, each in MB/s of its own
//! output (what a client downloads).
//!
//! `MOTIONSMITH_DATA=../shared/data cargo bench --bench gltf`

#[allow(dead_code)]
#[path = "../tests/common/data.rs"]
mod data;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::gltf::{self, GltfOptions};
use motionsmith::domain::synth::{self, WalkerParams};
use std::hint::black_box;

use data::{clips_in, data_dir};

fn walks() -> (String, Vec<Bvh>) {
    if let Some(root) = data_dir() {
        let clips = clips_in(&root.join("walk"))
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p).expect("readable walk");
                bvh::parse(&text, &BvhLimits::default()).expect("parses")
            })
            .collect();
        return ("175 real walks".into(), clips);
    }
    let clips = (0..175)
        .map(|k| {
            synth::walker(&WalkerParams {
                frames: 270,
                seed: k,
                noise_deg: 0.3,
                ..Default::default()
            })
            .expect("walker")
        })
        .collect();
    ("175 synthetic walks".into(), clips)
}

fn bench_output(c: &mut Criterion) {
    let (name, clips) = walks();
    let options = GltfOptions::default();
    type Writer = Box<dyn Fn(&Bvh) -> Vec<u8>>;
    let writers: Vec<(&str, Writer)> = vec![
        (
            "bvh-lossless",
            Box::new(|c: &Bvh| bvh::write(c).into_bytes()),
        ),
        (
            "bvh-portable",
            Box::new(|c: &Bvh| bvh::write(&bvh::portable(c)).into_bytes()),
        ),
        (
            "glb",
            Box::new(move |c: &Bvh| gltf::write_glb(c, &options, None).expect("GLB")),
        ),
        (
            "gltf-json",
            Box::new(move |c: &Bvh| gltf::write_gltf(c, &options, None).expect("glTF")),
        ),
    ];
    let mut group = c.benchmark_group(format!("output/{name}"));
    group.sample_size(10);
    for (writer, write) in &writers {
        // Throughput in bytes of this writer's own output.
        let bytes: usize = clips.iter().map(|c| write(c).len()).sum();
        eprintln!("{writer}: {bytes} bytes for {name}");
        group.throughput(Throughput::Bytes(bytes as u64));
        group.bench_function(*writer, |b| {
            b.iter(|| {
                for clip in &clips {
                    black_box(write(black_box(clip)));
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_output);
criterion_main!(benches);
