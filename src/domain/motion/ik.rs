//! Analytic two-bone inverse kinematics (hip-knee-ankle, shoulder-elbow-
//! wrist).
//!
//! Conventions: positions are world positions in the clip's length unit;
//! the chain's first joint sits at `root`, its middle joint is a hinge, and
//! the end joint is to land on `target`. In the first joint's own frame the
//! upper bone points along `bone_axis` (the direction of the middle joint's
//! offset), and the lower bone points the same way in the middle joint's
//! frame (as BVH legs and arms are built). The middle joint's rotation is a
//! right-handed turn of `bend_deg` degrees (>= 0) about its local
//! `hinge_axis`, which must be perpendicular to `bone_axis`. The middle
//! joint ends up on the side of `pole` (for a leg: the knee in front).
//!
//! ```
//! use motionsmith::domain::motion::ik::{TwoBoneChain, two_bone_ik};
//! use nalgebra::Vector3;
//! let leg = TwoBoneChain {
//!     upper_len: 40.0,
//!     lower_len: 40.0,
//!     bone_axis: Vector3::new(0.0, -1.0, 0.0),
//!     hinge_axis: Vector3::new(1.0, 0.0, 0.0),
//! };
//! let hip = Vector3::new(0.0, 80.0, 0.0);
//! let ankle = Vector3::new(0.0, 10.0, 20.0);
//! let pose = two_bone_ik(&leg, &hip, &ankle, &Vector3::z()).unwrap();
//! let knee = hip + pose.upper * Vector3::new(0.0, -40.0, 0.0);
//! assert!((knee - pose.knee).norm() < 1e-9);
//! assert!(knee.z > 10.0, "the knee bends towards the pole");
//! ```

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// The fixed geometry of a two-bone chain (lengths in the clip's unit,
/// axes in the bones' own frames; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoBoneChain {
    /// First joint to middle joint.
    pub upper_len: f64,
    /// Middle joint to end joint.
    pub lower_len: f64,
    /// Direction of both bones in their own frames (normalised here).
    pub bone_axis: Vector3<f64>,
    /// The middle joint's hinge axis in its own frame, perpendicular to
    /// `bone_axis` (normalised here).
    pub hinge_axis: Vector3<f64>,
}

/// A solved chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoBonePose {
    /// World orientation of the first joint (local to world).
    pub upper: Rotation3<f64>,
    /// The middle joint's turn about its hinge axis, degrees in [0, 180).
    pub bend_deg: f64,
    /// World position of the middle joint.
    pub knee: Vector3<f64>,
}

