//! Sampled individuals of the model of the 175 real walks
//! (`$MOTIONSMITH_DATA`; issue 16): 50 walkers pairwise distinct by more
//! than the closest two training walks, their component variances (drawn,
//! and scored back from the written, foot-locked walks) within 30% of the
//! model's on five seeds (and, without foot locking, within 10% on three),
//! each walk scoring back its report within a measured bound, every one on
//! the ground (slide at most 0.30 cm per contact frame, each toe slower
//! than 5 cm/s in every cycle, no toe more than 1 cm under the floor), the
//! same seed giving the same bytes, and sampling conditioned toward female
//! at 1.5 standard deviations with a spread of 0.5 scoring so through
//! score.
//!
//! Run with `--nocapture` to see the measured numbers.

#[allow(dead_code)]
mod common;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::gait::{self, GaitModel, Representation, SampleRequest};
use motionsmith::domain::interrupt::Never;
use motionsmith::ops::answer::{ClipFormat, OutputOptions};
use motionsmith::ops::gait::ScoreBody;
use motionsmith::ops::ground::GroundParams;
use motionsmith::ops::variations::{FeatureConditionIn, VariationsBody, VariationsResponse};
use nalgebra::{UnitQuaternion, Vector3};

use common::data::{data_dir, walks_model};
use common::ground::summary;

const SLIDE_CAP_CM: f64 = 0.30;
const PLANT_CM_S: f64 = 5.0;
const SINK_CM: f64 = 1.0;
/// Largest RMS over 50 foot-locked walkers, on any component, of the
/// written walk's score minus its report (standard deviations of the
/// component; measured up to 0.36, on component 16 of seed 6, over seeds
/// 1, 2, 3, 4, 6 and 7).
const REPORT_TO_SCORE_SD: f64 = 0.45;

fn body(count: usize, seed: u64, features: Vec<FeatureConditionIn>) -> VariationsBody {
    VariationsBody {
        model_id: None,
        model: None,
        count,
        seed: Some(seed),
        cycles: Some(4),
        features,
        speed: None,
        ground: GroundParams::default(),
        output: OutputOptions::default(),
    }
}

fn run(model: &GaitModel, body: &VariationsBody) -> VariationsResponse {
    let output = body.output.resolve(ClipFormat::Json);
    body.variations(model, &output, &Never).expect("variations")
}

fn parse(text: &str) -> Bvh {
    bvh::parse(text, &BvhLimits::default()).expect("the walk parses")
}

/// A clip's cycle vector in the model (scores and residual), cut as
/// scoring cuts it.
fn vector(model: &GaitModel, clip: &Bvh) -> Vec<f64> {
    let s = gait::score(model, clip, None, &Never).expect("score");
    let fit = model.pca.reconstruct(&s.scores).expect("reconstruct");
    fit.iter().zip(&s.residual).map(|(a, b)| a + b).collect()
}

/// Mean over the kept joints and the F frames of a cycle of the angle
/// (degrees) between two clips' joint rotations: the vectors hold each
/// rotation as a rotation vector (degrees) from the joint's mean rotation.
fn mean_joint_angle(model: &GaitModel, a: &[f64], b: &[f64]) -> f64 {
    let f = model.frames;
    let rotation = |x: &[f64], j: usize, t: usize| {
        let v = Vector3::from_fn(|axis, _| x[(j * 3 + axis) * f + t].to_radians());
        UnitQuaternion::from_scaled_axis(v)
    };
    let joints = model.joints.len();
    let mut sum = 0.0;
    for j in 0..joints {
        for t in 0..f {
            sum += rotation(a, j, t).angle_to(&rotation(b, j, t)).to_degrees();
        }
    }
    sum / (joints * f) as f64
}

fn pair_distances(model: &GaitModel, vectors: &[Vec<f64>]) -> Vec<f64> {
    let mut d = Vec::new();
    for i in 0..vectors.len() {
        for j in i + 1..vectors.len() {
            d.push(mean_joint_angle(model, &vectors[i], &vectors[j]));
        }
    }
    d
}

/// The scores of each written walk of an answer, cut and read as score
/// reads a clip.
fn written_scores(model: &GaitModel, answer: &VariationsResponse) -> Vec<Vec<f64>> {
    answer
        .variations
        .iter()
        .map(|v| {
            gait::score(model, &parse(&v.bvh), None, &Never)
                .expect("score")
                .scores
        })
        .collect()
}

