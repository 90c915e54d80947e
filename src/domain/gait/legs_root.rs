//! Root motion that follows the legs (SPEC section 8): the root's
//! translation over one synthesised cycle derived from its legs, so the
//! stance foot stays where it is in the world and the body moves over it.
//!
//! One forward kinematics pass over the output cycle gives each foot point
//! (ankle and toe, both feet) relative to the root. Per frame, the points
//! carry stance weights: a point at its lowest relative height over the
//! cycle is planted, and the weight falls off as `exp(-excess / tau)` with
//! its height over the lowest point of that frame (`tau` half the contact
//! height, 1.5 cm for a reference leg), so the heel bears the weight at the
//! strike, the toe at push-off and both feet share it in double support.
//! When every point of a frame is higher than [`FLIGHT_HEIGHT_CM`] over its
//! lowest, the body is in flight and the frame carries no weight.
//! - Horizontal: the root's step from one frame to the next is minus the
//!   weighted step of the points relative to the root; flight steps are
//!   bridged linearly between the stance steps around them (the cycle is
//!   circular). The cycle's travel is the sum of the steps.
//! - Height: the root sits so that the lowest point against its floor (the
//!   input cycle's, one more forward kinematics pass) stands on it: no
//!   point goes through the floor, and the stance foot touches it. Bridged
//!   over flight the same way.

use nalgebra::{Matrix3, Vector3};

use crate::domain::bvh::{Axis, Bvh};
use crate::domain::contact::{
    ContactOptions, FeetSpec, Floors, REFERENCE_LEG_CM, ToePoint, find_legs, foot_tracks,
};
use crate::domain::motion::fk::frame_pose;
use crate::domain::motion::{motion_root, root_position_channels};

/// Every foot point this much higher over its lowest (cm for a reference
/// leg) means the body is in flight in that frame.
pub const FLIGHT_HEIGHT_CM: f64 = 15.0;

/// The root's translation over one cycle from its legs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegsRoot {
    /// Per root position channel (frame-row index), its values over the
    /// cycle and its drift per cycle (clip units).
    pub channels: Vec<(usize, Vec<f64>, f64)>,
    /// The root's horizontal travel per cycle (clip units).
    pub travel: f64,
    /// Frames in flight (no foot weighted).
    pub flight_frames: usize,
}

/// Fills the `None` entries of a circular series by linear interpolation
/// between the known neighbours; `None` when nothing is known.
fn bridge(series: &[Option<f64>]) -> Option<Vec<f64>> {
    let n = series.len();
    let known: Vec<usize> = (0..n).filter(|&f| series[f].is_some()).collect();
    let first = *known.first()?;
    let mut out: Vec<f64> = series.iter().map(|v| v.unwrap_or(0.0)).collect();
    for (k, &a) in known.iter().enumerate() {
        let b = known.get(k + 1).copied().unwrap_or(first + n);
        let (va, vb) = (out[a], out[b % n]);
        for g in a + 1..b {
            let u = (g - a) as f64 / (b - a) as f64;
            out[g % n] = va + (vb - va) * u;
        }
    }
    Some(out)
}

