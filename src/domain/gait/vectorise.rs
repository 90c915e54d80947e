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
use crate::domain::motion::{resample_cycle_linear_from, unwrap_degrees, unwrap_removing_twins};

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

/// One series per variable of the model's layout (joint-major, three
/// coordinates each), over the cycle's own frames, each continuous along
/// time.
pub(super) fn variable_series(coords: &[Vec<[f64; 3]>]) -> Vec<Vec<f64>> {
    coords
        .iter()
        .flat_map(|joint| {
            (0..3).map(move |axis| {
                let mut col: Vec<f64> = joint.iter().map(|t| t[axis]).collect();
                // Rotation vectors can cross the pi shell; keep them continuous too.
                unwrap_degrees(&mut col);
                col
            })
        })
        .collect()
}

/// The model-layout vector of a cycle's variable series, time-normalised to
/// `frames` samples and read from `phase` (frames of `frames`, any real
/// number) on: sample `f` is the cycle at `(f + phase) / frames` of its
/// period, interpolated from the cycle's own frames.
pub(super) fn phased<S: AsRef<[f64]>>(series: &[S], frames: usize, phase: f64) -> Vec<f64> {
    series
        .iter()
        .flat_map(|s| {
            let s = s.as_ref();
            resample_cycle_linear_from(s, frames, phase * s.len() as f64 / frames as f64, 0.0)
        })
        .collect()
}

/// Circularly shifts every variable block of a vector by `shift` frames
/// (any real number): `out[f] = x[f + shift]`, linear between samples.
pub fn roll(x: &[f64], frames: usize, shift: f64) -> Vec<f64> {
    let blocks: Vec<&[f64]> = x.chunks(frames).collect();
    phased(&blocks, frames, shift)
}

/// The phase (frames of `frames`, in `[0, frames)`) from which a vector
/// best lines up with `reference`: cycles cut by autocorrelation start at
/// arbitrary phases, and comparing clips needs them on one phase. See
/// [`series_phase`].
pub fn best_phase(x: &[f64], reference: &[f64], frames: usize) -> f64 {
    let blocks: Vec<&[f64]> = x.chunks(frames).collect();
    series_phase(&blocks, reference, frames)
}

/// Largest bracketing steps of the sub-frame phase search; each at least
/// halves the bracket, so 60 reach the limits of f64 on a two-frame one.
const PHASE_STEPS: usize = 60;
/// The sub-frame phase search stops within this many frames.
const PHASE_TOLERANCE: f64 = 1e-10;

/// Every variable block of `reference` less its own mean.
fn centred_blocks(reference: &[f64], frames: usize) -> Vec<f64> {
    reference
        .chunks(frames)
        .flat_map(|b| {
            let m = b.iter().sum::<f64>() / frames as f64;
            b.iter().map(move |v| v - m)
        })
        .collect()
}

/// The whole-frame shift `s` (in `0..frames`, the smallest of equals) at
/// which `x` read from frame `s` on correlates most with `centred`.
fn whole_frame_peak(x: &[f64], centred: &[f64], frames: usize) -> usize {
    let score = |s: usize| -> f64 {
        x.chunks(frames)
            .zip(centred.chunks(frames))
            .map(|(xb, rb)| {
                let rolled = xb[s..].iter().chain(&xb[..s]);
                rolled.zip(rb).map(|(a, b)| a * b).sum::<f64>()
            })
            .sum()
    };
    (0..frames)
        .max_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a)))
        .unwrap_or(0)
}

/// The whole-frame part of [`best_phase`]: the shift (in `0..frames`)
/// from which `x` best lines up with `reference`, to the nearest frame,
/// without the sub-frame search.
pub fn whole_frame_phase(x: &[f64], reference: &[f64], frames: usize) -> usize {
    whole_frame_peak(x, &centred_blocks(reference, frames), frames)
}

/// The phase (frames of `frames`, in `[0, frames)`) from which a cycle's
/// variable series (each over its own frames) best line up with
/// `reference` (a vector of `frames` samples per variable).
///
/// First the whole-frame shift `s` of largest correlation with the centred
/// reference, then, between `s - 1` and `s + 1`, the real phase at which
/// the cycle read from there correlates equally with the reference one
/// frame either way (the central difference of the correlation is zero).
/// That condition is linear in the vector, so vectors on the reference's
/// phase stay on it when added or averaged: the training rows' mean, and
/// any draw from their principal components, are on the model's phase.
/// The cycle is read from its own frames at the phase (one interpolation).
pub fn series_phase<S: AsRef<[f64]>>(series: &[S], reference: &[f64], frames: usize) -> f64 {
    let centred = centred_blocks(reference, frames);
    let whole = whole_frame_peak(&phased(series, frames, 0.0), &centred, frames);
    // The correlation's central difference is the vector against the
    // reference's: d[f] = r[f - 1] - r[f + 1].
    let difference: Vec<f64> = centred
        .chunks(frames)
        .flat_map(|b| (0..frames).map(move |f| b[(f + frames - 1) % frames] - b[(f + 1) % frames]))
        .collect();
    let slope = |phase: f64| -> f64 {
        phased(series, frames, phase)
            .iter()
            .zip(&difference)
            .map(|(a, b)| a * b)
            .sum()
    };
    let s = whole as f64;
    let refined = refine_phase(&slope, s).unwrap_or(s);
    refined.rem_euclid(frames as f64)
}

