//! The gait-feature training pipeline (paper section 3, SPEC section 5):
//! clips -> one cycle each -> branch-aligned rotation channels of the kept
//! joints -> time-normalised to F frames -> flattened vectors -> PCA ->
//! attribute features. The cycle duration is kept apart as the speed feature.
//!
//! A vector holds, for each kept joint and each of its three rotation
//! coordinates, F samples over one cycle: `index = variable * F + frame`.
//! With `Representation::Euler` the coordinates are the joint's Euler angles
//! (degrees, in its own channel order), brought onto one 360-degree branch
//! and one of the two twin triples across clips. With
//! `Representation::Rotvec` they are the rotation vector (degrees) of the
//! joint's rotation relative to its mean rotation over the training set,
//! which has no branches and no gimbal artefacts.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::domain::bvh::{self, Bvh};
use crate::domain::cycle::{self, CycleError, CycleOptions};
use crate::domain::features::{self, AttributeFeature, FeatureError, FeatureParams, LabelColumn};
use crate::domain::interrupt::{Interrupt, Interrupted, Never, check};
use crate::domain::motion::rotation::{
    EulerOrder, euler_to_quat, joint_rotation_order, nearest_equivalent, quat_to_euler,
};
use crate::domain::motion::{motion_root, unwrap_degrees};
use crate::domain::pca::{Centering, PcaError, PcaModel, PcaParams};

/// Version of the exported model layout.
pub const MODEL_FORMAT: u32 = 1;
/// Bounds on the time normalisation, frames.
pub const MIN_FRAMES: usize = 4;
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

/// What the rotation coordinates of a vector are (see the module docs).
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
    /// Joints to use, by name (default: see [`default_joints`]).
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
    /// Stopped by the caller's [`Interrupt`] (see [`train_with`]).
    #[error(transparent)]
    Interrupted(#[from] Interrupted),
}

/// Joints used by default: every joint with three rotation channels except
/// the skeleton root, the joint carrying the body's translation and heading
/// (as the paper excluded the root), and toes and fingers.
pub fn default_joints(bvh: &Bvh) -> Vec<String> {
    let moving = motion_root(bvh);
    const EXTREMITIES: [&str; 7] = ["toe", "finger", "thumb", "index", "middle", "ring", "pinky"];
    bvh.joints
        .iter()
        .enumerate()
        .filter(|(i, j)| {
            let lower = j.name.to_lowercase();
            *i != 0
                && *i != moving
                && joint_rotation_order(j).is_some()
                && !EXTREMITIES.iter().any(|e| lower.contains(e))
        })
        .map(|(_, j)| j.name.clone())
        .collect()
}

/// A clip reduced to one cycle (all channels, rotation channels unwrapped
/// along time) with the cycle's duration.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleClip {
    /// The cycle, values as in the file.
    pub bvh: Bvh,
    pub duration_s: f64,
}

/// How training (and emphasis and scoring, which must cut their input the
/// same way) extracts a cycle: the defaults with the paper's window, which
/// correlates up to the clip's last frame (`trim_end: false`). Gait clips
/// walk to their end; trimming is for motions that stop early, costs 2.4
/// times as much per clip, and by scoring shorter stretches it moves the
/// cut of 8 in 10 real walks for no better closure.
pub fn training_cycle_options() -> CycleOptions {
    CycleOptions {
        trim_end: false,
        ..CycleOptions::default()
    }
}

/// Cuts one cycle out of a clip (or takes it whole).
pub fn cycle_of(name: &str, bvh: &Bvh, mode: CycleMode) -> Result<CycleClip, TrainingError> {
    cycle_of_with(name, bvh, mode, &Never)
}

/// [`cycle_of`] whose cycle search stops with
/// [`TrainingError::Interrupted`] when `interrupt` says so.
pub fn cycle_of_with(
    name: &str,
    bvh: &Bvh,
    mode: CycleMode,
    interrupt: &dyn Interrupt,
) -> Result<CycleClip, TrainingError> {
    let cut = match mode {
        CycleMode::Whole => bvh.clone(),
        CycleMode::Auto => {
            cycle::extract_cycle_with(bvh, &training_cycle_options(), interrupt)
                .map_err(|source| match source {
                    CycleError::Interrupted => TrainingError::Interrupted(Interrupted),
                    source => TrainingError::Cycle {
                        clip: name.to_string(),
                        source,
                    },
                })?
                .0
        }
    };
    if cut.frames < 2 {
        return Err(TrainingError::TooShort {
            clip: name.to_string(),
            frames: cut.frames,
        });
    }
    Ok(CycleClip {
        duration_s: cut.frames as f64 * cut.frame_time,
        bvh: cut,
    })
}

