//! Mirror a clip left for right: the motion reflected across a vertical
//! world plane, with each left joint doing what its right partner did and
//! the other way round, on the clip's own skeleton.
//!
//! With `M` the reflection (a world axis negated), a joint `j` mirrored
//! onto its partner `j'` gets the world orientation `M G_j M S_j`, where
//! `S_j` is a constant half turn (or none) that maps the partner's local
//! frame onto the reflected one. Symmetric rigs have `S = I` everywhere;
//! rigs whose right-side bones point the other way along their local axis
//! (the Bandai Namco files: `UpperArm_L` has its child at `+x`, `UpperArm_R`
//! at `-x`) need half turns, found from the child offsets. The local
//! rotation of `j'` is then `S_p M R_j M S_j` (`p` the parent) and its local
//! translation `S_p M t_j`. Where `S_p = S_j` this is a conjugation by a
//! diagonal reflection, which negates some of the Euler angles exactly
//! (so mirroring twice gives the clip back bit for bit); elsewhere the half
//! turn negates the angles after its axis and adds 180 degrees to the one
//! about it (exact too, to rounding). Only a pair whose joints list their
//! rotations in different orders goes through quaternions, written back
//! in the target's own order, each frame's triple nearest the previous.
//!
//! ```
//! use motionsmith::domain::mirror::{MirrorOptions, mirror};
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let walk = walker(&WalkerParams { frames: 32, ..WalkerParams::default() }).unwrap();
//! let (mirrored, report) = mirror(&walk, &MirrorOptions::default()).unwrap();
//! assert!(!report.pairs.is_empty());
//! let (back, _) = mirror(&mirrored, &MirrorOptions::default()).unwrap();
//! // The Bandai-like rig's half turns round a little: 1e-9 degrees at most.
//! let worst = back.values.iter().zip(&walk.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
//! assert!(worst < 1e-9, "{worst}");
//! ```

mod pairs;
#[cfg(test)]
mod tests;

pub use pairs::pairs_by_name;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::domain::bvh::{Axis, Bvh, ChannelKind};
use crate::domain::motion::rotation::{euler_to_quat, joint_rotation_order, quat_to_euler};
use crate::domain::motion::{frame_pose, local_translation, wrap_degrees};

/// Largest difference (degrees, mean over a joint's children) between the
/// best half turn and another that still counts as fitting as well: the
/// Bandai offsets are symmetric to about one degree.
pub const FRAME_FIT_TOLERANCE_DEG: f64 = 2.0;

/// Frames looked at (evenly spread) when finding the sideways axis.
const SIDEWAYS_SAMPLE_FRAMES: usize = 200;

/// Settings of [`mirror`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MirrorOptions {
    /// Left/right pairs of joint names; default: found by name
    /// ([`pairs_by_name`]).
    pub pairs: Option<Vec<(String, String)>>,
    /// The world axis negated by the reflection (the normal of the mirror
    /// plane); default: the horizontal axis (X or Z, Y up) nearest the
    /// mean left-to-right direction of the pairs over the clip.
    pub axis: Option<Axis>,
}

/// What [`mirror`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct MirrorReport {
    /// The pairs swapped, `(left, right)` as given, else as named.
    pub pairs: Vec<(String, String)>,
    /// Joints mirrored onto themselves (the body's middle).
    pub unpaired: Vec<String>,
    /// Joints without a partner under a paired parent (a finger named on
    /// one side only): there is no joint to move them to, so their
    /// channels are kept as they are.
    pub unmatched: Vec<String>,
    /// The world axis negated.
    pub axis: Axis,
    /// The mean left-to-right direction found (unit vector, world), when
    /// the axis was not given.
    pub sideways: Option<[f64; 3]>,
    /// Joints whose frame needed a half turn to meet its partner's.
    pub turned_frames: Vec<String>,
}

/// Why a clip could not be mirrored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MirrorError {
    #[error("no joint is named `{name}`")]
    UnknownJoint { name: String },
    #[error("joint `{name}` is in more than one pair (or paired with itself)")]
    PairedTwice { name: String },
    #[error(
        "`{left}` and `{right}` cannot be swapped: their parents are no mirror pair of each other"
    )]
    ParentsDiffer { left: String, right: String },
    #[error(
        "`{left}` and `{right}` have different rotation channels and are not both \
         three-axis rotations"
    )]
    ChannelsDiffer { left: String, right: String },
    #[error("no left/right pairs were found, so the sideways axis is unknown: give `axis`")]
    NoSideways,
}

/// A diagonal 3x3 matrix, by its diagonal (every entry +1 or -1).
type Diagonal = [f64; 3];

