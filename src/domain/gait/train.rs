//! Training a gait model (paper section 3, SPEC section 5), in named stages:
//! cut one cycle per clip, fit the per-joint bases, vectorise the cycles on
//! one phase, fit the PCA, fit the attribute features, assemble the model.
//! The cycle duration is kept apart as the speed feature.

use nalgebra::{DMatrix, Quaternion, UnitQuaternion};

use crate::domain::bvh::{self, Bvh};
use crate::domain::interrupt::{Interrupt, check};
use crate::domain::motion::motion_root;
use crate::domain::motion::rotation::{euler_to_quat, joint_rotation_order};
use crate::domain::pca::{PcaModel, PcaParams};

use super::cut::{CycleClip, cycle_of};
use super::features::{self, AttributeFeature, FeatureError, FeatureParams};
use super::labels::label_columns;
use super::model::{
    DEFAULT_COMPONENTS, GaitModel, JointBasis, MAX_FRAMES, MIN_FRAMES, MODEL_FORMAT,
    Representation, SpeedStats, TrainingClip, TrainingError, TrainingOptions, Variable,
};
use super::vectorise::{
    aligned_triples, coordinates, locate, phased, quat_array, series_phase, variable_series,
};

/// Fewest clips a model is trained on.
const MIN_CLIPS: usize = 3;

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

/// Trains a gait model. `feature_params` tune the attribute axes.
///
/// Asks `interrupt` before each clip's cycle extraction, before each
/// clip's vector and between the later stages, and stops with
/// [`TrainingError::Interrupted`] when told to.
pub fn train(
    clips: &[TrainingClip],
    options: &TrainingOptions,
    feature_params: &FeatureParams,
    interrupt: &dyn Interrupt,
) -> Result<GaitModel, TrainingError> {
    if clips.len() < MIN_CLIPS {
        return Err(TrainingError::TooFewClips {
            needed: MIN_CLIPS,
            found: clips.len(),
        });
    }
    let cycles = cut_cycles(clips, options, interrupt)?;
    check(interrupt)?;
    let joints = fit_joint_bases(clips, &cycles, options)?;
    check(interrupt)?;
    let frames = normalised_frames(&cycles, options)?;
    let rows = phase_aligned_vectors(&cycles, &joints, options, frames, interrupt)?;
    check(interrupt)?;
    let (pca, mean_vector) = fit_pca(&rows, options)?;
    check(interrupt)?;
    let features = fit_features(clips, &pca, feature_params)?;
    Ok(assemble(
        clips,
        options,
        &cycles,
        Fitted {
            frames,
            joints,
            rows,
            pca,
            mean_vector,
            features,
        },
    ))
}

/// Stage 1: one cycle per clip, cut on the available cores.
fn cut_cycles(
    clips: &[TrainingClip],
    options: &TrainingOptions,
    interrupt: &dyn Interrupt,
) -> Result<Vec<(String, CycleClip)>, TrainingError> {
    parallel_map(clips, |c| {
        check(interrupt)?;
        cycle_of(&c.name, &c.bvh, options.cycle, interrupt).map(|cy| (c.name.clone(), cy))
    })
    .into_iter()
    .collect()
}

/// Stage 2: the kept joints (asked for, or [`default_joints`] of the first
/// clip) and their bases.
fn fit_joint_bases(
    clips: &[TrainingClip],
    cycles: &[(String, CycleClip)],
    options: &TrainingOptions,
) -> Result<Vec<JointBasis>, TrainingError> {
    let names = match &options.joints {
        Some(j) => j.clone(),
        None => default_joints(&clips[0].bvh),
    };
    if names.is_empty() {
        return Err(TrainingError::NoJoints);
    }
    joint_bases(cycles, &names)
}

/// Builds the per-joint bases from the first cycle (Euler reference triples)
/// and all cycles (mean rotations).
fn joint_bases(
    cycles: &[(String, CycleClip)],
    names: &[String],
) -> Result<Vec<JointBasis>, TrainingError> {
    names.iter().map(|name| joint_basis(cycles, name)).collect()
}

fn joint_basis(cycles: &[(String, CycleClip)], name: &str) -> Result<JointBasis, TrainingError> {
    let (first_name, first) = &cycles[0];
    let missing = || TrainingError::MissingJoint {
        clip: first_name.clone(),
        joint: name.to_string(),
    };
    let j = first.bvh.joint_index(name).ok_or_else(missing)?;
    let (order, slots) = joint_rotation_order(&first.bvh.joints[j]).ok_or_else(missing)?;
    let mut basis = JointBasis {
        joint: name.to_string(),
        order: order.name().to_string(),
        reference_euler: reference_euler(&first.bvh, j, slots),
        mean_rotation: [1.0, 0.0, 0.0, 0.0],
    };
    basis.mean_rotation = mean_rotation(cycles, &basis)?;
    Ok(basis)
}

/// The mean over the first cycle of a joint's continuous Euler triple
/// (degrees): the branch every clip's triples are brought near.
fn reference_euler(first: &Bvh, joint: usize, slots: [usize; 3]) -> [f64; 3] {
    let off = first.channel_offsets()[joint];
    let start = slots.map(|s| first.value(0, off + s));
    let triples = aligned_triples(first, joint, slots, start);
    let n = triples.len() as f64;
    [0, 1, 2].map(|a| triples.iter().map(|t| t[a]).sum::<f64>() / n)
}