/// Samples a cycle of `col.len()` frames at `frames` evenly spaced phases,
/// linearly, treating frame `len` as `col[0] + drift`.
pub fn resample_cycle_column(col: &[f64], frames: usize, drift: f64) -> Vec<f64> {
    let t_len = col.len();
    (0..frames)
        .map(|i| {
            let t = i as f64 * t_len as f64 / frames as f64;
            let i0 = (t.floor() as usize).min(t_len - 1);
            let w = t - i0 as f64;
            let next = if i0 + 1 < t_len {
                col[i0 + 1]
            } else {
                col[0] + drift
            };
            col[i0] * (1.0 - w) + next * w
        })
        .collect()
}

/// Per frame, a joint's Euler triple continuous along time and on the branch
/// nearest to `reference` at the first frame.
fn aligned_triples(
    bvh: &Bvh,
    joint: usize,
    slots: [usize; 3],
    reference: [f64; 3],
) -> Vec<[f64; 3]> {
    let first = bvh.channel_offsets()[joint];
    let mut prev = reference;
    (0..bvh.frames)
        .map(|f| {
            let row = bvh.frame(f);
            let raw = slots.map(|s| row[first + s]);
            prev = nearest_equivalent(raw, prev);
            prev
        })
        .collect()
}

fn quat_of(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn quat_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Rotation vector (degrees) of `q` relative to `mean`.
fn relative_rotvec(mean: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) -> [f64; 3] {
    let v = (mean.inverse() * q).scaled_axis();
    [v.x.to_degrees(), v.y.to_degrees(), v.z.to_degrees()]
}

/// The rotation `mean * exp(v)` for a rotation vector in degrees.
pub(crate) fn from_relative_rotvec(mean: &UnitQuaternion<f64>, v: [f64; 3]) -> UnitQuaternion<f64> {
    let axis = Vector3::new(v[0].to_radians(), v[1].to_radians(), v[2].to_radians());
    mean * UnitQuaternion::from_scaled_axis(axis)
}

/// Finds a kept joint in a clip and checks its rotation order.
fn locate(
    bvh: &Bvh,
    clip: &str,
    basis: &JointBasis,
    representation: Representation,
) -> Result<(usize, EulerOrder, [usize; 3]), TrainingError> {
    let missing = || TrainingError::MissingJoint {
        clip: clip.to_string(),
        joint: basis.joint.clone(),
    };
    let j = bvh.joint_index(&basis.joint).ok_or_else(missing)?;
    let (order, slots) = joint_rotation_order(&bvh.joints[j]).ok_or_else(missing)?;
    if representation == Representation::Euler && order.name() != basis.order {
        return Err(TrainingError::OrderMismatch {
            clip: clip.to_string(),
            joint: basis.joint.clone(),
            expected: basis.order.clone(),
            found: order.name().to_string(),
        });
    }
    Ok((j, order, slots))
}

/// The per-frame coordinates (one row of 3 per kept joint) of a cycle.
pub(crate) fn coordinates(
    bvh: &Bvh,
    clip: &str,
    joints: &[JointBasis],
    representation: Representation,
) -> Result<Vec<Vec<[f64; 3]>>, TrainingError> {
    joints
        .iter()
        .map(|basis| {
            let (j, order, slots) = locate(bvh, clip, basis, representation)?;
            Ok(match representation {
                Representation::Euler => aligned_triples(bvh, j, slots, basis.reference_euler),
                Representation::Rotvec => {
                    let mean = quat_of(basis.mean_rotation);
                    let first = bvh.channel_offsets()[j];
                    (0..bvh.frames)
                        .map(|f| {
                            let row = bvh.frame(f);
                            let q = euler_to_quat(order, slots.map(|s| row[first + s]));
                            relative_rotvec(&mean, &q)
                        })
                        .collect()
                }
            })
        })
        .collect()
}

/// Flattens per-joint coordinates of a cycle into the model's vector layout,
/// time-normalised to `frames`.
pub(crate) fn flatten(coords: &[Vec<[f64; 3]>], frames: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(coords.len() * 3 * frames);
    for joint in coords {
        for axis in 0..3 {
            let mut col: Vec<f64> = joint.iter().map(|t| t[axis]).collect();
            // Rotation vectors can cross the pi shell; keep them continuous too.
            unwrap_degrees(&mut col);
            out.extend(resample_cycle_column(&col, frames, 0.0));
        }
    }
    out
}

/// Circularly shifts every variable block of a vector by `shift` frames:
/// `out[f] = x[(f + shift) % frames]`.
pub fn roll(x: &[f64], frames: usize, shift: usize) -> Vec<f64> {
    x.chunks(frames)
        .flat_map(|block| (0..frames).map(move |f| block[(f + shift) % frames]))
        .collect()
}

/// The circular shift (frames) that best lines a cycle vector up with
/// `reference`: cycles cut by autocorrelation start at arbitrary phases,
/// and comparing clips needs them on one phase.
pub fn best_phase(x: &[f64], reference: &[f64], frames: usize) -> usize {
    let centred: Vec<f64> = reference
        .chunks(frames)
        .flat_map(|b| {
            let m = b.iter().sum::<f64>() / frames as f64;
            b.iter().map(move |v| v - m)
        })
        .collect();
    let score = |s: usize| -> f64 {
        x.chunks(frames)
            .zip(centred.chunks(frames))
            .map(|(xb, rb)| {
                (0..frames)
                    .map(|f| xb[(f + s) % frames] * rb[f])
                    .sum::<f64>()
            })
            .sum()
    };
    (0..frames)
        .max_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a)))
        .unwrap_or(0)
}