const IDENTITY: Diagonal = [1.0, 1.0, 1.0];
/// The identity and the three half turns about the axes.
const HALF_TURNS: [Diagonal; 4] = [
    IDENTITY,
    [1.0, -1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
];

fn times(a: Diagonal, b: Diagonal) -> Diagonal {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

fn reflection(axis: Axis) -> Diagonal {
    let mut m = IDENTITY;
    m[axis.index()] = -1.0;
    m
}

/// The quaternion of a diagonal rotation (identity or a half turn).
fn half_turn_quat(d: Diagonal) -> UnitQuaternion<f64> {
    match HALF_TURNS.iter().position(|&h| h == d) {
        Some(1) => UnitQuaternion::new_unchecked(Quaternion::new(0.0, 1.0, 0.0, 0.0)),
        Some(2) => UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 1.0, 0.0)),
        Some(3) => UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 0.0, 1.0)),
        _ => UnitQuaternion::identity(),
    }
}

/// Each joint's mirror partner (itself for the middle) and which joints
/// are unmatched.
struct Partners {
    of: Vec<usize>,
    unmatched: Vec<bool>,
    pairs: Vec<(usize, usize)>,
}

fn resolve_pairs(bvh: &Bvh, given: Option<&[(String, String)]>) -> Result<Partners, MirrorError> {
    let n = bvh.joints.len();
    let (candidates, strict) = match given {
        Some(named) => {
            let mut out = Vec::with_capacity(named.len());
            for (l, r) in named {
                let find = |name: &String| {
                    bvh.joint_index(name)
                        .ok_or_else(|| MirrorError::UnknownJoint { name: name.clone() })
                };
                out.push((find(l)?, find(r)?));
            }
            (out, true)
        }
        None => (pairs_by_name(bvh), false),
    };
    let mut of: Vec<usize> = (0..n).collect();
    for &(l, r) in &candidates {
        for j in [l, r] {
            if of[j] != j || l == r {
                return Err(MirrorError::PairedTwice {
                    name: bvh.joints[j].name.clone(),
                });
            }
        }
        of[l] = r;
        of[r] = l;
    }
    // Parents come before children, so deciding pairs in file order sees
    // every parent's partner settled.
    let mut order = candidates.clone();
    order.sort_by_key(|&(l, r)| l.min(r));
    let mut pairs = Vec::with_capacity(order.len());
    for (l, r) in order {
        let parents = (bvh.joints[l].parent, bvh.joints[r].parent);
        let fits = match parents {
            (Some(pl), Some(pr)) => of[pl] == pr,
            _ => false,
        };
        if fits {
            pairs.push((l, r));
        } else if strict {
            return Err(MirrorError::ParentsDiffer {
                left: bvh.joints[l].name.clone(),
                right: bvh.joints[r].name.clone(),
            });
        } else {
            of[l] = l;
            of[r] = r;
        }
    }
    let mut unmatched = vec![false; n];
    for j in 0..n {
        if of[j] == j
            && let Some(p) = bvh.joints[j].parent
        {
            unmatched[j] = of[p] != p || unmatched[p];
        }
    }
    Ok(Partners {
        of,
        unmatched,
        pairs,
    })
}

fn angle_deg(a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let (na, nb) = (a.norm(), b.norm());
    (a.dot(&b) / (na * nb)).clamp(-1.0, 1.0).acos().to_degrees()
}

/// For each joint, the half turn `S` (or identity) with `S o' = M o` for
/// its children's offsets `o` and their partners' offsets `o'`; ties go to
/// the parent's turn, then to `-M` (rigs mirrored by behaviour, where
/// equal angles mean mirrored poses), then to none.
fn frame_turns(bvh: &Bvh, partners: &Partners, m: Diagonal) -> Vec<Diagonal> {
    let n = bvh.joints.len();
    let mut turns = vec![IDENTITY; n];
    let minus_m = m.map(|x| -x);
    for j in 0..n {
        let k = partners.of[j];
        if k < j {
            turns[j] = turns[k];
            continue;
        }
        let parent_turn = bvh.joints[j].parent.map_or(IDENTITY, |p| turns[p]);
        let mut vectors: Vec<(Vector3<f64>, Vector3<f64>)> = bvh
            .joints
            .iter()
            .enumerate()
            .filter(|(c, child)| child.parent == Some(j) && !partners.unmatched[*c])
            .map(|(c, child)| {
                (
                    Vector3::from(child.offset),
                    Vector3::from(bvh.joints[partners.of[c]].offset),
                )
            })
            .collect();
        if let (Some(a), Some(b)) = (bvh.joints[j].end_site, bvh.joints[k].end_site) {
            vectors.push((Vector3::from(a), Vector3::from(b)));
        }
        vectors.retain(|(u, v)| u.norm() > 1e-9 && v.norm() > 1e-9);
        if vectors.is_empty() {
            turns[j] = parent_turn;
            continue;
        }
        let misfit = |s: Diagonal| -> f64 {
            let (sum, weight) = vectors.iter().fold((0.0, 0.0), |(sum, w), (u, v)| {
                let sv = Vector3::from(times(s, [v.x, v.y, v.z]));
                let mu = Vector3::from(times(m, [u.x, u.y, u.z]));
                (sum + angle_deg(sv, mu) * u.norm(), w + u.norm())
            });
            sum / weight
        };
        let best = HALF_TURNS
            .iter()
            .map(|&s| misfit(s))
            .fold(f64::INFINITY, f64::min);
        let fits = |s: Diagonal| misfit(s) <= best + FRAME_FIT_TOLERANCE_DEG;
        turns[j] = [parent_turn, minus_m, IDENTITY]
            .into_iter()
            .chain(HALF_TURNS)
            .find(|&s| fits(s))
            .unwrap_or(IDENTITY);
    }
    turns
}