/// Solves `chain` from `root` to `target` with the middle joint towards
/// `pole` (any vector not parallel to `target - root`). `None` when the
/// target is out of reach (farther than the two bones, nearer than their
/// difference), the pole is parallel to the chain, or the input is not
/// finite; then there is no pose to give, and the caller decides.
pub fn two_bone_ik(
    chain: &TwoBoneChain,
    root: &Vector3<f64>,
    target: &Vector3<f64>,
    pole: &Vector3<f64>,
) -> Option<TwoBonePose> {
    let (l1, l2) = (chain.upper_len, chain.lower_len);
    let to_target = target - root;
    let d = to_target.norm();
    if !(d.is_finite() && l1 > 0.0 && l2 > 0.0) || d > l1 + l2 || d < (l1 - l2).abs() || d == 0.0 {
        return None;
    }
    let along = to_target / d;
    let side = Unit::try_new(pole - along * pole.dot(&along), 1e-12)?;
    // Law of cosines: the angle at the first joint, and the bend at the
    // middle one (pi minus its interior angle).
    let cos_hip = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)).clamp(-1.0, 1.0);
    let cos_inner = ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let bend = std::f64::consts::PI - cos_inner.acos();
    let knee = root + l1 * (cos_hip * along + cos_hip.acos().sin() * side.into_inner());
    let upper_dir = (knee - root) / l1;
    let lower_dir = (target - knee) / l2;
    // The lower bone turns away from the pole; when the chain is straight
    // that direction is minus the pole's.
    let turned = Unit::try_new(lower_dir - upper_dir * lower_dir.dot(&upper_dir), 1e-9)
        .map(Unit::into_inner)
        .unwrap_or_else(|| -(side.into_inner() - upper_dir * side.dot(&upper_dir)).normalize());
    let hinge_world = upper_dir.cross(&turned);
    let b = Unit::try_new(chain.bone_axis, 1e-12)?.into_inner();
    let h = Unit::try_new(chain.hinge_axis, 1e-12)?.into_inner();
    if b.dot(&h).abs() > 1e-9 {
        return None;
    }
    let local = Matrix3::from_columns(&[b, h, b.cross(&h)]);
    let world = Matrix3::from_columns(&[upper_dir, hinge_world, upper_dir.cross(&hinge_world)]);
    Some(TwoBonePose {
        upper: Rotation3::from_matrix_unchecked(world * local.transpose()),
        bend_deg: bend.to_degrees(),
        knee,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg(bone: Vector3<f64>, hinge: Vector3<f64>) -> TwoBoneChain {
        TwoBoneChain {
            upper_len: 39.0,
            lower_len: 41.0,
            bone_axis: bone,
            hinge_axis: hinge,
        }
    }

    /// Forward kinematics of the solved chain: where the end joint lands.
    fn end_of(chain: &TwoBoneChain, root: &Vector3<f64>, pose: &TwoBonePose) -> Vector3<f64> {
        let b = chain.bone_axis.normalize();
        let hinge = Rotation3::from_axis_angle(
            &Unit::new_normalize(chain.hinge_axis),
            pose.bend_deg.to_radians(),
        );
        let knee = root + pose.upper * (b * chain.upper_len);
        knee + pose.upper * hinge * (b * chain.lower_len)
    }

    #[test]
    fn the_end_joint_lands_on_the_target_for_several_bone_and_hinge_axes() {
        let root = Vector3::new(3.0, 88.0, -2.0);
        let chains = [
            leg(Vector3::x(), Vector3::y()),
            leg(-Vector3::x(), Vector3::y()),
            leg(-Vector3::y(), Vector3::x()),
            leg(Vector3::new(0.0, 0.0, 2.0), -Vector3::x()),
        ];
        let targets = [
            Vector3::new(5.0, 20.0, 25.0),
            Vector3::new(2.0, 20.0, -30.0),
            Vector3::new(6.0, 60.0, 10.0),
            Vector3::new(3.0, 8.5, -2.0),
        ];
        for chain in &chains {
            for target in &targets {
                let pose = two_bone_ik(chain, &root, target, &Vector3::z()).unwrap();
                assert!((end_of(chain, &root, &pose) - target).norm() < 1e-9);
                assert!((pose.upper.matrix().determinant() - 1.0).abs() < 1e-12);
                assert!(pose.bend_deg >= 0.0 && pose.bend_deg < 180.0);
                assert!(pose.knee.z > root.z.min(target.z), "knee towards the pole");
            }
        }
    }

    #[test]
    fn the_bend_follows_the_law_of_cosines() {
        let chain = leg(-Vector3::y(), Vector3::x());
        let root = Vector3::zeros();
        // 39-41-d triangle with a right angle at the knee: d = sqrt(39^2 + 41^2).
        let d = (39.0f64.powi(2) + 41.0f64.powi(2)).sqrt();
        let pose = two_bone_ik(&chain, &root, &Vector3::new(0.0, -d, 0.0), &Vector3::z()).unwrap();
        assert!((pose.bend_deg - 90.0).abs() < 1e-9);
        let straight =
            two_bone_ik(&chain, &root, &Vector3::new(0.0, -80.0, 0.0), &Vector3::z()).unwrap();
        assert!(straight.bend_deg.abs() < 1e-6);
        assert!((end_of(&chain, &root, &straight) - Vector3::new(0.0, -80.0, 0.0)).norm() < 1e-6);
    }

    #[test]
    fn unreachable_targets_and_parallel_poles_give_none() {
        let chain = leg(-Vector3::y(), Vector3::x());
        let root = Vector3::zeros();
        let far = Vector3::new(0.0, -80.5, 0.0);
        assert!(two_bone_ik(&chain, &root, &far, &Vector3::z()).is_none());
        let near = Vector3::new(0.0, -1.0, 0.0);
        assert!(two_bone_ik(&chain, &root, &near, &Vector3::z()).is_none());
        let down = Vector3::new(0.0, -60.0, 0.0);
        assert!(two_bone_ik(&chain, &root, &down, &Vector3::y()).is_none());
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert!(two_bone_ik(&chain, &root, &nan, &Vector3::z()).is_none());
        let skew = leg(-Vector3::y(), Vector3::new(1.0, 1.0, 0.0));
        assert!(two_bone_ik(&skew, &root, &down, &Vector3::z()).is_none());
    }
}