impl GaitModel {
    /// The vector of one cycle (already cut) in this model's layout, on the
    /// model's phase, with the shift applied (frames of F).
    pub fn vectorise_with_phase(
        &self,
        cycle: &Bvh,
        clip: &str,
    ) -> Result<(Vec<f64>, usize), TrainingError> {
        let coords = coordinates(cycle, clip, &self.joints, self.options.representation)?;
        let raw = flatten(&coords, self.frames);
        if raw.len() != self.mean_vector.len() {
            return Err(TrainingError::BadModel {
                reason: "vector length does not match the model".into(),
            });
        }
        let shift = best_phase(&raw, &self.mean_vector, self.frames);
        Ok((roll(&raw, self.frames, shift), shift))
    }

    /// The vector of one cycle (already cut), on the model's phase.
    pub fn vectorise(&self, cycle: &Bvh, clip: &str) -> Result<Vec<f64>, TrainingError> {
        Ok(self.vectorise_with_phase(cycle, clip)?.0)
    }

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

/// Builds the per-joint bases from the first cycle (Euler reference triples)
/// and all cycles (mean rotations).
fn joint_bases(
    cycles: &[(String, CycleClip)],
    names: &[String],
) -> Result<Vec<JointBasis>, TrainingError> {
    let (first_name, first) = &cycles[0];
    names
        .iter()
        .map(|name| {
            let missing = || TrainingError::MissingJoint {
                clip: first_name.clone(),
                joint: name.clone(),
            };
            let j = first.bvh.joint_index(name).ok_or_else(missing)?;
            let (order, slots) = joint_rotation_order(&first.bvh.joints[j]).ok_or_else(missing)?;
            let off = first.bvh.channel_offsets()[j];
            let start = slots.map(|s| first.bvh.value(0, off + s));
            let triples = aligned_triples(&first.bvh, j, slots, start);
            let n = triples.len() as f64;
            let reference_euler = [0, 1, 2].map(|a| triples.iter().map(|t| t[a]).sum::<f64>() / n);
            // Hemisphere-aligned quaternion average over every cycle frame.
            let mut acc = nalgebra::Vector4::zeros();
            let mut anchor: Option<nalgebra::Vector4<f64>> = None;
            for (clip, c) in cycles {
                let basis = JointBasis {
                    joint: name.clone(),
                    order: order.name().to_string(),
                    reference_euler,
                    mean_rotation: [1.0, 0.0, 0.0, 0.0],
                };
                let (jj, o, sl) = locate(&c.bvh, clip, &basis, Representation::Rotvec)?;
                let off = c.bvh.channel_offsets()[jj];
                for f in 0..c.bvh.frames {
                    let row = c.bvh.frame(f);
                    let q = euler_to_quat(o, sl.map(|s| row[off + s]))
                        .into_inner()
                        .coords;
                    let a = *anchor.get_or_insert(q);
                    acc += if q.dot(&a) < 0.0 { -q } else { q };
                }
            }
            let mean = UnitQuaternion::from_quaternion(Quaternion::from(acc));
            Ok(JointBasis {
                joint: name.clone(),
                order: order.name().to_string(),
                reference_euler,
                mean_rotation: quat_array(&mean),
            })
        })
        .collect()
}

/// Trains a gait model. `feature_params` tune the attribute axes.
pub fn train(
    clips: &[TrainingClip],
    options: &TrainingOptions,
    feature_params: &FeatureParams,
) -> Result<GaitModel, TrainingError> {
    train_with(clips, options, feature_params, &Never)
}

/// [`train`] that asks `interrupt` before each clip's cycle extraction and
/// between the later stages, and stops with [`TrainingError::Interrupted`]
/// when told to. A run that is not interrupted gives exactly the model of
/// [`train`].
pub fn train_with(
    clips: &[TrainingClip],
    options: &TrainingOptions,
    feature_params: &FeatureParams,
    interrupt: &dyn Interrupt,
) -> Result<GaitModel, TrainingError> {
    if clips.len() < 3 {
        return Err(TrainingError::TooFewClips {
            needed: 3,
            found: clips.len(),
        });
    }
    let cycles: Vec<(String, CycleClip)> = parallel_map(clips, |c| {
        check(interrupt)?;
        cycle_of_with(&c.name, &c.bvh, options.cycle, interrupt).map(|cy| (c.name.clone(), cy))
    })
    .into_iter()
    .collect::<Result<_, _>>()?;
    check(interrupt)?;
    let names = match &options.joints {
        Some(j) => j.clone(),
        None => default_joints(&clips[0].bvh),
    };
    if names.is_empty() {
        return Err(TrainingError::NoJoints);
    }
    let joints = joint_bases(&cycles, &names)?;
    check(interrupt)?;
    let mean_len =
        cycles.iter().map(|(_, c)| c.bvh.frames as f64).sum::<f64>() / cycles.len() as f64;
    let frames = options.frames.unwrap_or(mean_len.round() as usize);
    if !(MIN_FRAMES..=MAX_FRAMES).contains(&frames) {
        return Err(TrainingError::BadFrames {
            min: MIN_FRAMES,
            max: MAX_FRAMES,
            found: frames,
        });
    }
    let raw: Vec<Vec<f64>> = cycles
        .iter()
        .map(|(name, c)| {
            check(interrupt)?;
            coordinates(&c.bvh, name, &joints, options.representation)
                .map(|co| flatten(&co, frames))
        })
        .collect::<Result<_, _>>()?;
    // Phase: line every cycle up with the first, then with the mean of those.
    let align = |reference: &[f64]| -> Vec<Vec<f64>> {
        raw.iter()
            .map(|x| roll(x, frames, best_phase(x, reference, frames)))
            .collect()
    };
    let first_pass = align(&raw[0]);
    check(interrupt)?;
    let rows = align(&column_mean(&first_pass));
    check(interrupt)?;
    let n = rows.len();
    let p = rows[0].len();
    let data = DMatrix::from_fn(n, p, |i, j| rows[i][j]);
    let components = options.components.unwrap_or(DEFAULT_COMPONENTS);
    let pca = PcaParams::new(components.max(1))
        .centering(options.centering)
        .fit(&data)?;
    let mean_vector: Vec<f64> = data.column_iter().map(|c| c.mean()).collect();
    check(interrupt)?;
    let features = label_columns(clips)
        .iter()
        .filter_map(
            |col| match features::analyse_attribute(&pca.scores, col, feature_params) {
                Ok(f) => Some(Ok(f)),
                // An attribute with a single labelled group names nothing.
                Err(FeatureError::TooFewGroups { .. }) => None,
                Err(e) => Some(Err(e)),
            },
        )
        .collect::<Result<Vec<_>, _>>()?;
    let durations_s: Vec<f64> = cycles.iter().map(|(_, c)| c.duration_s).collect();
    let mean_s = durations_s.iter().sum::<f64>() / n as f64;
    let sd_s = (durations_s
        .iter()
        .map(|d| (d - mean_s).powi(2))
        .sum::<f64>()
        / (n - 1) as f64)
        .sqrt();
    // The most average clip: smallest distance to the mean vector.
    let typical = (0..n)
        .min_by(|&a, &b| {
            distance2(&rows[a], &mean_vector).total_cmp(&distance2(&rows[b], &mean_vector))
        })
        .unwrap_or(0);
    let variables = joints
        .iter()
        .flat_map(|b| {
            let axes: Vec<String> = match options.representation {
                Representation::Euler => b.order.chars().map(|c| format!("{c}rotation")).collect(),
                Representation::Rotvec => vec!["rx".into(), "ry".into(), "rz".into()],
            };
            axes.into_iter().map(|axis| Variable {
                joint: b.joint.clone(),
                axis,
            })
        })
        .collect();
    Ok(GaitModel {
        format: MODEL_FORMAT,
        options: options.clone(),
        frames,
        joints,
        variables,
        pca,
        mean_vector,
        features,
        speed: SpeedStats {
            durations_s,
            mean_s,
            sd_s,
        },
        clip_names: clips.iter().map(|c| c.name.clone()).collect(),
        clip_labels: clips
            .iter()
            .map(|c| {
                c.labels
                    .iter()
                    .filter(|(_, v)| !v.is_empty())
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect()
            })
            .collect(),
        reference_bvh: bvh::write(&cycles[typical].1.bvh),
    })
}

/// `items.iter().map(f)` on the available cores, in input order (the
/// result does not depend on the number of threads). Cycle extraction is
/// the costly step of training and each clip is independent.
fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len())
        .max(1);
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|scope| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|part| scope.spawn(move || part.iter().map(f).collect::<Vec<R>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| match h.join() {
                Ok(v) => v,
                // A panic in a worker is a bug; surface it on this thread.
                Err(p) => std::panic::resume_unwind(p),
            })
            .collect()
    })
}