/// Hemisphere-aligned quaternion average (w, x, y, z) of a joint's rotation
/// over every frame of every cycle.
fn mean_rotation(
    cycles: &[(String, CycleClip)],
    basis: &JointBasis,
) -> Result<[f64; 4], TrainingError> {
    let mut acc = nalgebra::Vector4::zeros();
    let mut anchor: Option<nalgebra::Vector4<f64>> = None;
    for (clip, c) in cycles {
        let (j, order, slots) = locate(&c.bvh, clip, basis, Representation::Rotvec)?;
        let off = c.bvh.channel_offsets()[j];
        for f in 0..c.bvh.frames {
            let row = c.bvh.frame(f);
            let q = euler_to_quat(order, slots.map(|s| row[off + s]))
                .into_inner()
                .coords;
            let a = *anchor.get_or_insert(q);
            acc += if q.dot(&a) < 0.0 { -q } else { q };
        }
    }
    let mean = UnitQuaternion::from_quaternion(Quaternion::from(acc));
    Ok(quat_array(&mean))
}

/// Stage 3: frames per normalised cycle, F (asked for, or the mean cycle
/// length).
fn normalised_frames(
    cycles: &[(String, CycleClip)],
    options: &TrainingOptions,
) -> Result<usize, TrainingError> {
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
    Ok(frames)
}

/// Most passes of the phase alignment of the training cycles.
const ALIGNMENT_PASSES: usize = 12;
/// The alignment stops when no cycle's phase moved more than this (frames
/// of F) in a pass.
const ALIGNMENT_TOLERANCE: f64 = 1e-7;

/// Stage 4: every cycle's vector, all on one phase: each is read from the
/// phase (a real number of frames, see [`series_phase`]) that lines it up
/// with the first, then with the mean of those, again until the phases
/// stop moving, so that every row is on the phase of the rows' mean (the
/// model's mean walk), as scoring reads a cycle.
fn phase_aligned_vectors(
    cycles: &[(String, CycleClip)],
    joints: &[JointBasis],
    options: &TrainingOptions,
    frames: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<Vec<f64>>, TrainingError> {
    let series: Vec<Vec<Vec<f64>>> = cycles
        .iter()
        .map(|(name, c)| {
            check(interrupt)?;
            coordinates(&c.bvh, name, joints, options.representation).map(|co| variable_series(&co))
        })
        .collect::<Result<_, _>>()?;
    let mut reference = phased(&series[0], frames, 0.0);
    let mut phases = vec![f64::NAN; series.len()];
    let mut rows = Vec::new();
    for _ in 0..ALIGNMENT_PASSES {
        check(interrupt)?;
        let next: Vec<f64> = parallel_map(&series, |s| series_phase(s, &reference, frames));
        let moved = phases
            .iter()
            .zip(&next)
            .map(|(a, b)| circular_distance(*a, *b, frames))
            .fold(0.0, f64::max);
        rows = series
            .iter()
            .zip(&next)
            .map(|(s, &p)| phased(s, frames, p))
            .collect();
        reference = column_mean(&rows);
        phases = next;
        if moved <= ALIGNMENT_TOLERANCE {
            break;
        }
    }
    Ok(rows)
}

/// How far apart two phases are around a cycle of `frames` (NaN: never
/// set, infinitely far).
fn circular_distance(a: f64, b: f64, frames: usize) -> f64 {
    let d = (a - b).rem_euclid(frames as f64);
    let d = d.min(frames as f64 - d);
    if d.is_nan() { f64::INFINITY } else { d }
}

/// Stage 5: the PCA of the vectors, and their mean (the mean walk, whatever
/// the centring).
fn fit_pca(
    rows: &[Vec<f64>],
    options: &TrainingOptions,
) -> Result<(PcaModel, Vec<f64>), TrainingError> {
    let data = DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j]);
    let components = options.components.unwrap_or(DEFAULT_COMPONENTS);
    let pca = PcaParams::new(components.max(1))
        .centering(options.centering)
        .fit(&data)?;
    let mean_vector: Vec<f64> = data.column_iter().map(|c| c.mean()).collect();
    Ok((pca, mean_vector))
}

/// Stage 6: one feature per labelled attribute with at least two groups.
fn fit_features(
    clips: &[TrainingClip],
    pca: &PcaModel,
    feature_params: &FeatureParams,
) -> Result<Vec<AttributeFeature>, TrainingError> {
    label_columns(clips)
        .iter()
        .filter_map(
            |col| match features::analyse_attribute(&pca.scores, col, feature_params) {
                Ok(f) => Some(Ok(f)),
                // An attribute with a single labelled group names nothing.
                Err(FeatureError::TooFewGroups { .. }) => None,
                Err(e) => Some(Err(TrainingError::from(e))),
            },
        )
        .collect()
}

/// What the stages fitted, for [`assemble`].
struct Fitted {
    frames: usize,
    joints: Vec<JointBasis>,
    rows: Vec<Vec<f64>>,
    pca: PcaModel,
    mean_vector: Vec<f64>,
    features: Vec<AttributeFeature>,
}

/// Stage 7: the model, with the speed statistics, the variable names and
/// the most average clip as the reference cycle.
fn assemble(
    clips: &[TrainingClip],
    options: &TrainingOptions,
    cycles: &[(String, CycleClip)],
    fitted: Fitted,
) -> GaitModel {
    let rows = &fitted.rows;
    let mean_vector = &fitted.mean_vector;
    let n = rows.len();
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
            distance2(&rows[a], mean_vector).total_cmp(&distance2(&rows[b], mean_vector))
        })
        .unwrap_or(0);
    let variables = fitted
        .joints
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
    GaitModel {
        format: MODEL_FORMAT,
        options: options.clone(),
        frames: fitted.frames,
        joints: fitted.joints,
        variables,
        pca: fitted.pca,
        mean_vector: fitted.mean_vector,
        features: fitted.features,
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
    }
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
