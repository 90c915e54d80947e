//! Analyze requests of synthetic walkers ([`synth::labelled_walkers`]).

use motionsmith::domain::bvh;
use motionsmith::domain::synth::{self, LabelledWalkers, PlantedAttribute};
use serde_json::{Value, json};

/// `count` walkers of `spec` as BVH text with their labels.
pub fn walker_texts(count: usize, spec: &LabelledWalkers) -> Vec<(String, Value)> {
    synth::labelled_walkers(count, spec)
        .expect("valid walker set")
        .into_iter()
        .map(|w| (bvh::write(&w.clip), json!(w.labels)))
        .collect()
}

/// The body of an analyze request of `walkers` (from [`walker_texts`])
/// named `w{i}.bvh`, with their labels when they have any.
pub fn analyze_body(walkers: &[(String, Value)]) -> Value {
    let motions: Vec<Value> = walkers
        .iter()
        .enumerate()
        .map(|(i, (bvh, labels))| {
            let mut motion = json!({ "name": format!("w{i}.bvh"), "bvh": bvh });
            if labels.as_object().is_some_and(|l| !l.is_empty()) {
                motion["labels"] = labels.clone();
            }
            motion
        })
        .collect();
    json!({ "motions": motions })
}

/// Walkers that differ only in period (30 to 36 frames) and frame noise
/// seed, with no labels: analyze input whose size, not content, matters.
pub fn unlabelled(frames: usize, seed: u64) -> LabelledWalkers {
    LabelledWalkers {
        base: synth::WalkerParams {
            frames,
            period_frames: 30.0,
            seed,
            ..Default::default()
        },
        attributes: Vec::new(),
        variation: synth::WalkerVariation {
            seed,
            period_spread_frames: 6.0,
            ..Default::default()
        },
    }
}

/// `count` walkers of the default set labelled with gender only (female on
/// even i, arms out), 100 frames each, as BVH text with their labels.
pub fn gender_walkers(count: usize) -> Vec<(String, Value)> {
    let mut spec = LabelledWalkers {
        attributes: vec![PlantedAttribute::gender(8.0)],
        ..LabelledWalkers::default()
    };
    spec.base.frames = 100;
    walker_texts(count, &spec)
}

/// An emphasize body moving `bvh` toward female (2.5 SD, 2 cycles), naming
/// the model by `model.0` (`model_id` or `model`) = `model.1`.
pub fn emphasize_female(bvh: &str, model: (&str, Value)) -> Value {
    let mut body = json!({
        "bvh": bvh,
        "features": [{"attribute": "gender", "toward": "female", "amount": 2.5}],
        "cycles": 2,
    });
    body[model.0] = model.1;
    body
}