/// World positions of the rest pose (every channel at zero but the
/// offsets), for clips without frames.
fn rest_positions(bvh: &Bvh) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::with_capacity(bvh.joints.len());
    for joint in &bvh.joints {
        let base = joint.parent.and_then(|p| out.get(p).copied());
        let o = joint.offset;
        out.push(match base {
            Some(b) => [b[0] + o[0], b[1] + o[1], b[2] + o[2]],
            None => o,
        });
    }
    out
}

/// The mean left-to-right world direction over every pair (outermost
/// pairs alone can sit on one point, like CMU's zero-length hip joints), as
/// a unit vector, and the horizontal axis nearest it.
fn find_sideways(bvh: &Bvh, partners: &Partners) -> Result<([f64; 3], Axis), MirrorError> {
    let poses: Vec<Vec<[f64; 3]>> = if bvh.frames == 0 {
        vec![rest_positions(bvh)]
    } else {
        let step = bvh.frames.div_ceil(SIDEWAYS_SAMPLE_FRAMES).max(1);
        (0..bvh.frames)
            .step_by(step)
            .filter_map(|f| frame_pose(bvh, f).map(|p| p.positions))
            .collect()
    };
    let mut sum = Vector3::zeros();
    for &(l, r) in &partners.pairs {
        let d: Vector3<f64> = poses
            .iter()
            .map(|p| Vector3::from(p[l]) - Vector3::from(p[r]))
            .sum();
        // Pairs named the other way round still agree on the axis.
        sum += if sum.dot(&d) < 0.0 { -d } else { d };
    }
    let norm = sum.norm();
    if norm <= 0.0 || !norm.is_finite() {
        return Err(MirrorError::NoSideways);
    }
    let unit = sum / norm;
    let axis = if unit.x.abs() >= unit.z.abs() {
        Axis::X
    } else {
        Axis::Z
    };
    if unit.x == 0.0 && unit.z == 0.0 {
        return Err(MirrorError::NoSideways);
    }
    Ok(([unit.x, unit.y, unit.z], axis))
}

/// How one joint's rotation channels are mirrored.
enum RotationPlan {
    /// No rotation channels.
    None,
    /// Same channels as the source and no half turn between the frames:
    /// each angle kept or negated.
    Signs(Vec<(usize, usize, f64)>),
    /// Through quaternions: the source triple's signs, then the half turn,
    /// written in the target's order.
    Turned {
        from: [usize; 3],
        signs: [f64; 3],
        source_order: crate::domain::motion::rotation::EulerOrder,
        to: [usize; 3],
        target_order: crate::domain::motion::rotation::EulerOrder,
        turn: UnitQuaternion<f64>,
        /// The axis of the half turn.
        turn_axis: Option<Axis>,
    },
}

/// The triple of `R(t) * H`, `H` the half turn about `axis`, in the same
/// order, exactly: `H` moves left through the axis rotations after `axis`
/// (a half turn reverses a rotation about another axis), then adds 180
/// degrees to the angle about `axis`, toward zero so that doing it twice
/// gives the angle back.
fn turned_triple(
    order: crate::domain::motion::rotation::EulerOrder,
    mut t: [f64; 3],
    axis: Axis,
) -> [f64; 3] {
    let axes = order.axes();
    for i in (0..3).rev() {
        if axes[i] == axis {
            t[i] += if t[i] < 0.0 { 180.0 } else { -180.0 };
            break;
        }
        t[i] = -t[i];
    }
    t
}

