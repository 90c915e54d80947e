//! Gait features (paper section 3, SPEC section 5): a model trained on
//! labelled walks, which scores a clip and emphasises its features.
//!
//! One file per concept, in pipeline order:
//! - [`cut`]: a clip cut to one cycle, as training, scoring and emphasis
//!   all cut it;
//! - [`vectorise`]: a cycle as a vector of the model's layout (kept joints'
//!   rotation coordinates time-normalised to F frames, on the model's
//!   phase) and back to Euler triples;
//! - [`model`]: the [`GaitModel`] with its options, accessors, validation
//!   and content hash ([`model_id`]);
//! - [`train`](mod@train): clips -> cycles -> joint bases -> vectors -> PCA ->
//!   attribute features -> model, each stage a function;
//! - [`labels`]: the labels table and one label column per attribute;
//! - [`features`]: naming components after attributes and fitting their
//!   axes;
//! - [`legs_root`]: the root motion of an emphasised cycle from its legs;
//! - [`score`](mod@score) and [`emphasize`](mod@emphasize): a clip in the
//!   model's space, and a clip with its features moved. They need the model
//!   and vectorisation only, never training;
//! - [`sample`](mod@sample) and [`variations`]: individuals drawn from the
//!   model's distribution and each one's walk, without an input clip.
//!
//! The generic PCA lives in [`crate::domain::pca`].
//!
//! ```
//! use std::collections::BTreeMap;
//! use motionsmith::domain::gait::{self, FeatureParams, TrainingClip, TrainingOptions};
//! use motionsmith::domain::interrupt::Never;
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let clips: Vec<TrainingClip> = (0..4)
//!     .map(|i| TrainingClip {
//!         name: format!("walk-{i}.bvh"),
//!         bvh: walker(&WalkerParams { seed: i, noise_deg: 0.5, ..Default::default() }).unwrap(),
//!         labels: BTreeMap::new(),
//!     })
//!     .collect();
//! let options = TrainingOptions::default();
//! let model = gait::train(&clips, &options, &FeatureParams::default(), &Never).unwrap();
//! let scored = gait::score(&model, &clips[0].bvh, None, &Never).unwrap();
//! assert_eq!(scored.scores.len(), model.pca.components.len());
//! assert_eq!(gait::model_id(&clips, &options).len(), 64);
//! ```

pub mod cut;
pub mod emphasize;
pub mod features;
pub mod labels;
pub mod legs_root;
pub mod model;
pub mod sample;
pub mod score;
pub mod train;
pub mod variations;
pub mod vectorise;

pub use cut::{CycleClip, cycle_of, training_cycle_options};
pub use emphasize::{
    ComponentShift, Emphasis, EmphasisMode, EmphasisRequest, FeatureShift, MAX_AMOUNT, MAX_CYCLES,
    MAX_OUTPUT_FRAMES, RootFromLegs, SPEED_RANGE, emphasize, shifted_scores,
};
pub use features::{
    AttributeFeature, FeatureError, FeatureParams, GroupAxis, LabelColumn, SHRINKAGE_GRID,
    Separation,
};
pub use labels::{LabelsError, label_columns, labels_for, parse_labels_csv};
pub use model::{
    CycleMode, DEFAULT_COMPONENTS, GaitModel, JointBasis, MAX_FRAMES, MIN_FRAMES, MODEL_FORMAT,
    Representation, SpeedStats, TrainingClip, TrainingError, TrainingOptions, Variable, model_id,
};
pub use sample::{
    FeatureCondition, Individual, MAX_COUNT, Pace, SampleRequest, SpeedCondition, normal_quantile,
    sample,
};
pub use score::{ClipScore, EmphasisError, FeatureScore, feature_scores, score};
pub use train::{default_joints, train};
pub use variations::{MAX_WALK_CYCLES, PROBE_CYCLES, WALK_RELEASE_S, Walk, WalkBase, WalkLock};
pub use vectorise::{best_phase, roll};

#[cfg(test)]
pub(crate) mod tests;
