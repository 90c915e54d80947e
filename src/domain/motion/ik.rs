//! Analytic two-bone inverse kinematics for a hip - knee - ankle chain (or
//! shoulder - elbow - wrist), turning a pose the chain already has.
//!
//! The knee bends about its own hinge (the normal of the hip-knee-ankle
//! triangle) until the hip-to-ankle distance is the target's, then the
//! whole leg turns about the hip so the ankle lies on the target and the
//! knee lies in the pole plane: the plane through the hip, the target and
//! the knee's current position, on the knee's current side. Positions are
//! in any one length unit; no iteration, no forward kinematics.
//!
//! The foot lock turns a captured leg with it; the synthetic walker builds
//! its legs by turning a nominal leg whose knee points where it wants the
//! knee (ahead), so both use this one solver.
//!
//! ```
//! use motionsmith::domain::motion::ik::{SOFT_REACH, two_bone_ik};
//! use nalgebra::Vector3;
//! let hip = Vector3::new(0.0, 90.0, 0.0);
//! let knee = Vector3::new(0.0, 50.0, 5.0);
//! let ankle = Vector3::new(0.0, 10.0, 0.0);
//! let target = Vector3::new(3.0, 15.0, 12.0);
//! let exact = two_bone_ik(hip, knee, ankle, target, Vector3::x(), 0.0);
//! assert!(exact.reached && (exact.ankle - target).norm() < 1e-9);
//! // The bones keep their lengths.
//! assert!(((exact.knee - hip).norm() - (knee - hip).norm()).abs() < 1e-9);
//! let soft = two_bone_ik(hip, knee, ankle, target, Vector3::x(), SOFT_REACH);
//! assert!((soft.ankle - target).norm() < 1e-9, "far from full extension both agree");
//! ```

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

/// Below this length (in the chain's unit, relative to the leg) a vector
/// has no usable direction.
const DEGENERATE: f64 = 1e-9;

/// The share of the leg's length (hip to knee to ankle) over which the foot
/// lock approaches a target nearly out of reach softly: the ankle stops
/// short of such a target by at most 0.37 of it (0.3 cm on an 80 cm leg).
pub const SOFT_REACH: f64 = 0.01;

/// Below this sine of the angle between hip -> knee and hip -> target the
/// pole plane fades into the current hinge (about 1 degree).
const POLE_FADE_SINE: f64 = 0.02;

/// The rotations that move a leg's ankle onto a target.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoBoneSolution {
    /// World rotation about the knee, applied first: bends the lower leg.
    pub knee_bend: UnitQuaternion<f64>,
    /// World rotation about the hip, applied after the bend: turns the
    /// whole leg.
    pub hip_turn: UnitQuaternion<f64>,
    /// The knee's new world position.
    pub knee: Vector3<f64>,
    /// The ankle's new world position: the target when it is reachable
    /// (a little short of it near full extension), else the point of a
    /// straight leg pointing at it.
    pub ankle: Vector3<f64>,
    /// The target was within the leg's reach.
    pub reached: bool,
}

/// The orthonormal frame whose first axis is `along` and whose second lies
/// in the plane of `along` and `toward`, on `toward`'s side; `None` when
/// either is degenerate or they are parallel.
fn frame(along: &Vector3<f64>, toward: &Vector3<f64>, scale: f64) -> Option<Matrix3<f64>> {
    let e1 = along.try_normalize(DEGENERATE * scale)?;
    let e2 = (toward - e1 * e1.dot(toward)).try_normalize(DEGENERATE * scale)?;
    Some(Matrix3::from_columns(&[e1, e2, e1.cross(&e2)]))
}

