//! Foot locking onto given paths (a retargeted clip's feet following the
//! source's), with the root's height sharing the correction.
//!
//! A stance leg whose ankle the lock moves toward or away from its hip has
//! to change its length, and near full extension (late stance) a small
//! change of length takes a large change of knee bend: 1% of a leg length
//! off a leg at 99.5% of its reach bends the knee about 8 degrees. So the
//! lock runs twice: the first run says where the stance ankles go; the
//! root is then raised or lowered, per frame, by what keeps the corrected
//! legs' hip-to-ankle distances the clip's own ([`root_lift`]), and the
//! second run pins the feet of that clip on the same paths, at the clip's
//! own heights. The legs then turn about their hips by the horizontal
//! correction and hardly bend; they turn as one piece
//! ([`turned_as_one_piece`]), not the shin alone. A swinging foot
//! moves with the root (under 1% of a leg length).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::domain::bvh::Bvh;
use crate::domain::motion::ik::TwoBoneSolution;
use crate::domain::motion::{motion_root, root_position_channels};

use super::detect::foot_tracks_visiting;
use super::lock::{FootLockOptions, FootLockReport, FootPaths, LockedFeet, lock_feet};
use super::{ContactError, FeetSpec, Floors};

/// Below this share of its reach left to full extension, a leg's weight
/// stops growing (a straight leg would weigh without bound).
const STRAIGHT: f64 = 1e-4;

/// The weight (of the legs' kind, see [`root_lift`]) drawing the root back
/// to the clip's height: a leg at 99% of its reach moved by 1.5% of its
/// length weighs as much. Measured on the 175 real walks onto the CMU-like
/// and Mixamo-like skeletons: 0.1 and 0.25 both turn some bone more.
const ROOT_PULL: f64 = 0.15;

/// [`super::foot_lock`] with pins that follow `paths` instead of standing
/// still: where each foot point should go over the ground, up to a
/// constant (one entry per frame; `[side][point][frame]`). A point in
/// contact moves horizontally as its path moves from the contact's first
/// frame and keeps the clip's own height (over the floor); release and
/// everything else is as in [`super::foot_lock`]; the root's height
/// shares the correction (see the module docs). Retargeting passes the
/// source's feet scaled onto the target, so the target's feet move where
/// the source's did instead of the legs bending to hold what the target's
/// other proportions would make of them.
pub fn foot_lock_following(
    bvh: &Bvh,
    spec: &FeetSpec,
    floors: Option<&Floors>,
    cycle_frames: Option<f64>,
    o: &FootLockOptions,
    paths: &FootPaths,
) -> Result<(Bvh, FootLockReport), ContactError> {
    if let Some(found) = paths
        .iter()
        .flatten()
        .map(Vec::len)
        .find(|&n| n != bvh.frames)
    {
        return Err(ContactError::InvalidOption {
            name: "paths",
            reason: format!("{found} frames of foot path for a clip of {}", bvh.frames),
        });
    }
    let mut hips: [Vec<Vector3<f64>>; 2] = Default::default();
    let root = motion_root(bvh);
    let mut root_parent = Vec::with_capacity(bvh.frames);
    let own = foot_tracks_visiting(bvh, spec, |_, legs, pose| {
        for (s, leg) in legs.iter().enumerate() {
            hips[s].push(Vector3::from(pose.positions[leg.hip]));
        }
        root_parent.push(
            bvh.joints[root]
                .parent
                .map_or_else(Matrix3::identity, |p| pose.orientations[p]),
        );
    })?;
    // The heights the feet keep: the clip's own, whatever the root does.
    let mut guided = paths.clone();
    for (side, own_side) in guided.iter_mut().zip(&own.points) {
        for (point, own_point) in side.iter_mut().zip(own_side) {
            for (q, h) in point.iter_mut().zip(own_point) {
                q[1] = h[1];
            }
        }
    }
    // The first lock's kinematics and contacts are the clip's own.
    let LockedFeet {
        bvh: first,
        report,
        placed,
        input_contacts: contacts,
    } = lock_feet(bvh, spec, floors, cycle_frames, o, Some(&guided))?;
    let legs: [LegFrames; 2] = [0, 1].map(|s| LegFrames {
        hip: &hips[s],
        own: &own.points[s][0],
        placed: &placed.points[s][0],
        on: contacts.feet[s].foot(),
    });
    let lift = root_lift(&legs, own.leg_length);
    if lift.iter().all(|&l| l == 0.0) {
        return Ok((first, report));
    }
    let mut settled = bvh.clone();
    let layout = bvh.channel_layout();
    let channels = root_position_channels(bvh);
    for (f, (&l, parent)) in lift.iter().zip(&root_parent).enumerate() {
        let local = parent.transpose() * Vector3::new(0.0, l, 0.0);
        for &c in &channels {
            settled.frame_mut(f)[c] += local[layout[c].1.axis.index()];
        }
    }
    let LockedFeet {
        bvh: out,
        report: second,
        ..
    } = lock_feet(
        &settled,
        spec,
        Some(&report.floors),
        cycle_frames,
        o,
        Some(&guided),
    )?;
    // The measures before are the clip's as it came in.
    Ok((
        out,
        FootLockReport {
            before: report.before,
            ..second
        },
    ))
}