fn column_mean(rows: &[Vec<f64>]) -> Vec<f64> {
    let mut m = vec![0.0; rows[0].len()];
    for r in rows {
        for (a, b) in m.iter_mut().zip(r) {
            *a += b;
        }
    }
    m.iter().map(|v| v / rows.len() as f64).collect()
}

fn distance2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

/// One label column per attribute that any clip carries, attributes sorted.
pub fn label_columns(clips: &[TrainingClip]) -> Vec<LabelColumn> {
    let mut attributes: Vec<&String> = clips.iter().flat_map(|c| c.labels.keys()).collect();
    attributes.sort();
    attributes.dedup();
    attributes
        .into_iter()
        .map(|a| LabelColumn {
            attribute: a.clone(),
            values: clips
                .iter()
                .map(|c| c.labels.get(a).filter(|v| !v.is_empty()).cloned())
                .collect(),
        })
        .collect()
}

/// Rebuilds per-frame Euler triples of a kept joint from its coordinates
/// (degrees), continuous and starting near `near`.
pub(crate) fn to_euler(
    basis: &JointBasis,
    representation: Representation,
    coords: &[[f64; 3]],
    near: [f64; 3],
) -> Result<Vec<[f64; 3]>, TrainingError> {
    let order = EulerOrder::ALL
        .into_iter()
        .find(|o| o.name() == basis.order)
        .ok_or_else(|| TrainingError::BadModel {
            reason: format!("unknown rotation order {}", basis.order),
        })?;
    let mean = quat_of(basis.mean_rotation);
    let mut prev = near;
    Ok(coords
        .iter()
        .map(|c| {
            prev = match representation {
                Representation::Euler => nearest_equivalent(*c, prev),
                Representation::Rotvec => {
                    quat_to_euler(order, &from_relative_rotvec(&mean, *c), Some(prev))
                }
            };
            prev
        })
        .collect())
}