fn rotation_of(m: Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Moves the ankle of the chain `hip` - `knee` - `ankle` (world positions)
/// onto `target`. `hinge_fallback` is the knee's bend axis (world) to use
/// when the leg is exactly straight and has no triangle to take it from.
///
/// A target farther than the two bones reach straightens the leg toward
/// it; one nearer than their difference folds the knee as far as the bones
/// allow; one within `soft_reach` (a share of the leg's length, e.g.
/// [`SOFT_REACH`]; 0 for none) of full extension is approached softly (the
/// ankle stops a little short). The knee keeps its bending sense (it never
/// inverts).
pub fn two_bone_ik(
    hip: Vector3<f64>,
    knee: Vector3<f64>,
    ankle: Vector3<f64>,
    target: Vector3<f64>,
    hinge_fallback: Vector3<f64>,
    soft_reach: f64,
) -> TwoBoneSolution {
    let upper = knee - hip;
    let lower = ankle - knee;
    let (l1, l2) = (upper.norm(), lower.norm());
    let scale = (l1 + l2).max(f64::MIN_POSITIVE);
    let to_target = target - hip;
    let wanted = to_target.norm();
    let longest = l1 + l2;
    let shortest = (l1 - l2).abs();
    let reached = wanted <= longest && wanted >= shortest;
    // Soft reach: over the last `soft_reach` of the leg's length the ankle
    // approaches full extension exponentially instead of snapping the knee
    // straight (the knee angle's rate is unbounded as the leg straightens).
    // A leg already in that zone starts it where it is, so the unchanged
    // target stays reached exactly.
    let soft_start = (longest * (1.0 - soft_reach.clamp(0.0, 1.0))).max((ankle - hip).norm());
    let soft = longest - soft_start;
    let distance = if wanted > soft_start && soft > 0.0 {
        soft_start + soft * (1.0 - (-(wanted - soft_start) / soft).exp())
    } else {
        wanted
    };
    let distance = distance.clamp(shortest, longest);

    // The knee's interior angle now and for the wanted distance (law of
    // cosines); the bend turns the lower leg about the triangle's normal.
    let to_hip = -upper;
    let interior = |d: f64| {
        let c = if l1 * l2 > 0.0 {
            (l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2)
        } else {
            1.0
        };
        c.clamp(-1.0, 1.0).acos()
    };
    let now = to_hip.angle(&lower);
    let hinge = to_hip
        .cross(&lower)
        .try_normalize(DEGENERATE * scale * scale)
        .or_else(|| hinge_fallback.try_normalize(DEGENERATE))
        .unwrap_or_else(Vector3::x);
    let knee_bend = UnitQuaternion::from_axis_angle(
        &Unit::new_unchecked(hinge),
        interior(distance) - if l1 * l2 > 0.0 { now } else { 0.0 },
    );
    let bent_ankle = knee + knee_bend * lower;

    // Turn the bent leg about the hip so hip -> ankle lies along hip ->
    // target and the knee's hinge is normal to the pole plane (hip, target,
    // current knee). The frames are built from the leg axis and the hinge,
    // which stays perpendicular to the axis even for a straight leg. Where
    // the current knee is nearly on the hip-target line the pole plane is
    // ill-defined, so its normal gives way, continuously, to the current
    // hinge.
    let goal_axis = if wanted > DEGENERATE * scale {
        to_target
    } else {
        bent_ankle - hip
    };
    // The knee bends the way it bends now: the pole plane's normal takes
    // the current hinge's sense, so a target passing in front of the knee
    // does not invert it.
    let pole_normal = goal_axis.cross(&upper);
    let pole_normal = if pole_normal.dot(&hinge) < 0.0 {
        -pole_normal
    } else {
        pole_normal
    };
    let pole_sine = pole_normal.norm() / (goal_axis.norm() * l1).max(f64::MIN_POSITIVE);
    let weight = (pole_sine / POLE_FADE_SINE).clamp(0.0, 1.0);
    let kept = hinge
        - goal_axis * (goal_axis.dot(&hinge) / goal_axis.norm_squared().max(f64::MIN_POSITIVE));
    let wanted_hinge = pole_normal.try_normalize(f64::MIN_POSITIVE).unwrap_or(kept) * weight
        + kept.try_normalize(f64::MIN_POSITIVE).unwrap_or(kept) * (1.0 - weight);
    let from = frame(&(bent_ankle - hip), &hinge, scale);
    let onto = frame(&goal_axis, &wanted_hinge, scale);
    let hip_turn = match (from, onto) {
        (Some(a), Some(b)) => rotation_of(b * a.transpose()),
        _ => UnitQuaternion::rotation_between(&(bent_ankle - hip), &goal_axis)
            .unwrap_or_else(UnitQuaternion::identity),
    };
    TwoBoneSolution {
        knee: hip + hip_turn * upper,
        ankle: hip + hip_turn * (bent_ankle - hip),
        knee_bend,
        hip_turn,
        reached,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    /// A leg bent forward: hip at 90, knee 40 below and 5 ahead, ankle 40
    /// below the knee and 5 behind.
    fn leg() -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let hip = v(10.0, 90.0, 0.0);
        let knee = hip + v(0.0, -40.0, 5.0).normalize() * 42.0;
        let ankle = knee + v(0.0, -40.0, -5.0).normalize() * 40.0;
        (hip, knee, ankle)
    }

    /// Signed distance of `p` from the plane through `a`, `b`, `c`.
    fn off_plane(p: Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> f64 {
        (b - a).cross(&(c - a)).normalize().dot(&(p - a))
    }

    #[test]
    fn a_reachable_target_is_reached_with_the_bones_kept() {
        let (hip, knee, ankle) = leg();
        for target in [
            ankle + v(0.0, 3.0, 6.0),
            ankle + v(4.0, 6.0, -8.0),
            ankle + v(-2.0, 20.0, 10.0),
        ] {
            let s = two_bone_ik(hip, knee, ankle, target, Vector3::x(), SOFT_REACH);
            assert!(s.reached);
            assert!((s.ankle - target).norm() < 1e-9, "{:?}", s.ankle - target);
            assert!(((s.knee - hip).norm() - 42.0).abs() < 1e-9);
            assert!(((s.ankle - s.knee).norm() - 40.0).abs() < 1e-9);
            // The rotations move the chain as stated: the knee by the hip
            // turn, the ankle by the bend then the turn.
            let k = hip + s.hip_turn * (knee - hip);
            let a = hip + s.hip_turn * (knee + s.knee_bend * (ankle - knee) - hip);
            assert!((k - s.knee).norm() < 1e-9 && (a - s.ankle).norm() < 1e-9);
        }
    }

    #[test]
    fn an_unchanged_target_leaves_the_leg_as_it_is() {
        let (hip, knee, ankle) = leg();
        let s = two_bone_ik(hip, knee, ankle, ankle, Vector3::x(), SOFT_REACH);
        assert!(s.knee_bend.angle() < 1e-9 && s.hip_turn.angle() < 1e-9);
        assert!((s.knee - knee).norm() < 1e-9);
    }

    #[test]
    fn a_target_out_of_reach_straightens_the_leg_toward_it() {
        let (hip, knee, ankle) = leg();
        let target = hip + v(0.0, -100.0, 30.0);
        let s = two_bone_ik(hip, knee, ankle, target, Vector3::x(), SOFT_REACH);
        assert!(!s.reached);
        assert!(((s.ankle - hip).norm() - 82.0).abs() < 1e-9);
        let dir = (target - hip).normalize();
        assert!(((s.ankle - hip).normalize() - dir).norm() < 1e-9);
        assert!(((s.knee - hip).normalize() - dir).norm() < 1e-6);
        // Too near: the knee folds as far as the bones allow (2 apart).
        let s = two_bone_ik(
            hip,
            knee,
            ankle,
            hip + v(0.0, -0.5, 0.0),
            Vector3::x(),
            SOFT_REACH,
        );
        assert!(!s.reached);
        assert!(((s.ankle - hip).norm() - 2.0).abs() < 1e-9);
    }

    #[test]
    fn near_full_extension_the_knee_straightens_softly() {
        let (hip, knee, ankle) = leg();
        let dir = (ankle - hip).normalize();
        let interior = |s: &TwoBoneSolution| (hip - s.knee).angle(&(s.ankle - s.knee));
        let mut steps = Vec::new();
        let mut last = None;
        // From 78 to 88 in 0.05 steps: through the reach limit (82).
        for i in 0..200 {
            let s = two_bone_ik(
                hip,
                knee,
                ankle,
                hip + dir * (78.0 + 0.05 * i as f64),
                Vector3::x(),
                SOFT_REACH,
            );
            let a = interior(&s);
            if let Some(b) = last {
                steps.push(f64::abs(a - b).to_degrees());
            }
            last = Some(a);
        }
        // A hard clamp straightens the knee by about 4 degrees in the last
        // 0.05 before the limit.
        let worst = steps.iter().copied().fold(0.0, f64::max);
        assert!(worst < 1.0, "{worst}");
        // Within the soft zone the ankle stops short by at most 0.37 of it.
        let s = two_bone_ik(hip, knee, ankle, hip + dir * 82.0, Vector3::x(), SOFT_REACH);
        assert!(
            (s.ankle - hip).norm() > 82.0 - 0.37 * 0.82,
            "{}",
            (s.ankle - hip).norm()
        );
    }

    #[test]
    fn without_a_soft_reach_a_target_near_full_extension_is_reached_exactly() {
        let (hip, knee, ankle) = leg();
        let dir = (ankle - hip).normalize();
        // The soft zone is the last 1% of the 82 long leg: from 81.18.
        for reach in [81.5, 81.9, 81.99, 82.0] {
            let target = hip + dir * reach;
            let s = two_bone_ik(hip, knee, ankle, target, Vector3::x(), 0.0);
            assert!(s.reached && (s.ankle - target).norm() < 1e-6, "{reach}");
            let soft = two_bone_ik(hip, knee, ankle, target, Vector3::x(), SOFT_REACH);
            assert!(
                (soft.ankle - hip).norm() < reach - 1e-6,
                "{reach}: soft stops short"
            );
        }
    }

    #[test]
    fn the_knee_stays_in_the_pole_plane_bending_its_own_way() {
        let (hip, knee, ankle) = leg();
        let hinge = |k: Vector3<f64>, a: Vector3<f64>| (hip - k).cross(&(a - k));
        for target in [
            ankle + v(6.0, 2.0, 3.0),
            ankle + v(-5.0, 8.0, -6.0),
            ankle + v(3.0, 5.0, 12.0),
        ] {
            let s = two_bone_ik(hip, knee, ankle, target, Vector3::x(), SOFT_REACH);
            assert!(s.reached);
            assert!(off_plane(s.knee, hip, target, knee).abs() < 1e-9);
            // The pole plane's normal: the new hinge turns the same way
            // about it as the old one.
            let normal = (target - hip).cross(&(knee - hip));
            let old = hinge(knee, ankle).dot(&normal).signum();
            assert!(hinge(s.knee, s.ankle).dot(&normal) * old > 0.0);
        }
    }

    #[test]
    fn the_knee_never_inverts_as_the_target_comes_near_and_goes_far() {
        let (hip, knee, ankle) = leg();
        let hinge = |k: Vector3<f64>, a: Vector3<f64>| (hip - k).cross(&(a - k));
        let sense = hinge(knee, ankle);
        for i in 0..=40 {
            // From folded (10 below the hip) to beyond reach (90 below).
            let target = hip + v(0.0, -10.0 - 2.0 * i as f64, 4.0);
            let s = two_bone_ik(hip, knee, ankle, target, Vector3::x(), SOFT_REACH);
            let h = hinge(s.knee, s.ankle);
            // A straight leg has no bend to invert.
            assert!(h.norm() < 1e-6 || h.dot(&sense) > 0.0, "step {i}");
        }
    }

    #[test]
    fn a_straight_leg_bends_about_the_fallback_hinge() {
        let hip = v(0.0, 90.0, 0.0);
        let knee = v(0.0, 50.0, 0.0);
        let ankle = v(0.0, 10.0, 0.0);
        let target = v(0.0, 20.0, 0.0);
        let s = two_bone_ik(hip, knee, ankle, target, Vector3::x(), SOFT_REACH);
        assert!(s.reached && (s.ankle - target).norm() < 1e-9);
        // Bent about X: the knee leaves the Y axis in the YZ plane.
        assert!(s.knee.x.abs() < 1e-9 && s.knee.z.abs() > 1.0);
    }
}
