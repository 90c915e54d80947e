//! Euler angles <-> quaternions in each joint's own channel order.
//!
//! Convention (the usual BVH reading): a joint whose rotation channels are
//! listed as `Zrotation Xrotation Yrotation` with values `(a, b, c)` degrees
//! has the local rotation `R = Rz(a) * Rx(b) * Ry(c)`: the product of the
//! axis rotations in the listed order, acting on column vectors expressed in
//! the child's frame (so `Ry(c)` is applied to a child vector first). Axis
//! rotations are right-handed.
//!
//! Every rotation has two Euler triples in a given order,
//! `(a, b, c)` and its twin `(a + 180, 180 - b, c + 180)`, each up to
//! multiples of 360 per angle; [`quat_to_euler`] can return the one nearest
//! to a given triple so a series stays continuous.
//!
//! ```
//! use motionsmith::domain::motion::rotation::{EulerOrder, euler_to_quat, quat_to_euler};
//! let q = euler_to_quat(EulerOrder::Zxy, [30.0, -20.0, 170.0]);
//! let back = quat_to_euler(EulerOrder::Zxy, &q, None);
//! assert!((back[0] - 30.0).abs() < 1e-9 && (back[1] + 20.0).abs() < 1e-9);
//! ```

use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::domain::bvh::{Axis, Bvh, Channel, Joint};

/// One of the six Tait-Bryan orders, named by the order in which the
/// rotation channels are listed in the file (`Zxy` for
/// `Zrotation Xrotation Yrotation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EulerOrder {
    Xyz,
    Xzy,
    Yxz,
    Yzx,
    Zxy,
    Zyx,
}

impl EulerOrder {
    /// All six orders.
    pub const ALL: [EulerOrder; 6] = [
        EulerOrder::Xyz,
        EulerOrder::Xzy,
        EulerOrder::Yxz,
        EulerOrder::Yzx,
        EulerOrder::Zxy,
        EulerOrder::Zyx,
    ];

    /// The three axes in listed order.
    pub fn axes(self) -> [Axis; 3] {
        use Axis::{X, Y, Z};
        match self {
            EulerOrder::Xyz => [X, Y, Z],
            EulerOrder::Xzy => [X, Z, Y],
            EulerOrder::Yxz => [Y, X, Z],
            EulerOrder::Yzx => [Y, Z, X],
            EulerOrder::Zxy => [Z, X, Y],
            EulerOrder::Zyx => [Z, Y, X],
        }
    }

    /// The order whose listed axes are `axes`, if they are three distinct
    /// axes.
    pub fn from_axes(axes: [Axis; 3]) -> Option<EulerOrder> {
        EulerOrder::ALL.into_iter().find(|o| o.axes() == axes)
    }

    /// The order as upper-case letters, e.g. `"ZXY"`.
    pub fn name(self) -> &'static str {
        match self {
            EulerOrder::Xyz => "XYZ",
            EulerOrder::Xzy => "XZY",
            EulerOrder::Yxz => "YXZ",
            EulerOrder::Yzx => "YZX",
            EulerOrder::Zxy => "ZXY",
            EulerOrder::Zyx => "ZYX",
        }
    }

    /// +1 when the listed axes are a cyclic permutation of XYZ, -1 otherwise.
    fn parity(self) -> f64 {
        match self {
            EulerOrder::Xyz | EulerOrder::Yzx | EulerOrder::Zxy => 1.0,
            _ => -1.0,
        }
    }
}

impl std::fmt::Display for EulerOrder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The rotation order of a joint and the positions of its three rotation
/// channels within `joint.channels` (in listed order); `None` unless the
/// joint has exactly three rotation channels on distinct axes.
pub fn joint_rotation_order(joint: &Joint) -> Option<(EulerOrder, [usize; 3])> {
    let mut found = [0usize; 3];
    let mut axes = [Axis::X; 3];
    let mut n = 0;
    for (i, ch) in joint.channels.iter().enumerate() {
        if ch.is_rotation() {
            if n == 3 {
                return None;
            }
            found[n] = i;
            axes[n] = ch.axis;
            n += 1;
        }
    }
    if n != 3 {
        return None;
    }
    EulerOrder::from_axes(axes).map(|o| (o, found))
}

fn axis_unit(axis: Axis) -> Unit<Vector3<f64>> {
    match axis {
        Axis::X => Vector3::x_axis(),
        Axis::Y => Vector3::y_axis(),
        Axis::Z => Vector3::z_axis(),
    }
}

/// The rotation about one axis by `degrees`.
pub fn axis_quat(axis: Axis, degrees: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&axis_unit(axis), degrees.to_radians())
}