/// The root translation of `cycle` (one output cycle, rotations final)
/// from its legs, standing on the floors of `input` (the input cycle);
/// `None` when either has no legs found by `spec`, or no root position.
pub(crate) fn legs_root(input: &Bvh, cycle: &Bvh, spec: &FeetSpec) -> Option<LegsRoot> {
    let input_tracks = foot_tracks(input, spec).ok()?;
    let floors = Floors::common(&[&input_tracks], ContactOptions::default().floor_percentile);
    let legs = find_legs(cycle, spec).ok()?;
    let root = motion_root(cycle);
    let n = cycle.frames;
    if n < 2 {
        return None;
    }
    // The root's parent frame (a static chain above the motion root).
    let parent = cycle.joints[root].parent;
    let mut rel: [[Vec<Vector3<f64>>; 2]; 2] = Default::default();
    let mut parent_frame = (Vector3::zeros(), Matrix3::identity());
    let mut root_world = Vec::with_capacity(n);
    for f in 0..n {
        let pose = frame_pose(cycle, f)?;
        if f == 0
            && let Some(p) = parent
        {
            parent_frame = (Vector3::from(pose.positions[p]), pose.orientations[p]);
        }
        let r = Vector3::from(pose.positions[root]);
        root_world.push(r);
        for (s, leg) in legs.iter().enumerate() {
            let toe = match leg.toe {
                ToePoint::EndSite(j) => pose.end_sites[j].unwrap_or(pose.positions[j]),
                ToePoint::Joint(j) => pose.positions[j],
            };
            rel[s][0].push(Vector3::from(pose.positions[leg.ankle]) - r);
            rel[s][1].push(Vector3::from(toe) - r);
        }
    }
    let scale = input_tracks.leg_length / REFERENCE_LEG_CM;
    let tau = 0.5 * ContactOptions::default().height_cm * scale;
    let flight = FLIGHT_HEIGHT_CM * scale;
    let lowest = rel.each_ref().map(|foot| {
        foot.each_ref()
            .map(|p| p.iter().map(|v| v.y).fold(f64::INFINITY, f64::min))
    });
    // weights[f][s][p]
    let weights: Vec<[[f64; 2]; 2]> = (0..n)
        .map(|f| {
            let excess = [0, 1].map(|s| [0, 1].map(|p| rel[s][p][f].y - lowest[s][p]));
            let least = excess
                .iter()
                .flatten()
                .copied()
                .fold(f64::INFINITY, f64::min);
            if least > flight {
                return [[0.0; 2]; 2];
            }
            excess.map(|e| e.map(|x| (-(x - least) / tau).exp()))
        })
        .collect();
    let flight_frames = weights
        .iter()
        .filter(|w| w.iter().flatten().all(|&x| x == 0.0))
        .count();
    // The points' steps relative to the root, f -> f + 1 (circular).
    let rel_steps: Vec<[[Vector3<f64>; 2]; 2]> = (0..n)
        .map(|f| {
            let g = (f + 1) % n;
            [0, 1].map(|s| [0, 1].map(|p| rel[s][p][g] - rel[s][p][f]))
        })
        .collect();
    // A low point can still be swinging (the heel just before it strikes):
    // a planted point also moves backward under the body at the body's
    // speed. The speed starts as the input's and is refined twice from the
    // steps it gives.
    let sigma = ContactOptions::default().slide_speed_cm_s * scale * cycle.frame_time;
    let mut speed = {
        let (a, b) = (root_world[0], root_world[n - 1]);
        (b - a) / (n - 1) as f64
    };
    let mut steps: [Vec<Option<f64>>; 2] = [vec![None; n], vec![None; n]];
    let mut heights = vec![None; n];
    for _ in 0..3 {
        let mut sum = Vector3::zeros();
        for f in 0..n {
            let g = (f + 1) % n;
            let (mut sx, mut sz, mut sw) = (0.0, 0.0, 0.0);
            let mut stand = f64::NEG_INFINITY;
            for s in 0..2 {
                for p in 0..2 {
                    let d = rel_steps[f][s][p];
                    let world = Vector3::new(d.x + speed.x, 0.0, d.z + speed.z).norm();
                    let w = (weights[f][s][p] + weights[g][s][p]) * (-world / sigma).exp();
                    sx -= w * d.x;
                    sz -= w * d.z;
                    sw += w;
                    // The height: the lowest point (against its floor)
                    // stands on it, so none goes through.
                    if weights[f][s][p] > 0.0 {
                        stand = stand.max(floors.point(s, p) - rel[s][p][f].y);
                    }
                }
            }
            steps[0][f] = (sw > 1e-12).then(|| sx / sw);
            steps[1][f] = (sw > 1e-12).then(|| sz / sw);
            heights[f] = stand.is_finite().then_some(stand);
            if let (Some(x), Some(z)) = (steps[0][f], steps[1][f]) {
                sum += Vector3::new(x, 0.0, z);
            }
        }
        let known = steps[0].iter().filter(|v| v.is_some()).count();
        if known > 0 {
            speed = sum / known as f64;
        }
    }
    let [step_x, step_z] = [bridge(&steps[0])?, bridge(&steps[1])?];
    let height = bridge(&heights)?;
    let start = root_world[0];
    let (mut x, mut z) = (start[0], start[2]);
    let mut world = Vec::with_capacity(n);
    for f in 0..n {
        world.push(Vector3::new(x, height[f], z));
        x += step_x[f];
        z += step_z[f];
    }
    let drift_world = Vector3::new(x - start[0], 0.0, z - start[2]);
    // World back to the root's channels: t = W_parent^T (p - P_parent).
    let (pp, pw) = parent_frame;
    let local: Vec<Vector3<f64>> = world.iter().map(|p| pw.transpose() * (p - pp)).collect();
    let drift_local = pw.transpose() * drift_world;
    let layout = cycle.channel_layout();
    let channels = root_position_channels(cycle)
        .into_iter()
        .map(|c| {
            let a = layout[c].1.axis.index();
            let drift = if layout[c].1.axis == Axis::Y {
                0.0
            } else {
                drift_local[a]
            };
            (c, local.iter().map(|v| v[a]).collect(), drift)
        })
        .collect();
    Some(LegsRoot {
        channels,
        travel: drift_world.x.hypot(drift_world.z),
        flight_frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A treadmill walk scripted by positions (every rotation zero): the
    /// hips stay at (0, 90, 0); each ankle slides back by `stride` over the
    /// `stance` frames of every `period` and swings forward in an arc
    /// (12 high) over the rest; the right foot half a period later; each
    /// toe 8 below and 10 ahead of its ankle.
    fn treadmill(period: usize, stance: usize, stride: f64) -> Bvh {
        let joints = crate::domain::contact::scripted::two_legs();
        let cc = joints.len() * 6;
        let mut values = Vec::new();
        for f in 0..period {
            let mut row = vec![0.0; cc];
            row[1] = 90.0;
            for (base, shift, x) in [(1, 0, 10.0), (5, period / 2, -10.0)] {
                let i = (f + shift) % period;
                let (y, z) = if i < stance {
                    (8.0, 0.5 * stride - stride * i as f64 / stance as f64)
                } else {
                    let u = (i - stance) as f64 / (period - stance) as f64;
                    (
                        8.0 + 12.0 * (std::f64::consts::PI * u).sin(),
                        -0.5 * stride + stride * u,
                    )
                };
                let put = |row: &mut Vec<f64>, j: usize, t: [f64; 3]| {
                    row[j * 6..j * 6 + 3].copy_from_slice(&t);
                };
                put(&mut row, base, [x, 0.0, 0.0]);
                put(&mut row, base + 1, [0.0, -40.0, 0.0]);
                // The ankle's world position: hips + hip + knee + this.
                put(&mut row, base + 2, [0.0, y - 50.0, z]);
                put(&mut row, base + 3, [0.0, -8.0, 10.0]);
            }
            values.extend(row);
        }
        Bvh {
            joints,
            frame_time: 1.0 / 30.0,
            frames: period,
            values,
        }
    }

    #[test]
    fn the_body_travels_what_the_stance_foot_slides_under_it_and_stands_on_the_floor() {
        let (period, stance, stride) = (30, 18, 60.0);
        let clip = treadmill(period, stance, stride);
        let got = legs_root(&clip, &clip, &FeetSpec::default()).expect("legs");
        // The stance foot slides `stride` in `stance` frames: the body
        // moves at that speed for the whole period.
        let want = stride * period as f64 / stance as f64;
        assert!(
            (got.travel - want).abs() < 0.02 * want,
            "travel {} against {want}",
            got.travel
        );
        assert_eq!(got.flight_frames, 0);
        let column = |axis: usize| {
            &got.channels
                .iter()
                .find(|c| c.0 == axis)
                .expect("channel")
                .1
        };
        let (y, z) = (column(1), column(2));
        // Mid-stance of the left foot (frames 4 to 12: the right is in
        // swing): the ankle stays put in the world and the hips stand at
        // 90, the floor (8) plus the leg (82).
        let ankle_z = |f: usize| z[f] + (0.5 * stride - stride * f as f64 / stance as f64);
        for (f, height) in y.iter().enumerate().take(12).skip(4) {
            assert!((ankle_z(f) - ankle_z(4)).abs() < 0.02 * stride, "frame {f}");
            assert!((height - 90.0).abs() < 0.1, "frame {f}: height {height}");
        }
    }

    #[test]
    fn bridging_interpolates_around_the_circle() {
        let s = [None, Some(2.0), None, None, Some(8.0), None];
        // From 8 at frame 4 back round to 2 at frame 1 (7 = 1 + 6) over 3.
        assert_eq!(bridge(&s).unwrap(), vec![4.0, 2.0, 4.0, 6.0, 8.0, 6.0]);
        assert_eq!(bridge(&[None, None]), None);
        assert_eq!(bridge(&[Some(1.0), None]).unwrap(), vec![1.0, 1.0]);
    }
}