/// `planar` (a [`crate::domain::motion::ik::two_bone_ik`] solution for the chain `hip` - `knee` -
/// `ankle`, world) with the bent leg turned about the hip by the shortest
/// arc onto the same ankle instead of into the plane of hip, target and
/// knee: a nearly straight leg whose ankle moves sideways then turns as
/// one piece, where keeping the knee in that plane would swing the shin
/// alone (about twice the turn). Same bend and reach.
pub(super) fn turned_as_one_piece(
    hip: Vector3<f64>,
    knee: Vector3<f64>,
    ankle: Vector3<f64>,
    planar: TwoBoneSolution,
) -> TwoBoneSolution {
    let bent_ankle = knee + planar.knee_bend * (ankle - knee);
    let hip_turn = UnitQuaternion::rotation_between(&(bent_ankle - hip), &(planar.ankle - hip))
        .unwrap_or(planar.hip_turn);
    TwoBoneSolution {
        knee: hip + hip_turn * (knee - hip),
        ankle: hip + hip_turn * (bent_ankle - hip),
        hip_turn,
        ..planar
    }
}

/// One leg's frames: hip (world), own ankle, ankle where the first lock
/// put it, and the foot's contacts.
struct LegFrames<'a> {
    hip: &'a [Vector3<f64>],
    own: &'a [[f64; 3]],
    placed: &'a [[f64; 3]],
    on: Vec<bool>,
}