fn rotation_plan(
    bvh: &Bvh,
    source: usize,
    target: usize,
    conj: Diagonal,
    turn: Diagonal,
) -> Result<RotationPlan, MirrorError> {
    let (s, t) = (&bvh.joints[source], &bvh.joints[target]);
    let rot = |j: &crate::domain::bvh::Joint| -> Vec<(usize, Axis)> {
        j.channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.kind == ChannelKind::Rotation)
            .map(|(i, c)| (i, c.axis))
            .collect()
    };
    let (rs, rt) = (rot(s), rot(t));
    if rs.is_empty() && rt.is_empty() {
        return Ok(RotationPlan::None);
    }
    // det(conj) = -1: an angle about axis a becomes -conj[a] times itself.
    let sign = |a: Axis| -conj[a.index()];
    let same_axes = rs.iter().map(|c| c.1).eq(rt.iter().map(|c| c.1));
    if turn == IDENTITY && same_axes {
        return Ok(RotationPlan::Signs(
            rs.iter()
                .zip(&rt)
                .map(|(&(i, a), &(k, _))| (i, k, sign(a)))
                .collect(),
        ));
    }
    match (joint_rotation_order(s), joint_rotation_order(t)) {
        (Some((so, from)), Some((to_order, to))) => Ok(RotationPlan::Turned {
            from,
            signs: so.axes().map(sign),
            source_order: so,
            to,
            target_order: to_order,
            turn: half_turn_quat(turn),
            turn_axis: [Axis::X, Axis::Y, Axis::Z]
                .into_iter()
                .find(|a| turn != IDENTITY && turn[a.index()] > 0.0),
        }),
        _ => Err(MirrorError::ChannelsDiffer {
            left: s.name.clone(),
            right: t.name.clone(),
        }),
    }
}

/// Mirrors a clip: see the module documentation. Returns the mirrored clip
/// (same skeleton, same frames) and the report.
pub fn mirror(bvh: &Bvh, o: &MirrorOptions) -> Result<(Bvh, MirrorReport), MirrorError> {
    let partners = resolve_pairs(bvh, o.pairs.as_deref())?;
    let (sideways, axis) = match o.axis {
        Some(a) => (None, a),
        None => {
            let (s, a) = find_sideways(bvh, &partners)?;
            (Some(s), a)
        }
    };
    let m = reflection(axis);
    let turns = frame_turns(bvh, &partners, m);
    let offsets = bvh.channel_offsets();
    let cc = bvh.channel_count();
    let mut out = bvh.clone();
    for (target, joint) in bvh.joints.iter().enumerate() {
        if partners.unmatched[target] {
            continue;
        }
        let source = partners.of[target];
        let src = &bvh.joints[source];
        let parent_turn = src.parent.map_or(IDENTITY, |p| turns[p]);
        let conj = times(parent_turn, m);
        let turn = times(parent_turn, turns[source]);
        let plan = rotation_plan(bvh, source, target, conj, turn)?;
        let has_position = joint.channels.iter().any(|c| c.is_position());
        let (so, to) = (offsets[source], offsets[target]);
        let mut previous: Option<[f64; 3]> = None;
        for f in 0..bvh.frames {
            let row = &bvh.values[f * cc..(f + 1) * cc];
            let src_values = &row[so..so + src.channels.len()];
            let dst = &mut out.values[f * cc + to..f * cc + to + joint.channels.len()];
            if has_position {
                let t = times(conj, local_translation(src, src_values));
                for (slot, ch) in dst.iter_mut().zip(&joint.channels) {
                    if ch.is_position() {
                        *slot = t[ch.axis.index()];
                    }
                }
            }
            match &plan {
                RotationPlan::None => {}
                RotationPlan::Signs(map) => {
                    for &(i, k, s) in map {
                        dst[k] = s * src_values[i];
                    }
                }
                RotationPlan::Turned {
                    from,
                    signs,
                    source_order,
                    to,
                    target_order,
                    turn,
                    turn_axis,
                } => {
                    let flipped = [0, 1, 2].map(|i| signs[i] * src_values[from[i]]);
                    let t = match turn_axis {
                        Some(axis) if source_order == target_order => {
                            turned_triple(*source_order, flipped, *axis)
                        }
                        _ => {
                            let q = euler_to_quat(*source_order, flipped) * turn;
                            let t = quat_to_euler(*target_order, &q, previous);
                            previous = Some(t);
                            t.map(wrap_degrees)
                        }
                    };
                    for i in 0..3 {
                        dst[to[i]] = t[i];
                    }
                }
            }
        }
    }
    let name = |j: usize| bvh.joints[j].name.clone();
    let report = MirrorReport {
        pairs: partners
            .pairs
            .iter()
            .map(|&(l, r)| (name(l), name(r)))
            .collect(),
        unpaired: (0..bvh.joints.len())
            .filter(|&j| partners.of[j] == j && !partners.unmatched[j])
            .map(name)
            .collect(),
        unmatched: (0..bvh.joints.len())
            .filter(|&j| partners.unmatched[j])
            .map(name)
            .collect(),
        axis,
        sideways,
        turned_frames: (0..bvh.joints.len())
            .filter(|&j| turns[j] != IDENTITY)
            .map(name)
            .collect(),
    };
    Ok((out, report))
}
