//! The trained gait model: its options, the layout of its vectors, what it
//! remembers of each joint, the speed statistics, the consistency checks an
//! imported model must pass, and the content hash that names it.
//!
//! The serialised form is the exported model JSON: field names and order
//! are part of the format ([`MODEL_FORMAT`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::domain::bvh::{self, Bvh};
use crate::domain::cycle::CycleError;
use crate::domain::interrupt::Interrupted;
use crate::domain::pca::{Centering, PcaError, PcaModel};

use super::features::{AttributeFeature, FeatureError};

/// Version of the exported model layout.
pub const MODEL_FORMAT: u32 = 1;
/// Fewest frames per normalised cycle.
pub const MIN_FRAMES: usize = 4;
/// Most frames per normalised cycle.
pub const MAX_FRAMES: usize = 1000;
/// Default cap on the kept components.
pub const DEFAULT_COMPONENTS: usize = 16;

/// Whether each clip is cut to one cycle first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CycleMode {
    /// Extract one cycle by autocorrelation (domain::cycle).
    #[default]
    Auto,
    /// The clip already is one cycle.
    Whole,
}

/// What the rotation coordinates of a vector are (see [`super::vectorise`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Representation {
    Euler,
    #[default]
    Rotvec,
}

/// Training options; they enter the model id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrainingOptions {
    /// Frames per normalised cycle (default: the set's mean cycle length).
    pub frames: Option<usize>,
    pub centering: Centering,
    /// Components kept (default: min(rank, [`DEFAULT_COMPONENTS`])).
    pub components: Option<usize>,
    /// Joints to use, by name (default: see [`super::default_joints`]).
    pub joints: Option<Vec<String>>,
    pub cycle: CycleMode,
    pub representation: Representation,
}

/// One training clip with its labels (`attribute -> group`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingClip {
    pub name: String,
    pub bvh: Bvh,
    pub labels: BTreeMap<String, String>,
}

/// One variable block of the vector: a joint and one rotation coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    pub joint: String,
    /// `Xrotation`.. for Euler (the joint's listed order), `rx`.. for rotvec.
    pub axis: String,
}

/// What the model remembers of each kept joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointBasis {
    pub joint: String,
    /// Euler order of the joint's channels (e.g. `ZXY`).
    pub order: String,
    /// Euler: the reference triple (degrees) that picks the branch of every clip.
    pub reference_euler: [f64; 3],
    /// Rotvec: the mean rotation (w, x, y, z) the vectors are relative to.
    pub mean_rotation: [f64; 4],
}

/// Cycle durations of the training clips: the speed feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedStats {
    pub durations_s: Vec<f64>,
    pub mean_s: f64,
    pub sd_s: f64,
}

/// A trained gait model (serialisable: export and import).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitModel {
    pub format: u32,
    pub options: TrainingOptions,
    /// Frames per normalised cycle, F.
    pub frames: usize,
    pub joints: Vec<JointBasis>,
    pub variables: Vec<Variable>,
    pub pca: PcaModel,
    /// Mean of the training vectors (the mean walk, whatever the centring).
    pub mean_vector: Vec<f64>,
    pub features: Vec<AttributeFeature>,
    pub speed: SpeedStats,
    pub clip_names: Vec<String>,
    /// Each training clip's labels (`attribute -> group`, empty groups left
    /// out), in `clip_names` order. Models exported before this field
    /// existed import with it empty: their clips' groups are unknown.
    #[serde(default)]
    pub clip_labels: Vec<BTreeMap<String, String>>,
    /// BVH text of one cycle of the most average training clip: the
    /// skeleton and the non-feature channels used when no input is given.
    pub reference_bvh: String,
}