/// The root of the correlation's slope next to the whole-frame peak `s`,
/// where it falls through zero, by the Illinois variant of regula falsi;
/// `None` when the slope does not change sign within a frame of `s`.
fn refine_phase(slope: &dyn Fn(f64) -> f64, s: f64) -> Option<f64> {
    let at_s = slope(s);
    if at_s == 0.0 {
        return Some(s);
    }
    // Rising at s: the peak lies after it; falling: before it.
    let (mut a, mut b) = if at_s > 0.0 {
        (s, s + 1.0)
    } else {
        (s - 1.0, s)
    };
    let (mut ga, mut gb) = (slope(a), slope(b));
    if !(ga >= 0.0 && gb <= 0.0) {
        return None;
    }
    let mut side = 0i8;
    let mut last = f64::NAN;
    for _ in 0..PHASE_STEPS {
        if b - a <= PHASE_TOLERANCE || ga == gb {
            break;
        }
        let c = (a * gb - b * ga) / (gb - ga);
        let gc = slope(c);
        // Settled: one end of the bracket may stay put for good.
        if gc == 0.0 || (c - last).abs() <= PHASE_TOLERANCE {
            return Some(c);
        }
        last = c;
        if gc > 0.0 {
            a = c;
            ga = gc;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = c;
            gb = gc;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    Some(if ga.abs() < gb.abs() { a } else { b })
}

impl GaitModel {
    /// The variable series of one cycle (already cut) in this model's
    /// layout, over the cycle's own frames.
    pub(super) fn cycle_series(
        &self,
        cycle: &Bvh,
        clip: &str,
    ) -> Result<Vec<Vec<f64>>, TrainingError> {
        let coords = coordinates(cycle, clip, &self.joints, self.options.representation)?;
        let series = variable_series(&coords);
        if series.len() * self.frames != self.mean_vector.len() {
            return Err(TrainingError::BadModel {
                reason: "vector length does not match the model".into(),
            });
        }
        Ok(series)
    }

    /// The vector of one cycle (already cut) in this model's layout, on the
    /// model's phase, with the phase it was read from (frames of F, in
    /// `[0, F)`; see [`series_phase`]).
    pub fn vectorise_with_phase(
        &self,
        cycle: &Bvh,
        clip: &str,
    ) -> Result<(Vec<f64>, f64), TrainingError> {
        let series = self.cycle_series(cycle, clip)?;
        let phase = series_phase(&series, &self.mean_vector, self.frames);
        Ok((phased(&series, self.frames, phase), phase))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Three variables of one smooth cycle (two harmonics each), at `t`
    /// periods.
    fn signal(t: f64) -> [f64; 3] {
        let w = std::f64::consts::TAU * t;
        [
            (w).sin() + 0.5 * (2.0 * w + 1.0).sin(),
            (w + 2.0).cos() + 10.0,
            0.3 * (2.0 * w).sin() - (w - 0.5).sin(),
        ]
    }

    fn cycle(frames: usize, start: f64) -> Vec<Vec<f64>> {
        (0..3)
            .map(|v| {
                (0..frames)
                    .map(|i| signal(start + i as f64 / frames as f64)[v])
                    .collect()
            })
            .collect()
    }

    #[test]
    fn the_phase_of_a_cycle_started_anywhere_is_found_to_a_fraction_of_a_frame() {
        let f = 31;
        let reference = phased(&cycle(f, 0.0), f, 0.0);
        for start in [0.0, 0.013, 0.25, 0.5 + 0.5 / 37.0, 0.9] {
            // 37 input frames starting `start` periods in: sample `f` of the
            // model's phase is at `f - start * F` of the cycle's.
            let found = series_phase(&cycle(37, start), &reference, f);
            let want = (-start * f as f64).rem_euclid(f as f64);
            let d = (found - want).rem_euclid(f as f64);
            assert!(
                d.min(f as f64 - d) < 0.01,
                "start {start}: {found} vs {want}"
            );
        }
    }

    #[test]
    fn a_vector_rolled_a_whole_or_part_frame_rolls_back() {
        let f = 31;
        let x = phased(&cycle(f, 0.0), f, 0.0);
        // Whole frames: exact, and found exactly.
        let rolled = roll(&x, f, 5.0);
        assert_eq!(roll(&rolled, f, -5.0), x);
        let found = best_phase(&rolled, &x, f);
        assert!((found - 26.0).abs() < 1e-9, "{found}");
        assert!(best_phase(&x, &x, f).min(f as f64 - best_phase(&x, &x, f)) < 1e-9);
        // Part of a frame: linear between samples.
        let half = roll(&x, f, 0.5);
        for (i, v) in half.iter().enumerate() {
            let (a, b) = (x[i], x[if i % f == f - 1 { i + 1 - f } else { i + 1 }]);
            assert!((v - 0.5 * (a + b)).abs() < 1e-12);
        }
    }
}
