//! Sub-frame phase alignment on the 175 real walks (`$MOTIONSMITH_DATA`;
//! issue 16): a walk's scores hardly move when its cycle starts half an
//! input frame later. Run with `--nocapture` to see the measured numbers;
//! `measure` (ignored) also prints the re-scored variance of 50 walkers
//! over seeds 1..=`$PHASE_SEEDS` (default 9), with and without foot locking.

#[allow(dead_code)]
mod common;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::gait::{self, CycleMode, GaitModel};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::motion::{clip_from_columns, rotation_channels, unwrapped_columns};
use motionsmith::ops::answer::{ClipFormat, OutputOptions};
use motionsmith::ops::ground::GroundParams;
use motionsmith::ops::variations::VariationsBody;

use common::data::{data_dir, walks_model};

/// Largest RMS score move (standard deviations of a component) of a cut
/// cycle read half a frame later (measured up to 0.07, on component 14).
const CYCLE_MOVE_SD: f64 = 0.1;
/// Largest RMS score move of a clip read half a frame later and cut again
/// (measured up to 0.44 on component 16).
const CLIP_MOVE_SD: f64 = 0.5;

/// The clip sampled half a frame later: frame `i` of the result is halfway
/// between frames `i` and `i + 1` of `clip` (one frame fewer).
fn half_frame_later(clip: &Bvh) -> Bvh {
    let cols: Vec<Vec<f64>> = unwrapped_columns(clip)
        .iter()
        .map(|c| c.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect())
        .collect();
    clip_from_columns(&clip.slice_frames(0, clip.frames - 1), cols)
}

/// The cycle (one period, `cycle.frames` frames) read half a frame later:
/// frame `i` is halfway between frames `i` and `i + 1`, the last halfway
/// back to the first (angles the short way round).
fn half_frame_later_cycle(cycle: &Bvh) -> Bvh {
    let rotations = rotation_channels(cycle);
    let cols: Vec<Vec<f64>> = unwrapped_columns(cycle)
        .iter()
        .enumerate()
        .map(|(c, col)| {
            let n = col.len();
            (0..n)
                .map(|i| {
                    let (a, mut b) = (col[i], col[(i + 1) % n]);
                    if i + 1 == n && rotations.contains(&c) {
                        b = a + (b - a + 180.0).rem_euclid(360.0) - 180.0;
                    }
                    0.5 * (a + b)
                })
                .collect()
        })
        .collect();
    clip_from_columns(cycle, cols)
}

/// Per component, the RMS over the walks of the score change (standard
/// deviations of the component) between the two scores `pair` gives each.
fn rms_moves(
    model: &GaitModel,
    clips: &[Bvh],
    pair: impl Fn(&Bvh) -> (gait::ClipScore, gait::ClipScore),
) -> Vec<f64> {
    let k = model.pca.components.len();
    let mut sum = vec![0.0; k];
    for clip in clips {
        let (a, b) = pair(clip);
        for (c, total) in sum.iter_mut().enumerate() {
            let d = a.scores[c] - b.scores[c];
            *total += d * d / model.pca.explained_variance[c];
        }
    }
    sum.iter()
        .map(|s| (s / clips.len() as f64).sqrt())
        .collect()
}

/// Each walk's cut cycle, and it read half a frame later, the same length,
/// scored whole: the phase alignment's own noise.
fn half_frame_cycle_moves(model: &GaitModel, clips: &[Bvh]) -> Vec<f64> {
    rms_moves(model, clips, |clip| {
        let cycle = gait::cycle_of("walk", clip, model.options.cycle, &Never)
            .expect("cycle")
            .bvh;
        let whole = Some(CycleMode::Whole);
        let a = gait::score(model, &cycle, whole, &Never).expect("score");
        let b = gait::score(model, &half_frame_later_cycle(&cycle), whole, &Never).expect("score");
        (a, b)
    })
}

/// Each walk, and it half a frame later, cut and scored as score does.
fn half_frame_moves(model: &GaitModel, clips: &[Bvh]) -> Vec<f64> {
    rms_moves(model, clips, |clip| {
        let a = gait::score(model, clip, None, &Never).expect("score");
        let b = gait::score(model, &half_frame_later(clip), None, &Never).expect("score");
        (a, b)
    })
}

fn variance(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
}

/// Per component, over `count` walkers of `seed`: the variance of the
/// drawn (reported) scores and of the scores of their written walks, as
/// ratios of the model's, and the mean and the standard deviation
/// (standard deviations of the component) of written-and-scored minus
/// reported.
struct Spread {
    reported: Vec<f64>,
    written: Vec<f64>,
    noise: Vec<f64>,
    offset: Vec<f64>,
}

