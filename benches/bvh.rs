//! Parse and write throughput of `domain::bvh` against the `bvh_anim` crate
//! on the same in-memory files: the 175 real walks (when `MOTIONSMITH_DATA`
//! is set) and a 50 MB synthetic capture-like clip, and the number readers
//! alone on the walks' motion values.
//!
//! `cargo bench --bench bvh`

#[allow(dead_code)]
#[path = "../tests/common/data.rs"]
mod data;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::rng::SplitMix64;
use std::hint::black_box;

use data::{clips_in, data_dir};

fn real_walks() -> Vec<String> {
    let Some(root) = data_dir() else {
        return Vec::new();
    };
    clips_in(&root.join("walk"))
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("readable walk"))
        .collect()
}

/// A capture-like clip of about `bytes` bytes: the 22-joint, 6-channel
/// layout of the real walks, smooth values written with 6 decimals as the
/// real files are.
fn synthetic_text(bytes: usize) -> String {
    let mut rng = SplitMix64::new(5);
    let joints = 22;
    let mut text = String::from("HIERARCHY\nROOT joint_Root\n{\n\tOFFSET 0 0 0\n");
    text.push_str("\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n");
    for j in 1..joints {
        text.push_str(&format!("\tJOINT j{j}\n\t{{\n\t\tOFFSET 1.5 2.25 -3.125\n"));
        text.push_str(
            "\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
        );
        text.push_str("\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n\t}\n");
    }
    text.push_str("}\nMOTION\n");
    let phases: Vec<f64> = (0..joints * 6)
        .map(|_| rng.uniform(0.0, std::f64::consts::TAU))
        .collect();
    let amps: Vec<f64> = (0..joints * 6).map(|_| rng.uniform(0.5, 170.0)).collect();
    let mut body = String::new();
    let mut frames = 0;
    while body.len() < bytes {
        let t = frames as f64 / 30.0;
        let row: Vec<String> = (0..joints * 6)
            .map(|c| format!("{:.6}", amps[c] * (t * 6.0 + phases[c]).sin()))
            .collect();
        body.push_str(&row.join(" "));
        body.push('\n');
        frames += 1;
    }
    text.push_str(&format!("Frames: {frames}\nFrame Time: 0.0333333\n"));
    text.push_str(&body);
    text
}

fn bench_parse(c: &mut Criterion, name: &str, files: &[String]) {
    let bytes: usize = files.iter().map(String::len).sum();
    let limits = BvhLimits::default();
    let mut group = c.benchmark_group(format!("parse/{name}"));
    group.throughput(Throughput::Bytes(bytes as u64));
    group.sample_size(10);
    group.bench_function("motionsmith", |b| {
        b.iter(|| {
            for f in files {
                black_box(bvh::parse(black_box(f), &limits).expect("parses"));
            }
        })
    });
    group.bench_function("bvh_anim", |b| {
        b.iter(|| {
            for f in files {
                black_box(bvh_anim::from_bytes(black_box(f.as_bytes())).expect("parses"));
            }
        })
    });
    group.finish();
}

fn bench_write(c: &mut Criterion, name: &str, files: &[String]) {
    let bytes: usize = files.iter().map(String::len).sum();
    let ours: Vec<Bvh> = files
        .iter()
        .map(|f| bvh::parse(f, &BvhLimits::default()).expect("parses"))
        .collect();
    let theirs: Vec<bvh_anim::Bvh> = files
        .iter()
        .map(|f| bvh_anim::from_bytes(f.as_bytes()).expect("parses"))
        .collect();
    let six_decimals = bvh_anim::write::WriteOptions::new()
        .with_motion_values_significant_figures(6)
        .with_offset_significant_figures(6);
    let default_options = bvh_anim::write::WriteOptions::new();
    let mut group = c.benchmark_group(format!("write/{name}"));
    // Throughput over the input file size, so all writers are compared on one scale.
    group.throughput(Throughput::Bytes(bytes as u64));
    group.sample_size(10);
    group.bench_function("motionsmith-lossless", |b| {
        b.iter(|| {
            for clip in &ours {
                black_box(bvh::write(black_box(clip)));
            }
        })
    });
    group.bench_function("bvh_anim-6-decimals", |b| {
        b.iter(|| {
            for clip in &theirs {
                black_box(six_decimals.write_to_string(black_box(clip)));
            }
        })
    });
    group.bench_function("bvh_anim-default-2-decimals", |b| {
        b.iter(|| {
            for clip in &theirs {
                black_box(default_options.write_to_string(black_box(clip)));
            }
        })
    });
    group.finish();
}

/// The number readers alone over the motion values of the files, as
/// whitespace-separated tokens: the exact fixed-point fast path (falling
/// back to fast-float2 as the parser does), fast-float2 and `str::parse`.
fn bench_numbers(c: &mut Criterion, name: &str, files: &[String]) {
    let motion: Vec<&str> = files
        .iter()
        .map(|f| f.find("Frame Time:").map_or("", |i| &f[i..]))
        .map(|m| m.split_once('\n').map_or("", |(_, rows)| rows))
        .collect();
    let bytes: usize = motion.iter().map(|m| m.len()).sum();
    let tokens: Vec<&str> = motion
        .iter()
        .flat_map(|m| m.split_ascii_whitespace())
        .collect();
    let mut group = c.benchmark_group(format!("numbers/{name}"));
    group.throughput(Throughput::Bytes(bytes as u64));
    group.sample_size(10);
    group.bench_function("fixed-point-fast-path", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for t in &tokens {
                sum += match bvh::number::fixed_point(t.as_bytes()) {
                    Some((v, _)) => v,
                    None => fast_float2::parse::<f64, _>(t).unwrap_or(0.0),
                };
            }
            black_box(sum)
        })
    });
    group.bench_function("fast-float2", |b| {
        b.iter(|| {
            let sum: f64 = tokens
                .iter()
                .map(|t| fast_float2::parse::<f64, _>(t).unwrap_or(0.0))
                .sum();
            black_box(sum)
        })
    });
    group.bench_function("str-parse", |b| {
        b.iter(|| {
            let sum: f64 = tokens.iter().map(|t| t.parse::<f64>().unwrap_or(0.0)).sum();
            black_box(sum)
        })
    });
    group.finish();
}

fn codec(c: &mut Criterion) {
    let walks = real_walks();
    if !walks.is_empty() {
        bench_numbers(c, "real-walks", &walks);
        bench_parse(c, "real-walks", &walks);
        bench_write(c, "real-walks", &walks);
    }
    let synthetic = vec![synthetic_text(50 * 1024 * 1024)];
    bench_parse(c, "synthetic-50MB", &synthetic);
    bench_write(c, "synthetic-50MB", &synthetic);
}

criterion_group!(benches, codec);
criterion_main!(benches);
