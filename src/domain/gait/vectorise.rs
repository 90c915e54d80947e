//! A cycle as a vector of the model's layout, and back.
//!
//! A vector holds, for each kept joint and each of its three rotation
//! coordinates, F samples over one cycle: `index = variable * F + frame`.
//! With `Representation::Euler` the coordinates are the joint's Euler angles
//! (degrees, in its own channel order), brought onto one 360-degree branch
//! and one of the two twin triples across clips. With
//! `Representation::Rotvec` they are the rotation vector (degrees) of the
//! joint's rotation relative to its mean rotation over the training set,
//! which has no branches and no gimbal artefacts.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::domain::bvh::Bvh;
use crate::domain::motion::rotation::{
    EulerOrder, euler_to_quat, joint_rotation_order, quat_to_euler,
};
use crate::domain::motion::{resample_cycle_linear, unwrap_degrees, unwrap_removing_twins};

use super::model::{GaitModel, JointBasis, Representation, TrainingError};

/// Per frame, a joint's Euler triple continuous along time and on the branch
/// nearest to `reference` at the first frame.
pub(super) fn aligned_triples(
    bvh: &Bvh,
    joint: usize,
    slots: [usize; 3],
    reference: [f64; 3],
) -> Vec<[f64; 3]> {
    let first = bvh.channel_offsets()[joint];
    let mut triples: Vec<[f64; 3]> = (0..bvh.frames)
        .map(|f| {
            let row = bvh.frame(f);
            slots.map(|s| row[first + s])
        })
        .collect();
    unwrap_removing_twins(&mut triples, Some(reference));
    triples
}

fn quat_of(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

pub(super) fn quat_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Rotation vector (degrees) of `q` relative to `mean`.
fn relative_rotvec(mean: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) -> [f64; 3] {
    let v = (mean.inverse() * q).scaled_axis();
    [v.x.to_degrees(), v.y.to_degrees(), v.z.to_degrees()]
}

/// The rotation `mean * exp(v)` for a rotation vector in degrees.
fn from_relative_rotvec(mean: &UnitQuaternion<f64>, v: [f64; 3]) -> UnitQuaternion<f64> {
    let axis = Vector3::new(v[0].to_radians(), v[1].to_radians(), v[2].to_radians());
    mean * UnitQuaternion::from_scaled_axis(axis)
}

/// Finds a kept joint in a clip and checks its rotation order.
pub(super) fn locate(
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
pub(super) fn coordinates(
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
pub(super) fn flatten(coords: &[Vec<[f64; 3]>], frames: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(coords.len() * 3 * frames);
    for joint in coords {
        for axis in 0..3 {
            let mut col: Vec<f64> = joint.iter().map(|t| t[axis]).collect();
            // Rotation vectors can cross the pi shell; keep them continuous too.
            unwrap_degrees(&mut col);
            out.extend(resample_cycle_linear(&col, frames, 0.0));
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
}

/// Rebuilds per-frame Euler triples (degrees) of a kept joint from its
/// coordinates, continuous and starting near `near`.
pub(super) fn to_euler(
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
    Ok(match representation {
        Representation::Euler => {
            let mut triples = coords.to_vec();
            unwrap_removing_twins(&mut triples, Some(near));
            triples
        }
        Representation::Rotvec => {
            let mean = quat_of(basis.mean_rotation);
            let mut prev = near;
            coords
                .iter()
                .map(|c| {
                    prev = quat_to_euler(order, &from_relative_rotvec(&mean, *c), Some(prev));
                    prev
                })
                .collect()
        }
    })
}