fn spread(model: &GaitModel, count: usize, seed: u64, foot_lock: bool) -> Spread {
    let mut ground = GroundParams::default();
    if !foot_lock {
        ground.foot_lock = Some(false);
    }
    let body = VariationsBody {
        model_id: None,
        model: None,
        count,
        seed: Some(seed),
        cycles: Some(4),
        features: Vec::new(),
        speed: None,
        ground,
        output: OutputOptions::default(),
    };
    let output = body.output.resolve(ClipFormat::Json);
    let answer = body.variations(model, &output, &Never).expect("variations");
    let scored: Vec<Vec<f64>> = answer
        .variations
        .iter()
        .map(|v| {
            let walk = bvh::parse(&v.bvh, &BvhLimits::default()).expect("parse");
            gait::score(model, &walk, None, &Never)
                .expect("score")
                .scores
        })
        .collect();
    let k = model.pca.components.len();
    let (mut reported, mut written, mut noise, mut offset) = (vec![], vec![], vec![], vec![]);
    for c in 0..k {
        let want = model.pca.explained_variance[c];
        let r: Vec<f64> = answer
            .variations
            .iter()
            .map(|v| v.report.scores[c])
            .collect();
        let w: Vec<f64> = scored.iter().map(|x| x[c]).collect();
        reported.push(variance(&r) / want);
        written.push(variance(&w) / want);
        let d: Vec<f64> = r.iter().zip(&w).map(|(a, b)| b - a).collect();
        offset.push(d.iter().sum::<f64>() / (count as f64 * want.sqrt()));
        noise.push((variance(&d) / want).sqrt());
    }
    Spread {
        reported,
        written,
        noise,
        offset,
    }
}

fn worst(v: &[f64]) -> (usize, f64) {
    v.iter()
        .enumerate()
        .map(|(i, x)| (i + 1, *x))
        .max_by(|a, b| (a.1 - 1.0).abs().total_cmp(&(b.1 - 1.0).abs()))
        .unwrap_or((0, 1.0))
}

fn show(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.2}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn a_walk_cut_half_a_frame_later_scores_alike() {
    let Some(root) = data_dir() else { return };
    let (clips, model) = walks_model(&root);
    let bvhs: Vec<Bvh> = clips.iter().map(|c| c.bvh.clone()).collect();
    // The cut cycle itself half a frame later: only the alignment differs.
    let cycle = half_frame_cycle_moves(model, &bvhs);
    eprintln!(
        "cut cycle read half a frame later, RMS move (sd) per component: {}",
        show(&cycle)
    );
    // The whole clip half a frame later, cut again: the cut can also find
    // another cycle length.
    let clip = half_frame_moves(model, &bvhs);
    eprintln!(
        "clip half a frame later, re-cut, RMS move (sd) per component: {}",
        show(&clip)
    );
    for (c, (a, b)) in cycle.iter().zip(&clip).enumerate() {
        assert!(*a <= CYCLE_MOVE_SD, "component {}: {a:.3}", c + 1);
        assert!(*b <= CLIP_MOVE_SD, "component {}: {b:.3}", c + 1);
    }
}

#[test]
#[ignore = "diagnostic: prints the numbers, about a second per seed in a test build"]
fn measure() {
    let Some(root) = data_dir() else { return };
    let (_, model) = walks_model(&root);
    // The cost of one sub-frame phase search on a vector of F samples.
    let f = model.frames;
    let rolled = gait::roll(&model.mean_vector, f, 0.37);
    let started = std::time::Instant::now();
    let mut found = 0.0;
    for _ in 0..1000 {
        found = gait::best_phase(&rolled, &model.mean_vector, f);
    }
    eprintln!(
        "phase search on {} samples: {:.1} us each (test build), found {found:.4} (want {:.4})",
        model.mean_vector.len(),
        started.elapsed().as_secs_f64() * 1e3,
        f as f64 - 0.37
    );
    let seeds: u64 = std::env::var("PHASE_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(9);
    for seed in 1..=seeds {
        let drawn = gait::sample(
            model,
            &gait::SampleRequest {
                count: 50,
                seed,
                ..gait::SampleRequest::default()
            },
        )
        .expect("sample");
        let f = model.frames as f64;
        let off: Vec<String> = drawn
            .iter()
            .enumerate()
            .filter_map(|(i, d)| {
                let x = model.pca.reconstruct(&d.scores).expect("reconstruct");
                let p = gait::best_phase(&x, &model.mean_vector, model.frames);
                (p.min(f - p) > 1e-4).then(|| format!("{i}: {p:.3}"))
            })
            .collect();
        eprintln!("seed {seed}: draws off the model's phase: {off:?}");
        for lock in [true, false] {
            let sp = spread(model, 50, seed, lock);
            let (wc, wv) = worst(&sp.written);
            eprintln!(
                "seed {seed} foot lock {lock}: written {} (worst {wv:.2} on {wc}); reported {}; \
                 written - reported: mean {}, sd {}",
                show(&sp.written),
                show(&sp.reported),
                show(&sp.offset),
                show(&sp.noise)
            );
        }
    }
}