/// Why a labels table could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LabelsError {
    #[error("the labels table is empty")]
    Empty,
    #[error("line {line}: {found} fields, the header has {expected}")]
    FieldCount {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line}: quoted fields are not supported")]
    Quoted { line: usize },
}

/// Reads a labels table in CSV (a header row; the first column names the
/// file, the others are attributes; empty cells mean "not labelled"), as
/// `../shared/data/bandai-namco-2/labels.csv`. Keys are the first column as
/// written.
pub fn parse_labels_csv(
    text: &str,
) -> Result<BTreeMap<String, BTreeMap<String, String>>, LabelsError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or(LabelsError::Empty)?;
    let split = |line: usize, l: &str| -> Result<Vec<String>, LabelsError> {
        if l.contains('"') {
            return Err(LabelsError::Quoted { line });
        }
        Ok(l.split(',').map(|f| f.trim().to_string()).collect())
    };
    let names = split(1, header)?;
    let mut out = BTreeMap::new();
    for (line, l) in lines {
        let fields = split(line, l)?;
        if fields.len() != names.len() {
            return Err(LabelsError::FieldCount {
                line,
                expected: names.len(),
                found: fields.len(),
            });
        }
        let labels = names[1..]
            .iter()
            .zip(&fields[1..])
            .filter(|(_, v)| !v.is_empty())
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        out.insert(fields[0].clone(), labels);
    }
    Ok(out)
}