/// The rotation of an Euler triple (degrees, in the order's listed order):
/// `R_first * R_second * R_third`.
pub fn euler_to_quat(order: EulerOrder, degrees: [f64; 3]) -> UnitQuaternion<f64> {
    let [a, b, c] = order.axes();
    axis_quat(a, degrees[0]) * axis_quat(b, degrees[1]) * axis_quat(c, degrees[2])
}

/// The Euler triple (degrees, listed order) of a rotation.
///
/// Without `near`, the principal triple: middle angle in [-90, 90], the
/// others in (-180, 180]; at gimbal lock the third angle is 0. With
/// `near`, the equivalent triple (either twin, each angle shifted by
/// multiples of 360) closest to `near` in summed squared degrees, which
/// keeps a frame-by-frame series continuous.
pub fn quat_to_euler(
    order: EulerOrder,
    q: &UnitQuaternion<f64>,
    near: Option<[f64; 3]>,
) -> [f64; 3] {
    let principal = principal_euler(order, q);
    match near {
        None => principal,
        Some(n) => nearest_equivalent(principal, n),
    }
}

/// The twin triple `(a + 180, 180 - b, c + 180)`, the same rotation.
pub fn euler_twin(t: [f64; 3]) -> [f64; 3] {
    [t[0] + 180.0, 180.0 - t[1], t[2] + 180.0]
}

/// Among `t`, its twin and their 360-degree shifts, the triple nearest to
/// `near` (summed squared degrees).
pub fn nearest_equivalent(t: [f64; 3], near: [f64; 3]) -> [f64; 3] {
    let (plain, twin) = shifted_candidates(t, near);
    if twin.1 < plain.1 { twin.0 } else { plain.0 }
}

/// Whether `t`'s twin, moved to its 360-degree branches nearest `near`, is
/// strictly nearer `near` than `t` moved the same way (the choice
/// [`nearest_equivalent`] makes).
pub fn twin_is_nearer(t: [f64; 3], near: [f64; 3]) -> bool {
    let (plain, twin) = shifted_candidates(t, near);
    twin.1 < plain.1
}

/// `t` and its twin, each with every angle on its 360-degree branch nearest
/// `near`, with their summed squared distance (degrees squared) to `near`.
fn shifted_candidates(t: [f64; 3], near: [f64; 3]) -> (([f64; 3], f64), ([f64; 3], f64)) {
    let shift = |x: [f64; 3]| -> [f64; 3] {
        let mut out = x;
        for i in 0..3 {
            out[i] += 360.0 * ((near[i] - x[i]) / 360.0).round();
        }
        out
    };
    let dist = |x: &[f64; 3]| -> f64 { (0..3).map(|i| (x[i] - near[i]).powi(2)).sum() };
    let a = shift(t);
    let b = shift(euler_twin(t));
    ((a, dist(&a)), (b, dist(&b)))
}

fn principal_euler(order: EulerOrder, q: &UnitQuaternion<f64>) -> [f64; 3] {
    let m = q.to_rotation_matrix().into_inner();
    let [ai, aj, ak] = order.axes();
    let (i, j, k) = (ai.index(), aj.index(), ak.index());
    let s = order.parity();
    // For R = Ri(a) Rj(b) Rk(c): R[i][k] = s sin b, R[j][k] = -s sin a cos b,
    // R[k][k] = cos a cos b, R[i][j] = -s cos b sin c, R[i][i] = cos b cos c.
    let sin_b = (s * m[(i, k)]).clamp(-1.0, 1.0);
    let cos_b = m[(i, i)].hypot(m[(i, j)]);
    let b = sin_b.atan2(cos_b);
    let (a, c) = if cos_b > 1e-12 {
        (
            (-s * m[(j, k)]).atan2(m[(k, k)]),
            (-s * m[(i, j)]).atan2(m[(i, i)]),
        )
    } else {
        // Gimbal lock: only a combination of a and c is defined; put it all
        // in a. With c = 0, column j of R is Ri(a) e_j.
        ((s * m[(k, j)]).atan2(m[(j, j)]), 0.0)
    };
    [
        super::wrap_degrees(a.to_degrees()),
        b.to_degrees(),
        super::wrap_degrees(c.to_degrees()),
    ]
}

/// Per frame, the local rotation of joint `joint`: the product of its
/// rotation channels in listed order (identity when it has none). Works for
/// joints with one or two rotation channels too.
pub fn joint_quaternions(bvh: &Bvh, joint: usize) -> Vec<UnitQuaternion<f64>> {
    let Some(j) = bvh.joints.get(joint) else {
        return Vec::new();
    };
    let first = bvh.channel_offsets()[joint];
    let last = first + j.channels.len();
    (0..bvh.frames)
        .map(|f| channels_rotation(&j.channels, &bvh.frame(f)[first..last]))
        .collect()
}