/// Component `c` (from 0) of each walk's reported scores.
fn reported(answer: &VariationsResponse, c: usize) -> Vec<f64> {
    answer
        .variations
        .iter()
        .map(|v| v.report.scores[c])
        .collect()
}

fn variance(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
}

/// The walkers of an answer that fail a ground-contact measure.
fn ground_failures(answer: &VariationsResponse) -> Vec<String> {
    let mut failures = Vec::new();
    for v in &answer.variations {
        let Some(g) = v.report.ground.as_ref() else {
            failures.push(format!("walker {}: no ground report", v.report.index));
            continue;
        };
        if g.foot_lock.is_none() {
            failures.push(format!("walker {}: not foot-locked", v.report.index));
        }
        let Some(contacts) = g.contacts.as_ref() else {
            failures.push(format!("walker {}: no contacts", v.report.index));
            continue;
        };
        let m = &contacts.measures;
        if m.slide_per_contact_frame > SLIDE_CAP_CM
            || m.slowest_toe_speed_worst_cycle.is_nan()
            || m.slowest_toe_speed_worst_cycle >= PLANT_CM_S
            || m.deepest_toe_below_floor > SINK_CM
            || m.cycles < 4
        {
            failures.push(format!("walker {}: {m:?}", v.report.index));
        }
    }
    failures
}

/// Per component, the RMS over the walkers of written-and-scored minus
/// reported, in standard deviations of the component.
fn report_to_score(
    model: &GaitModel,
    answer: &VariationsResponse,
    scored: &[Vec<f64>],
) -> Vec<f64> {
    (0..model.pca.components.len())
        .map(|c| {
            let want = model.pca.explained_variance[c];
            let reported = reported(answer, c);
            let sum: f64 = reported
                .iter()
                .zip(scored)
                .map(|(r, w)| (w[c] - r).powi(2))
                .sum();
            (sum / (reported.len() as f64 * want)).sqrt()
        })
        .collect()
}