/// How far (clip units, + up) to move the root at each frame so the legs
/// keep their own hip-to-ankle distances with the ankles where the first
/// lock put them. Frame by frame: a foot keeps the height offset the root
/// had when its contact began (its pins are set where the root put it),
/// so a leg the lock moved asks for that offset plus the lift that keeps
/// its distance (the hip raised until `(to.y - lift)^2 + level =
/// reach^2`, `level` the squared horizontal distance); it weighs by its correction (share of the leg length) over
/// the square root of the share of its reach left, how sharply a change of
/// length bends it. [`ROOT_PULL`] draws the root back to the clip's
/// height.
fn root_lift(legs: &[LegFrames<'_>; 2], leg_length: f64) -> Vec<f64> {
    let n = legs[0].hip.len();
    let mut out: Vec<f64> = Vec::with_capacity(n);
    let mut base = [0.0; 2];
    for f in 0..n {
        let (mut sum, mut weights) = (0.0, ROOT_PULL);
        for (s, leg) in legs.iter().enumerate() {
            if leg.on[f] && (f == 0 || !leg.on[f - 1]) {
                base[s] = out.last().copied().unwrap_or(0.0);
            }
            let (hip, own, placed) = (
                leg.hip[f],
                Vector3::from(leg.own[f]),
                Vector3::from(leg.placed[f]),
            );
            let moved = (placed - own).norm();
            if moved == 0.0 || leg_length <= 0.0 {
                continue;
            }
            let reach = (own - hip).norm();
            let to = placed - hip;
            let level = to.x * to.x + to.z * to.z;
            if level >= reach * reach {
                continue;
            }
            let lift = to.y + (reach * reach - level).sqrt();
            let left = (1.0 - reach / leg_length).max(STRAIGHT);
            let w = moved / leg_length / left.sqrt();
            sum += w * (base[s] + lift);
            weights += w;
        }
        out.push(sum / weights);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::motion::ik::two_bone_ik;

    fn angle_deg(a: Vector3<f64>, b: Vector3<f64>) -> f64 {
        a.angle(&b).to_degrees()
    }

    #[test]
    fn a_nearly_straight_leg_moved_sideways_turns_as_one_piece() {
        let hip = Vector3::new(0.0, 90.0, 0.0);
        let knee = Vector3::new(0.0, 50.0, 2.0);
        let ankle = Vector3::new(0.0, 10.0, 0.0);
        // 2 cm sideways, at the same distance from the hip.
        let reach: f64 = (ankle - hip).norm();
        let target = hip + Vector3::new(2.0, -(reach * reach - 4.0).sqrt(), 0.0);
        let fallback = Vector3::x();
        let planar = two_bone_ik(hip, knee, ankle, target, fallback, 0.0);
        let one = turned_as_one_piece(hip, knee, ankle, planar.clone());
        assert!((one.ankle - target).norm() < 1e-9);
        assert!(((one.knee - hip).norm() - (knee - hip).norm()).abs() < 1e-9);
        let thigh = angle_deg(knee - hip, one.knee - hip);
        let shin = angle_deg(ankle - knee, one.ankle - one.knee);
        // The leg turns by the angle the ankle moves about the hip.
        let about_hip = angle_deg(ankle - hip, target - hip);
        // (within 1%: the bones lean 3 degrees off the plane of the turn)
        assert!(
            (thigh - about_hip).abs() < 0.01 * about_hip,
            "{thigh} {about_hip}"
        );
        assert!(
            (shin - about_hip).abs() < 0.01 * about_hip,
            "{shin} {about_hip}"
        );
        // Keeping the knee in the plane of hip, target and knee swings the
        // shin alone, by more.
        let planar_shin = angle_deg(ankle - knee, planar.ankle - planar.knee);
        assert!(planar_shin > 1.5 * shin, "{planar_shin} {shin}");
    }

    fn leg<'a>(
        hip: &'a [Vector3<f64>],
        own: &'a [[f64; 3]],
        placed: &'a [[f64; 3]],
    ) -> LegFrames<'a> {
        LegFrames {
            hip,
            own,
            placed,
            on: vec![true; hip.len()],
        }
    }

    #[test]
    fn the_root_lifts_by_what_keeps_a_moved_legs_length_drawn_back_by_the_pull() {
        let hips = [Vector3::new(0.0, 90.0, 0.0); 2];
        // Frame 0 unmoved; frame 1 the ankle pulled 3 toward the hip's
        // vertical: the leg would have to shorten.
        let own = [[0.0, 10.0, -20.0]; 2];
        let placed = [[0.0, 10.0, -20.0], [0.0, 10.0, -17.0]];
        let still = [[0.0, 10.0, 0.0]; 2];
        let legs = [leg(&hips, &own, &placed), leg(&hips, &still, &still)];
        let lift = root_lift(&legs, 85.0);
        assert_eq!(lift[0], 0.0);
        let reach = (80.0f64 * 80.0 + 20.0 * 20.0).sqrt();
        let wanted = -80.0 + (reach * reach - 17.0 * 17.0).sqrt();
        let w = 3.0 / 85.0 / (1.0 - reach / 85.0).max(STRAIGHT).sqrt();
        let expected = w * wanted / (w + ROOT_PULL);
        assert!((lift[1] - expected).abs() < 1e-12, "{} {expected}", lift[1]);
        // It raises the hip, short of the whole lift (the pull).
        assert!(wanted > 0.0 && lift[1] > 0.0 && lift[1] < wanted);
    }
}