/// A joint's local rotation from its channel values (degrees), in the
/// joint's own channel order: BVH composes the listed rotations left to
/// right; position channels are skipped.
pub fn channels_rotation(channels: &[Channel], values: &[f64]) -> UnitQuaternion<f64> {
    channels
        .iter()
        .zip(values)
        .filter(|(c, _)| c.is_rotation())
        .fold(UnitQuaternion::identity(), |acc, (c, &v)| {
            acc * axis_quat(c.axis, v)
        })
}

/// The angle (degrees, in [0, 180]) of the rotation taking `a` to `b`;
/// `q` and `-q` count as the same rotation.
pub fn rotation_distance_deg(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn angle() -> impl Strategy<Value = f64> {
        -180.0f64..180.0
    }

    proptest! {
        #[test]
        fn euler_to_quat_to_euler_gives_the_same_rotation_in_every_order(
            a in -720.0f64..720.0, b in -720.0f64..720.0, c in -720.0f64..720.0, o in 0usize..6
        ) {
            let order = EulerOrder::ALL[o];
            let q = euler_to_quat(order, [a, b, c]);
            let t = quat_to_euler(order, &q, None);
            let back = euler_to_quat(order, t);
            prop_assert!(rotation_distance_deg(&q, &back) < 1e-9);
            prop_assert!((-90.0..=90.0).contains(&t[1]));
        }

        #[test]
        fn triples_away_from_gimbal_lock_come_back_exactly(
            a in angle(), b in -85.0f64..85.0, c in angle(), o in 0usize..6
        ) {
            let order = EulerOrder::ALL[o];
            let t = quat_to_euler(order, &euler_to_quat(order, [a, b, c]), None);
            for (x, y) in t.iter().zip([a, b, c]) {
                prop_assert!((super::super::wrap_degrees(x - y)).abs() < 1e-9, "{t:?} vs {a} {b} {c}");
            }
        }

        #[test]
        fn near_recovers_the_twin_and_the_branch_it_is_asked_for(
            a in angle(), b in -85.0f64..85.0, c in angle(), o in 0usize..6,
            ka in -2i32..3, kb in -2i32..3, kc in -2i32..3, twin in any::<bool>()
        ) {
            let order = EulerOrder::ALL[o];
            let mut want = [a, b, c];
            if twin {
                want = euler_twin(want);
            }
            want[0] += 360.0 * ka as f64;
            want[1] += 360.0 * kb as f64;
            want[2] += 360.0 * kc as f64;
            let q = euler_to_quat(order, [a, b, c]);
            let near = [want[0] + 7.0, want[1] - 5.0, want[2] + 3.0];
            let got = quat_to_euler(order, &q, Some(near));
            for i in 0..3 {
                prop_assert!((got[i] - want[i]).abs() < 1e-8, "{got:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn gimbal_lock_triples_still_give_the_rotation() {
        for order in EulerOrder::ALL {
            for b in [90.0, -90.0] {
                let q = euler_to_quat(order, [37.0, b, -21.0]);
                let t = quat_to_euler(order, &q, None);
                assert!(rotation_distance_deg(&q, &euler_to_quat(order, t)) < 1e-6);
                assert_eq!(t[2], 0.0);
            }
        }
    }

    #[test]
    fn listed_order_is_applied_first_axis_outermost() {
        // Rz(90) * Rx(90) maps the child's y axis to Rz(90) * z = z, and the
        // child's z axis to Rz(90) * (-y) = x.
        let q = euler_to_quat(EulerOrder::Zxy, [90.0, 90.0, 0.0]);
        let y = q * Vector3::y();
        let z = q * Vector3::z();
        assert!((y - Vector3::z()).norm() < 1e-12, "{y:?}");
        assert!((z - Vector3::x()).norm() < 1e-12, "{z:?}");
    }

    #[test]
    fn joint_rotation_order_reads_channel_positions() {
        let joint = Joint {
            name: "Hips".into(),
            parent: None,
            offset: [0.0; 3],
            channels: Channel::POSITION_THEN_ZXY_ROTATION.to_vec(),
            end_site: None,
        };
        assert_eq!(
            joint_rotation_order(&joint),
            Some((EulerOrder::Zxy, [3, 4, 5]))
        );
        let only_two = Joint {
            channels: vec![Channel::Z_ROTATION, Channel::X_ROTATION],
            ..joint
        };
        assert_eq!(joint_rotation_order(&only_two), None);
    }

    #[test]
    fn channels_rotation_composes_channels_in_file_order() {
        let q = channels_rotation(&[Channel::Z_ROTATION, Channel::X_ROTATION], &[90.0, 90.0]);
        // R = Rz(90) Rx(90): the y axis goes to z under Rx, z stays under Rz.
        let v = q * Vector3::y();
        assert!((v - Vector3::z()).norm() < 1e-12);
        let v = q * Vector3::x();
        assert!((v - Vector3::y()).norm() < 1e-12);
    }
}