/// The labels of a clip named `name`: an exact key, else the key whose last
/// path segment equals the name's last segment.
pub fn labels_for<'a>(
    table: &'a BTreeMap<String, BTreeMap<String, String>>,
    name: &str,
) -> Option<&'a BTreeMap<String, String>> {
    let base = |s: &str| s.rsplit(['/', '\\']).next().unwrap_or(s).to_string();
    table.get(name).or_else(|| {
        table
            .iter()
            .find(|(k, _)| base(k) == base(name))
            .map(|(_, v)| v)
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::domain::bvh::Axis;
    use crate::domain::motion::rotation_channels;
    use crate::domain::rng::SplitMix64;
    use crate::domain::synth::{self, SkeletonKind, StyleShift, WalkerParams};

    /// The planted gender and age style shifts (degrees).
    pub(crate) fn planted() -> (Vec<StyleShift>, Vec<StyleShift>) {
        let gender = vec![
            StyleShift::new("UpperArm_L", Axis::Z, 7.0),
            StyleShift::new("UpperArm_R", Axis::Z, -7.0),
            StyleShift::new("LowerArm_L", Axis::X, 6.0),
            StyleShift::new("LowerLeg_L", Axis::X, 5.0),
        ];
        let age = vec![
            StyleShift::new("Spine", Axis::X, 6.0),
            StyleShift::new("LowerLeg_R", Axis::X, 6.0),
            StyleShift::new("Neck", Axis::X, 5.0),
            StyleShift::new("UpperLeg_L", Axis::Y, -5.0),
        ];
        (gender, age)
    }

    /// 40 synthetic walkers: gender (female gets the gender shift) crossed
    /// with age (old gets the age shift), each with its own small constant
    /// offsets on every rotation channel, amplitude, period and frame noise.
    pub(crate) fn synthetic_set() -> Vec<TrainingClip> {
        let (gender, age) = planted();
        let layout = synth::skeleton(SkeletonKind::Bandai);
        let channels: Vec<(String, Axis)> = rotation_channels(&layout)
            .into_iter()
            .map(|c| {
                let (j, ch) = layout.channel_layout()[c];
                (layout.joints[j].name.clone(), ch.axis)
            })
            .collect();
        let mut rng = SplitMix64::new(40);
        (0..40)
            .map(|i| {
                let female = i % 2 == 0;
                let old = (i / 2) % 2 == 0;
                let mut styles: Vec<StyleShift> = channels
                    .iter()
                    .map(|(j, a)| StyleShift::new(j, *a, 1.0 * rng.normal()))
                    .collect();
                if female {
                    styles.extend(gender.iter().cloned());
                }
                if old {
                    styles.extend(age.iter().cloned());
                }
                let params = WalkerParams {
                    period_frames: 30.0 + 4.0 * rng.next_f64(),
                    frames: 130,
                    amplitude_scale: 0.9 + 0.2 * rng.next_f64(),
                    noise_deg: 0.2,
                    seed: 1000 + i as u64,
                    phase: rng.next_f64(),
                    styles,
                    ..WalkerParams::default()
                };
                let mut labels = BTreeMap::new();
                labels.insert(
                    "gender".into(),
                    if female { "female" } else { "male" }.into(),
                );
                labels.insert("age".into(), if old { "old" } else { "young" }.into());
                TrainingClip {
                    name: format!("walker-{i:02}.bvh"),
                    bvh: synth::walker(&params).expect("walker"),
                    labels,
                }
            })
            .collect()
    }

    /// The planted direction in the model's vector layout (Euler), unit length.
    fn planted_direction(model: &GaitModel, styles: &[StyleShift]) -> Vec<f64> {
        let per_channel = synth::style_vector(SkeletonKind::Bandai, styles).expect("style vector");
        let layout = synth::skeleton(SkeletonKind::Bandai);
        let rot = rotation_channels(&layout);
        let mut v = Vec::new();
        for var in &model.variables {
            let j = layout.joint_index(&var.joint).expect("joint");
            let c = layout.joints[j]
                .channels
                .iter()
                .position(|c| c.name() == var.axis)
                .expect("channel");
            let idx = rot
                .iter()
                .position(|&r| r == layout.channel_offsets()[j] + c)
                .expect("rot");
            v.extend(std::iter::repeat_n(per_channel[idx], model.frames));
        }
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter().map(|x| x / n).collect()
    }

    fn axis_in_variables(model: &GaitModel, attribute: &str) -> Vec<f64> {
        let f = model
            .features
            .iter()
            .find(|f| f.attribute == attribute)
            .expect("feature");
        let d = &f.axes[0].direction;
        let sign = if f.axes[0].toward == "female" || f.axes[0].toward == "old" {
            1.0
        } else {
            -1.0
        };
        let mut u = vec![0.0; model.pca.variables()];
        for (dk, v) in d.iter().zip(&model.pca.components) {
            for (ui, vi) in u.iter_mut().zip(v) {
                *ui += sign * dk * vi;
            }
        }
        u
    }

    #[test]
    fn fitted_axes_match_the_planted_style_directions_of_forty_synthetic_walkers() {
        let clips = synthetic_set();
        let options = TrainingOptions {
            representation: Representation::Euler,
            ..TrainingOptions::default()
        };
        let model = train(&clips, &options, &FeatureParams::default()).expect("train");
        let (gender, age) = planted();
        for (attribute, styles) in [("gender", &gender), ("age", &age)] {
            let g = planted_direction(&model, styles);
            let u = axis_in_variables(&model, attribute);
            let cos = u.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>();
            let f = model
                .features
                .iter()
                .find(|f| f.attribute == attribute)
                .expect("named");
            let auc = f.axes[0].axis_auc.expect("cross-validated");
            eprintln!(
                "{attribute}: cos {cos:.4}, axis_auc {auc:.4}, single {:.4} (component {})",
                f.strength(f.component),
                f.component + 1
            );
            assert!(cos >= 0.95, "{attribute}: cos {cos}");
            assert!(auc >= 0.95, "{attribute}: axis_auc {auc}");
            assert!(
                f.strength(f.component) > 0.8,
                "{attribute}: single component"
            );
        }
        assert_eq!(model.frames, 32);
        assert_eq!(model.variables.len(), 18 * 3);
    }

    #[test]
    fn the_rotation_vector_representation_names_the_same_features() {
        let clips = synthetic_set();
        let model = train(
            &clips,
            &TrainingOptions::default(),
            &FeatureParams::default(),
        )
        .expect("train");
        for (attribute, positive) in [("gender", "female"), ("age", "old")] {
            let f = model
                .features
                .iter()
                .find(|f| f.attribute == attribute)
                .expect("named");
            eprintln!(
                "rotvec {attribute}: axis_auc {:?}, single {:.4} (component {})",
                f.axes[0].axis_auc,
                f.strength(f.component),
                f.component + 1
            );
            assert!(f.axes[0].axis_auc.expect("cv") >= 0.95, "{attribute}");
            let (axis, sign) = f.axis_toward(positive).expect("group");
            assert!(sign * axis.group_means[positive] > 0.5);
        }
    }

    #[test]
    fn the_same_inputs_give_the_same_model_id_and_other_options_another() {
        let clips = synthetic_set();
        let a = model_id(&clips[..5], &TrainingOptions::default());
        assert_eq!(a, model_id(&clips[..5], &TrainingOptions::default()));
        assert_eq!(a.len(), 64);
        let euler = TrainingOptions {
            representation: Representation::Euler,
            ..TrainingOptions::default()
        };
        assert_ne!(a, model_id(&clips[..5], &euler));
        assert_ne!(a, model_id(&clips[1..6], &TrainingOptions::default()));
    }

    #[test]
    fn default_joints_leave_out_the_roots_and_the_toes() {
        let layout = synth::skeleton(SkeletonKind::Bandai);
        let walk = synth::walker(&WalkerParams::default()).expect("walker");
        let joints = default_joints(&walk);
        assert_eq!(joints.len(), 18);
        for gone in ["joint_Root", "Hips", "Toes_L", "Toes_R"] {
            assert!(!joints.iter().any(|j| j == gone), "{gone}");
        }
        assert_eq!(layout.joints.len(), 22);
    }

    #[test]
    fn a_model_survives_export_and_import_unchanged() {
        let clips = synthetic_set();
        let model = train(
            &clips[..12],
            &TrainingOptions::default(),
            &FeatureParams::default(),
        )
        .expect("train");
        model.validate().expect("valid");
        let text = serde_json::to_string(&model).expect("json");
        let back: GaitModel = serde_json::from_str(&text).expect("parse");
        assert_eq!(back, model);
        assert_eq!(serde_json::to_string(&back).expect("json"), text);
    }

    #[test]
    fn the_model_keeps_each_clips_labels_and_old_exports_still_import() {
        let mut clips = synthetic_set();
        clips.truncate(12);
        clips[3].labels.insert("gender".into(), String::new());
        let model = train(
            &clips,
            &TrainingOptions::default(),
            &FeatureParams::default(),
        )
        .expect("train");
        let groups = model.clip_groups("gender").expect("labels are stored");
        let expected: Vec<Option<String>> = clips
            .iter()
            .map(|c| c.labels.get("gender").filter(|g| !g.is_empty()).cloned())
            .collect();
        assert_eq!(groups, expected);
        assert_eq!(groups[3], None);
        assert_eq!(
            model.clip_groups("shoe-size"),
            Some(vec![None; clips.len()])
        );
        // An export from before the field existed: it imports, is valid,
        // and says its clips' groups are unknown.
        let mut value = serde_json::to_value(&model).expect("json");
        value
            .as_object_mut()
            .expect("object")
            .remove("clip_labels")
            .expect("the field is exported");
        let old: GaitModel = serde_json::from_value(value).expect("old export imports");
        old.validate().expect("valid");
        assert!(old.clip_labels.is_empty());
        assert_eq!(old.clip_groups("gender"), None);
        let mut short = model.clone();
        short.clip_labels.pop();
        assert!(short.validate().is_err());
    }

    #[test]
    fn labels_csv_is_read_by_file_name() {
        let table = parse_labels_csv(
            "file,style,gender\r\nwalk/a.bvh,feminine,female\nwalk/b.bvh,normal,\n",
        )
        .expect("csv");
        assert_eq!(table["walk/a.bvh"]["gender"], "female");
        assert!(!table["walk/b.bvh"].contains_key("gender"));
        assert_eq!(
            labels_for(&table, "a.bvh").expect("by base name")["style"],
            "feminine"
        );
        assert!(matches!(
            parse_labels_csv("file,x\na,b,c\n"),
            Err(LabelsError::FieldCount {
                line: 2,
                expected: 2,
                found: 3
            })
        ));
        assert_eq!(parse_labels_csv(""), Err(LabelsError::Empty));
    }

    #[test]
    fn too_few_clips_and_missing_joints_are_typed_errors() {
        let clips = synthetic_set();
        assert!(matches!(
            train(
                &clips[..2],
                &TrainingOptions::default(),
                &FeatureParams::default()
            ),
            Err(TrainingError::TooFewClips {
                needed: 3,
                found: 2
            })
        ));
        let options = TrainingOptions {
            joints: Some(vec!["Tail".into()]),
            ..TrainingOptions::default()
        };
        assert!(matches!(
            train(&clips[..4], &options, &FeatureParams::default()),
            Err(TrainingError::MissingJoint { .. })
        ));
    }

    /// Fires from its `fire_at`-th question on (counting from 0).
    struct FireAt {
        fire_at: usize,
        asked: std::sync::atomic::AtomicUsize,
    }

    impl FireAt {
        fn new(fire_at: usize) -> Self {
            FireAt {
                fire_at,
                asked: std::sync::atomic::AtomicUsize::new(0),
            }
        }
        fn asked(&self) -> usize {
            self.asked.load(std::sync::atomic::Ordering::SeqCst)
        }
    }

    impl Interrupt for FireAt {
        fn interrupted(&self) -> bool {
            self.asked.fetch_add(1, std::sync::atomic::Ordering::SeqCst) >= self.fire_at
        }
    }

    #[test]
    fn training_stops_at_any_check_and_an_interrupt_that_never_fires_changes_nothing() {
        let clips = &synthetic_set()[..6];
        let options = TrainingOptions::default();
        let params = FeatureParams::default();
        let silent = FireAt::new(usize::MAX);
        let model = train_with(clips, &options, &params, &silent).expect("trains");
        assert_eq!(model, train(clips, &options, &params).expect("trains"));
        // One question per clip before its cycle search, one per clip before
        // its vector, one between each pair of later stages, and the cycle
        // search's own, one per start frame.
        let checks = silent.asked();
        assert!(checks > 2 * clips.len() + 5 + clips.len(), "{checks}");

        for fire_at in [0, clips.len() - 1, clips.len(), checks - 1] {
            let stop = FireAt::new(fire_at);
            assert_eq!(
                train_with(clips, &options, &params, &stop),
                Err(TrainingError::Interrupted(Interrupted)),
                "fired at question {fire_at}"
            );
            // Each clip still asks before its search, and a running search
            // once more, before they stop.
            assert!(stop.asked() <= fire_at + 2 * clips.len(), "{fire_at}");
        }
    }
}