/// Why training or vectorising failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrainingError {
    #[error("at least {needed} clips are needed, found {found}")]
    TooFewClips { needed: usize, found: usize },
    #[error("clip `{clip}`: {source}")]
    Cycle { clip: String, source: CycleError },
    #[error("clip `{clip}` has no joint `{joint}` with three rotation channels")]
    MissingJoint { clip: String, joint: String },
    #[error("clip `{clip}`: joint `{joint}` has rotation order {found}, the model uses {expected}")]
    OrderMismatch {
        clip: String,
        joint: String,
        expected: String,
        found: String,
    },
    #[error("no joints to analyse")]
    NoJoints,
    #[error("clip `{clip}` has {frames} frame(s); at least 2 are needed")]
    TooShort { clip: String, frames: usize },
    #[error("frames must be in {min}..={max}, found {found}")]
    BadFrames {
        min: usize,
        max: usize,
        found: usize,
    },
    #[error("the model is malformed: {reason}")]
    BadModel { reason: String },
    #[error(transparent)]
    Pca(#[from] PcaError),
    #[error(transparent)]
    Feature(#[from] FeatureError),
    /// Stopped by the caller's interrupt (see [`crate::domain::interrupt`]).
    #[error(transparent)]
    Interrupted(#[from] Interrupted),
}

impl GaitModel {
    /// The reference cycle (skeleton and non-feature channels).
    pub fn reference(&self) -> Result<Bvh, TrainingError> {
        bvh::parse(&self.reference_bvh, &bvh::BvhLimits::default()).map_err(|e| {
            TrainingError::BadModel {
                reason: format!("reference clip: {e}"),
            }
        })
    }

    /// Labels `Joint.axis` of each variable block.
    pub fn variable_labels(&self) -> Vec<String> {
        self.variables
            .iter()
            .map(|v| format!("{}.{}", v.joint, v.axis))
            .collect()
    }

    /// Share of component `c` (0-based) carried by each joint-axis (sums to
    /// 1 over variables): the paper's fig. 4 per joint axis.
    pub fn joint_axis_importance(&self, c: usize) -> Option<Vec<f64>> {
        let imp = self.pca.importance(c)?;
        Some(imp.chunks(self.frames).map(|ch| ch.iter().sum()).collect())
    }

    /// Each training clip's group for `attribute` (in `clip_names` order,
    /// `None` for a clip without that label); `None` when the model does
    /// not store its clips' labels (exported before it did).
    pub fn clip_groups(&self, attribute: &str) -> Option<Vec<Option<String>>> {
        if self.clip_labels.len() != self.clip_names.len() || self.clip_names.is_empty() {
            return None;
        }
        Some(
            self.clip_labels
                .iter()
                .map(|labels| labels.get(attribute).cloned())
                .collect(),
        )
    }

    /// Checks the internal consistency of an imported model.
    pub fn validate(&self) -> Result<(), TrainingError> {
        let bad = |reason: &str| {
            Err(TrainingError::BadModel {
                reason: reason.to_string(),
            })
        };
        let p = self.variables.len() * self.frames;
        if self.format != MODEL_FORMAT {
            return bad("unknown format version");
        }
        if self.variables.len() != self.joints.len() * 3 || p == 0 {
            return bad("variables do not match joints");
        }
        if self.pca.mean.len() != p || self.mean_vector.len() != p {
            return bad("mean length does not match the variables");
        }
        let k = self.pca.components.len();
        if k == 0
            || self.pca.components.iter().any(|v| v.len() != p)
            || self.pca.explained_variance.len() != k
        {
            return bad("components do not match the variables");
        }
        for f in &self.features {
            if f.separation.len() != k
                || f.component >= k
                || f.axes
                    .iter()
                    .any(|a| a.direction.len() != k || !a.scale.is_finite() || a.scale <= 0.0)
            {
                return bad("feature axes do not match the components");
            }
        }
        if !self.clip_labels.is_empty() && self.clip_labels.len() != self.clip_names.len() {
            return bad("clip labels do not match the clips");
        }
        if !self.speed.mean_s.is_finite() || self.speed.mean_s <= 0.0 {
            return bad("speed statistics");
        }
        for j in &self.joints {
            let q = j.mean_rotation;
            let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !norm.is_finite() || norm < 1e-6 {
                return bad("a joint's mean rotation is not a rotation");
            }
        }
        if !(MIN_FRAMES..=MAX_FRAMES).contains(&self.frames) {
            return bad("frames out of range");
        }
        self.reference().map(|_| ())
    }
}

/// Content hash of training inputs and options (hex SHA-256): the model id.
pub fn model_id(clips: &[TrainingClip], options: &TrainingOptions) -> String {
    let mut h = Sha256::new();
    h.update(b"motionsmith-gait-model");
    h.update(MODEL_FORMAT.to_le_bytes());
    h.update(
        serde_json::to_string(options)
            .unwrap_or_default()
            .as_bytes(),
    );
    for clip in clips {
        h.update((clip.name.len() as u64).to_le_bytes());
        h.update(clip.name.as_bytes());
        for (k, v) in &clip.labels {
            h.update((k.len() as u64).to_le_bytes());
            h.update(k.as_bytes());
            h.update((v.len() as u64).to_le_bytes());
            h.update(v.as_bytes());
        }
        let b = &clip.bvh;
        h.update((b.joints.len() as u64).to_le_bytes());
        for j in &b.joints {
            h.update((j.name.len() as u64).to_le_bytes());
            h.update(j.name.as_bytes());
            h.update(j.parent.map_or(u64::MAX, |p| p as u64).to_le_bytes());
            for o in j.offset.iter().chain(j.end_site.iter().flatten()) {
                h.update(o.to_bits().to_le_bytes());
            }
            for c in &j.channels {
                h.update(c.name().as_bytes());
            }
        }
        h.update(b.frame_time.to_bits().to_le_bytes());
        h.update((b.frames as u64).to_le_bytes());
        for v in &b.values {
            h.update(v.to_bits().to_le_bytes());
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}