#[test]
fn fifty_walkers_are_distinct_spread_like_the_training_set_and_on_the_ground() {
    let Some(root) = data_dir() else { return };
    let (clips, model) = walks_model(&root);
    assert_eq!(model.options.representation, Representation::Rotvec);
    let started = std::time::Instant::now();
    let answer = run(model, &body(50, 7, Vec::new()));
    eprintln!(
        "50 walkers of 4 cycles in {:.0} ms (debug-optimised test build)",
        started.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(answer.variations.len(), 50);

    // Pairwise distinct: closer than the closest two training walks is
    // too close.
    let training: Vec<Vec<f64>> = clips.iter().map(|c| vector(model, &c.bvh)).collect();
    let training_pairs = pair_distances(model, &training);
    let threshold = training_pairs.iter().copied().fold(f64::INFINITY, f64::min);
    let walks: Vec<Bvh> = answer.variations.iter().map(|v| parse(&v.bvh)).collect();
    let vectors: Vec<Vec<f64>> = walks.iter().map(|w| vector(model, w)).collect();
    let pairs = pair_distances(model, &vectors);
    eprintln!(
        "mean joint-angle distance (degrees): training pairs {}, walker pairs {}",
        summary(training_pairs.clone(), 2),
        summary(pairs.clone(), 2)
    );
    let closest = pairs.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        closest > threshold,
        "two walkers are {closest:.3} degrees apart, the closest training walks {threshold:.3}"
    );

    // The spread of each component as drawn, and as the written walks
    // score back. The report gives each walk's drawn scores, on the model's
    // phase as score reads it (scoring aligns a cycle to the model at a
    // real phase, see `gait::vectorise::series_phase`); score then differs
    // from the report by the noise printed (RMS over the 50, in SD of the
    // component). Nearly all of it is foot locking's: the lock changes the
    // legs' rotations (component 10 by about -0.8 SD with a 0.1 s release),
    // the walk is drawn again to make up for it (`gait::variations`), and
    // what is left is how differently the lock treats the two draws.
    let k = model.pca.components.len();
    let drawn = gait::sample(
        model,
        &SampleRequest {
            count: 50,
            seed: 7,
            ..SampleRequest::default()
        },
    )
    .expect("sample");
    let scored = written_scores(model, &answer);
    let (mut worst_drawn, mut worst_written): (f64, f64) = (0.0, 0.0);
    for c in 0..k {
        let want = model.pca.explained_variance[c];
        let draws: Vec<f64> = drawn.iter().map(|i| i.scores[c]).collect();
        let reported = reported(&answer, c);
        let written: Vec<f64> = scored.iter().map(|s| s[c]).collect();
        let noise = (reported
            .iter()
            .zip(&written)
            .map(|(d, w)| (d - w) * (d - w))
            .sum::<f64>()
            / (50.0 * want))
            .sqrt();
        let (rd, rr, rw) = (
            variance(&draws) / want,
            variance(&reported) / want,
            variance(&written) / want,
        );
        eprintln!(
            "component {}: variance drawn {rd:.3}, reported {rr:.3}, written and scored {rw:.3} \
             of the model's; report to score noise {noise:.2} sd",
            c + 1
        );
        worst_drawn = worst_drawn.max((rd - 1.0).abs());
        worst_written = worst_written.max((rw - 1.0).abs());
        assert!(
            (rd - 1.0).abs() <= 0.30,
            "component {}: drawn {rd:.3}",
            c + 1
        );
        assert!(
            (rw - 1.0).abs() <= 0.30,
            "component {}: written {rw:.3}",
            c + 1
        );
    }
    eprintln!(
        "largest variance ratio error over the {k} components: drawn {worst_drawn:.3}, \
         written {worst_written:.3}"
    );

    // On the ground, every one of them.
    let (mut slides, mut plants, mut sinks) = (vec![], vec![], vec![]);
    for v in &answer.variations {
        let g = v.report.ground.as_ref().expect("a ground report");
        let m = &g.contacts.as_ref().expect("contacts").measures;
        slides.push(m.slide_per_contact_frame);
        plants.push(m.slowest_toe_speed_worst_cycle);
        sinks.push(m.deepest_toe_below_floor);
    }
    eprintln!(
        "slide cm/contact frame {}; worst-cycle slowest toe cm/s {}; deepest toe cm {}",
        summary(slides, 3),
        summary(plants, 2),
        summary(sinks, 2)
    );
    let failures = ground_failures(&answer);
    assert!(failures.is_empty(), "{}", failures.join("\n"));

    // Own cycle lengths and phases.
    let lengths: std::collections::BTreeSet<usize> = answer
        .variations
        .iter()
        .map(|v| v.report.cycle_frames)
        .collect();
    let phases: std::collections::BTreeSet<usize> = answer
        .variations
        .iter()
        .map(|v| v.report.phase_offset_frames)
        .collect();
    eprintln!(
        "cycle lengths (frames) {lengths:?}, {} distinct phase offsets",
        phases.len()
    );
    assert!(lengths.len() >= 5 && phases.len() >= 10);
}

#[test]
fn without_foot_locking_the_written_walks_score_back_their_drawn_spread() {
    let Some(root) = data_dir() else { return };
    let (_, model) = walks_model(&root);
    let k = model.pca.components.len();
    for seed in [1, 2, 7] {
        let mut unlocked = body(50, seed, Vec::new());
        unlocked.ground.foot_lock = Some(false);
        let answer = run(model, &unlocked);
        let scored = written_scores(model, &answer);
        let mut worst: f64 = 0.0;
        for c in 0..k {
            let want = model.pca.explained_variance[c];
            let reported = reported(&answer, c);
            let written: Vec<f64> = scored.iter().map(|s| s[c]).collect();
            // The draws are moment-matched: their variance is the model's.
            assert!(
                (variance(&reported) / want - 1.0).abs() < 1e-9,
                "component {}",
                c + 1
            );
            let r = variance(&written) / want;
            worst = worst.max((r - 1.0).abs());
            assert!(
                (r - 1.0).abs() <= 0.10,
                "seed {seed} component {}: {r:.3}",
                c + 1
            );
        }
        eprintln!("seed {seed}, no foot lock: largest written variance ratio error {worst:.3}");
    }
}

#[test]
fn foot_locked_walkers_score_back_their_drawn_spread_on_five_seeds() {
    let Some(root) = data_dir() else { return };
    let (_, model) = walks_model(&root);
    let k = model.pca.components.len();
    for seed in [1, 2, 3, 4, 6] {
        let started = std::time::Instant::now();
        let answer = run(model, &body(50, seed, Vec::new()));
        let made_ms = started.elapsed().as_secs_f64() * 1e3;
        let scored = written_scores(model, &answer);
        let noise = report_to_score(model, &answer, &scored);
        let mut worst: (usize, f64) = (0, 1.0);
        for c in 0..k {
            let want = model.pca.explained_variance[c];
            let reported = reported(&answer, c);
            // The report is the moment-matched draw, read on the model's
            // phase (within 1e-4 frames of the draw's own).
            let rr = variance(&reported) / want;
            assert!(
                (rr - 1.0).abs() < 1e-6,
                "seed {seed} component {}: reported {rr}",
                c + 1
            );
            let written: Vec<f64> = scored.iter().map(|s| s[c]).collect();
            let r = variance(&written) / want;
            if (r - 1.0).abs() > (worst.1 - 1.0).abs() {
                worst = (c + 1, r);
            }
            assert!(
                (r - 1.0).abs() <= 0.30,
                "seed {seed} component {}: written {r:.3}",
                c + 1
            );
            assert!(
                noise[c] <= REPORT_TO_SCORE_SD,
                "seed {seed} component {}: report to score {:.3} sd",
                c + 1,
                noise[c]
            );
        }
        let failures = ground_failures(&answer);
        assert!(failures.is_empty(), "seed {seed}: {}", failures.join("\n"));
        let (nc, nv) = noise
            .iter()
            .enumerate()
            .fold((0, 0.0), |a, (c, &v)| if v > a.1 { (c + 1, v) } else { a });
        eprintln!(
            "seed {seed}, foot-locked: written variance worst {:.3} of the model's on component \
             {}; report to score RMS worst {nv:.2} sd on component {nc}; 50 walkers in \
             {made_ms:.0} ms (test build)",
            worst.1, worst.0
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_other_walkers() {
    let Some(root) = data_dir() else { return };
    let (_, model) = walks_model(&root);
    let bytes = |seed| serde_json::to_vec(&run(model, &body(8, seed, Vec::new()))).expect("json");
    let first = bytes(11);
    assert_eq!(first, bytes(11));
    let a = run(model, &body(8, 11, Vec::new()));
    let b = run(model, &body(8, 12, Vec::new()));
    for (x, y) in a.variations.iter().zip(&b.variations) {
        assert_ne!(x.bvh, y.bvh, "walker {}", x.report.index);
        assert_ne!(x.report.scores, y.report.scores);
    }
}

#[test]
fn walkers_conditioned_toward_female_score_there_through_score() {
    let Some(root) = data_dir() else { return };
    let (_, model) = walks_model(&root);
    let female = FeatureConditionIn {
        attribute: "gender".into(),
        toward: "female".into(),
        amount: 1.5,
        spread: Some(0.5),
    };
    let answer = run(model, &body(50, 3, vec![female]));
    let limits = BvhLimits::default();
    let toward_female = |f: &motionsmith::ops::gait::FeatureValue| {
        if f.toward == "female" {
            f.value
        } else {
            -f.value
        }
    };
    let (mut drawn, mut written) = (Vec::new(), Vec::new());
    for v in &answer.variations {
        drawn.push(toward_female(&v.report.features["gender"]));
        let scored = ScoreBody {
            model_id: None,
            model: None,
            bvh: v.bvh.clone(),
            bvh_rest: None,
            cycle: None,
        }
        .score(model, &limits, &Never)
        .expect("score");
        written.push(toward_female(&scored.features["gender"]));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (md, sd_d) = (mean(&drawn), variance(&drawn).sqrt());
    let (mw, sd_w) = (mean(&written), variance(&written).sqrt());
    eprintln!(
        "gender toward female: drawn mean {md:.3} sd {sd_d:.3}; written and scored mean {mw:.3} sd {sd_w:.3}"
    );
    assert!((mw - 1.5).abs() <= 0.2, "mean {mw}");
    assert!((sd_w - 0.5).abs() <= 0.15, "sd {sd_w}");
}
