//! Planted feet for the synthetic walker ([`super::FootModel::Planted`]).
//!
//! The gait is parametrised by the stride phase `sigma` (cycles): in the
//! periodic part it is the walker's `cycles`; during the lead-in it follows
//! the root's forward travel (`sigma = phase + forward / stride`), so the
//! body and the feet stay in step while the root accelerates from rest.
//! Each foot (left at offset 0, right half a cycle later) has, within its
//! cycle `s` in [0, 1):
//!
//! - `[0, heel_off)`: flat. Ankle and toe stay where they struck, the foot
//!   flat on the floor (ankle at [`ANKLE_FLOOR`], toe at [`TOE_FLOOR`],
//!   Bandai centimetres, scaled for other skeletons).
//! - `[heel_off, duty)`: roll. The heel rises (the foot pitches about the
//!   toe joint at a constant rate), the toe stays where it struck.
//! - `[duty, 1)`: swing, to the next strike one stride (`speed * period`)
//!   ahead, with clearance; the foot leaves and lands with speed, so a
//!   contact detector sees lift-off and strike at once.
//!
//! The root's horizontal motion is the walker's own (advance plus sway); its
//! height comes from the legs: the ceiling where the most stretched leg
//! reaches [`REACH`] of its length, smoothed by its first harmonics (the bob
//! is lowest around double support) and clamped under the ceiling frame by
//! frame. Hips, knees (a hinge bending forward), ankles and toes then come
//! from two-bone IK ([`crate::domain::motion::ik`]) and the feet's world
//! orientations, written in the skeleton's own Euler channels.

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

use super::tables::SynthJoint;
use super::{SkeletonKind, SynthError, SynthMotion, WalkerParams};
use crate::domain::bvh::Axis;
use crate::domain::motion::ik::two_bone_ik;
use crate::domain::motion::rotation::{EulerOrder, euler_to_quat, quat_to_euler};

/// Height of the ankle joint over the floor while the foot is flat
/// (Bandai centimetres; scaled by the skeleton's unit).
pub const ANKLE_FLOOR: f64 = 8.0;
/// Height of the toe point (and the toe joint) over the floor while the
/// toe is down (Bandai centimetres; scaled by the skeleton's unit).
pub const TOE_FLOOR: f64 = 4.0;
/// The longest hip-to-ankle distance the walker uses, as a share of the
/// leg's length: the knee never locks straight.
pub const REACH: f64 = 0.995;

/// Root-height harmonics kept from the legs' ceiling.
const HEIGHT_HARMONICS: usize = 6;
/// Samples per cycle of the ceiling the height is fitted to.
const CEILING_SAMPLES: usize = 240;
/// How far the fitted height stays under the ceiling (Bandai centimetres).
const CEILING_MARGIN: f64 = 0.3;

/// Root height coefficients (length units): `h[0] + sum_k h[2k-1] cos(k x)
/// + h[2k] sin(k x)`, `x = 2 pi sigma`.
type Height = [f64; 2 * HEIGHT_HARMONICS + 1];

fn fitted(h: &Height, sigma: f64) -> f64 {
    let x = std::f64::consts::TAU * sigma;
    let mut sum = h[0];
    for k in 1..=HEIGHT_HARMONICS {
        let (s, c) = (k as f64 * x).sin_cos();
        sum += h[2 * k - 1] * c + h[2 * k] * s;
    }
    sum
}

/// How far (Bandai centimetres) the body moves over a standing foot before
/// its first step.
const STANDING_REACH: f64 = 15.0;

/// Strike positions tried, and their spacing (Bandai centimetres).
const STRIKE_SHIFTS: usize = 16;
const STRIKE_STEP: f64 = 2.5;

/// Joint names of one leg: hip, knee, ankle, toe.
type LegNames = [&'static str; 4];
const BANDAI_LEGS: [LegNames; 2] = [
    ["UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L"],
    ["UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R"],
];
const CMU_LEGS: [LegNames; 2] = [
    ["LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"],
    ["RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"],
];

fn leg_names(kind: SkeletonKind) -> [LegNames; 2] {
    match kind {
        SkeletonKind::Bandai => BANDAI_LEGS,
        SkeletonKind::Cmu => CMU_LEGS,
    }
}

/// The ankle's and the toe's joint names of `side` (0 left, 1 right).
pub(super) fn foot_names(kind: SkeletonKind, side: usize) -> (&'static str, &'static str) {
    let [_, _, ankle, toe] = leg_names(kind)[side.min(1)];
    (ankle, toe)
}

/// The timing and shape of a step.
#[derive(Debug, Clone, Copy)]
struct Gait {
    /// Share of the cycle the toe is down (walk > 0.5: double support;
    /// run < 0.5: flight).
    duty: f64,
    /// Share of the cycle the whole foot is flat (ankle planted).
    heel_off: f64,
    /// Heel lift at toe-off, radians.
    roll: f64,
    /// Toe clearance at mid swing (Bandai centimetres).
    clearance: f64,
}

impl Gait {
    fn of(motion: SynthMotion) -> Gait {
        match motion {
            SynthMotion::Run => Gait {
                duty: 0.38,
                heel_off: 0.16,
                roll: 30f64.to_radians(),
                clearance: 12.0,
            },
            _ => Gait {
                duty: 0.56,
                heel_off: 0.3,
                roll: 50f64.to_radians(),
                clearance: 7.0,
            },
        }
    }
}

/// A foot that stands before its first step (lead-in), in its own cycle
/// time `t = sigma - offset`.
#[derive(Debug, Clone, Copy)]
struct Standing {
    /// Lift-off of the first step.
    lift: f64,
    /// The first strike of the periodic gait.
    strike: f64,
    /// Toe joint's forward position (along the heading, from `origin`).
    forward: f64,
}

/// A leg's two bones: lengths (length units) and directions in their own
/// frames. The thigh points along `bone_axis` in the hip's frame and the
/// shin the same way in the knee's; the knee is a hinge about
/// `hinge_axis`, perpendicular to it (as BVH legs are built).
#[derive(Debug, Clone, Copy, PartialEq)]
struct LegBones {
    upper_len: f64,
    lower_len: f64,
    bone_axis: Vector3<f64>,
    hinge_axis: Vector3<f64>,
}

impl LegBones {
    /// The hip's world orientation and the knee's bend (degrees, >= 0, a
    /// right-handed turn about `hinge_axis`) that put the ankle of a leg
    /// hanging from `hip` on `ankle`, the knee towards `ahead` (world
    /// positions). `None` when the ankle is out of reach or an axis is
    /// degenerate.
    fn solve(
        &self,
        hip: &Vector3<f64>,
        ankle: &Vector3<f64>,
        ahead: &Vector3<f64>,
    ) -> Option<(Rotation3<f64>, f64)> {
        let b = self.bone_axis.try_normalize(1e-12)?;
        let h = self.hinge_axis.try_normalize(1e-12)?;
        let up = Vector3::y();
        let ahead = (ahead - up * ahead.dot(&up)).try_normalize(1e-12)?;
        if b.dot(&h).abs() > 1e-9 {
            return None;
        }
        // The shared solver turns a leg it is given and keeps the knee in
        // the plane of the hip, the target and that leg's knee. The
        // nominal leg here has its thigh level and ahead and its shin
        // hanging down (a right angle about the hinge, which turns b onto
        // h x b), so that plane holds `ahead` and the knee bends forward.
        let down = -up;
        let local = Matrix3::from_columns(&[b, h.cross(&b), h]);
        let world = Matrix3::from_columns(&[ahead, down, ahead.cross(&down)]);
        let nominal = Rotation3::from_matrix_unchecked(world * local.transpose());
        let knee = hip + ahead * self.upper_len;
        let shin_end = knee + down * self.lower_len;
        let solved = two_bone_ik(*hip, knee, shin_end, *ankle, nominal * h, 0.0);
        if !solved.reached {
            return None;
        }
        let upper = solved.hip_turn.to_rotation_matrix() * nominal;
        let bend = (solved.knee - hip).angle(&(solved.ankle - solved.knee));
        Some((upper, bend.to_degrees()))
    }
}

#[derive(Debug, Clone)]
struct Leg {
    /// Table indices of hip, knee, ankle, toe.
    joints: [usize; 4],
    chain: LegBones,
    /// The hip joint in the moving root's frame.
    hip_in_root: Vector3<f64>,
    /// The hip's parent frame in the moving root's frame (constant joints
    /// between them).
    parent_in_root: Rotation3<f64>,
    /// The toe joint in the foot's frame.
    toe_offset: Vector3<f64>,
    /// The toe point in the toe's frame (its End Site; zero when the toe
    /// joint is the point).
    toe_tip: Vector3<f64>,
    /// World orientations of the flat foot and toe at heading 0.
    flat_foot: Rotation3<f64>,
    flat_toe: Rotation3<f64>,
    /// Neutral Euler triples of the four joints (the branch to stay near).
    near: [[f64; 3]; 4],
    /// The toe joint's lateral position from the heading line.
    lateral: f64,
    /// Forward position of the toe joint over the root when it strikes.
    strike_ahead: f64,
    /// Forward position of the toe joint over the root when standing
    /// (ankle under the hip).
    stand_ahead: f64,
    /// 0 for the left foot, 0.5 for the right.
    offset: f64,
    standing: Option<Standing>,
}

/// Where a foot is at one instant.
#[derive(Debug, Clone, Copy)]
pub(super) struct FootState {
    /// Toe joint's forward position along the heading (from `origin`).
    forward: f64,
    /// Toe joint's height over [`TOE_FLOOR`].
    lift: f64,
    /// Heel lift, radians.
    pitch: f64,
    pub ankle_planted: bool,
    pub toe_planted: bool,
    /// Which stance the foot is in or last left (`None`: standing).
    pub stance: Option<i64>,
}

/// The planted legs of one walker.
#[derive(Debug, Clone)]
pub(super) struct PlantedLegs {
    legs: [Leg; 2],
    gait: Gait,
    standing_still: bool,
    order: EulerOrder,
    stride: f64,
    phase: f64,
    origin: [f64; 2],
    heading: Rotation3<f64>,
    forward_dir: Vector3<f64>,
    lateral_dir: Vector3<f64>,
    unit: f64,
    /// Root height by stride phase.
    height: Height,
}

/// One frame of the planted legs.
pub(super) struct PlantedFrame {
    pub root_height: f64,
    /// (table index, clean Euler triple) of every leg joint.
    pub triples: [(usize, [f64; 3]); 8],
}

/// The root's clean pose at one instant: horizontal position (x, z) and
/// world orientation.
pub(super) type RootPose = ([f64; 2], UnitQuaternion<f64>);

fn vec3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

fn axis_vector(axis: Axis) -> Vector3<f64> {
    match axis {
        Axis::X => Vector3::x(),
        Axis::Y => Vector3::y(),
        Axis::Z => Vector3::z(),
    }
}

fn base(sj: &SynthJoint) -> [f64; 3] {
    [sj.rot[0].base, sj.rot[1].base, sj.rot[2].base]
}

fn invalid(name: &'static str, reason: String) -> SynthError {
    SynthError::InvalidParameter { name, reason }
}

impl PlantedLegs {
    /// `root_at(sigma)`: the root's clean pose in the periodic part at
    /// stride phase `sigma`.
    pub(super) fn new(
        p: &WalkerParams,
        root_at: impl Fn(f64) -> RootPose,
    ) -> Result<PlantedLegs, SynthError> {
        let table = p.skeleton.table();
        let order = p.skeleton.rotation_order();
        let unit = p.skeleton.unit();
        let gait = Gait::of(p.motion);
        let stride = p.speed * p.period_frames / p.fps;
        let names = leg_names(p.skeleton);
        // The knee's hinge: the channel the neutral knee bends on.
        let hinge = match p.skeleton {
            SkeletonKind::Bandai => Axis::Y,
            SkeletonKind::Cmu => Axis::X,
        };
        let root = table
            .iter()
            .position(|sj| sj.part == super::tables::Part::Root);
        let root = root.unwrap_or(0);
        let index = |name: &str| table.iter().position(|sj| sj.name == name).unwrap_or(0);
        let root_neutral = euler_to_quat(order, base(&table[root])).to_rotation_matrix();
        let drop = (ANKLE_FLOOR - TOE_FLOOR) * unit;
        let (h_sin, h_cos) = p.heading_deg.to_radians().sin_cos();
        let forward_dir = Vector3::new(h_sin, 0.0, h_cos);
        let lateral_dir = Vector3::new(h_cos, 0.0, -h_sin);
        let build = |side: usize| -> Leg {
            let joints = names[side].map(index);
            let [upper, lower, foot, toe] = joints;
            // The hip in the root's frame through the constant joints
            // between them (CMU's LHipJoint).
            let mut hip_in_root = vec3(table[upper].offset);
            let mut parent_in_root = Rotation3::identity();
            let mut j = table[upper].parent;
            while let Some(k) = j.filter(|&k| k != root) {
                let r = euler_to_quat(order, base(&table[k])).to_rotation_matrix();
                hip_in_root = vec3(table[k].offset) + r * hip_in_root;
                parent_in_root = r * parent_in_root;
                j = table[k].parent;
            }
            let bone = vec3(table[lower].offset);
            let chain = LegBones {
                upper_len: bone.norm(),
                lower_len: vec3(table[foot].offset).norm(),
                bone_axis: bone,
                hinge_axis: axis_vector(hinge),
            };
            let e = |k: usize| euler_to_quat(order, base(&table[k])).to_rotation_matrix();
            let neutral_foot = root_neutral * parent_in_root * e(upper) * e(lower) * e(foot);
            let toe_offset = vec3(table[toe].offset);
            let length = toe_offset.norm();
            let flat_dir = Vector3::new(0.0, -drop, (length * length - drop * drop).sqrt());
            let fix = Rotation3::rotation_between(&(neutral_foot * toe_offset), &flat_dir)
                .unwrap_or_else(Rotation3::identity);
            let flat_foot = fix * neutral_foot;
            let toe_tip = table[toe].end_site.map(vec3).unwrap_or_else(Vector3::zeros);
            let neutral_toe = flat_foot * e(toe);
            // The toe lies level and points forward (its End Site, or the
            // foot's direction when the End Site is at the joint).
            let toe_dir = if toe_tip.norm() > 1e-9 {
                toe_tip
            } else {
                toe_offset
            };
            let level = Rotation3::rotation_between(&(neutral_toe * toe_dir), &Vector3::z())
                .unwrap_or_else(Rotation3::identity);
            let ankle_to_toe = flat_foot * toe_offset;
            let hip = root_neutral * hip_in_root;
            let stand_ahead = hip.z + ankle_to_toe.z;
            let mid = 0.5 * gait.duty * stride;
            Leg {
                joints,
                chain,
                hip_in_root,
                parent_in_root,
                toe_offset,
                toe_tip,
                flat_foot,
                flat_toe: level * neutral_toe,
                near: joints.map(|k| base(&table[k])),
                lateral: hip.x + ankle_to_toe.x,
                strike_ahead: stand_ahead + mid,
                stand_ahead,
                offset: 0.5 * side as f64,
                standing: None,
            }
        };
        let mut planted = PlantedLegs {
            legs: [build(0), build(1)],
            gait,
            standing_still: p.motion == SynthMotion::WaveRightHand,
            order,
            stride,
            phase: p.phase,
            origin: p.origin,
            heading: Rotation3::from_axis_angle(&Vector3::y_axis(), p.heading_deg.to_radians()),
            forward_dir,
            lateral_dir,
            unit,
            height: [0.0; 2 * HEIGHT_HARMONICS + 1],
        };
        if planted.standing_still {
            return Ok(planted);
        }
        planted.fit_height(&root_at)?;
        if p.lead_in_frames > 0 {
            let first = planted.sigma(p, 0);
            for leg in &mut planted.legs {
                let t = first - leg.offset;
                let s = t - t.floor();
                if s >= gait.duty {
                    let strike = t.floor() + 1.0;
                    // Half the swing left standing, but not while the body
                    // moves more than a short step away from the foot.
                    let away = STANDING_REACH * unit / stride.abs().max(f64::MIN_POSITIVE);
                    leg.standing = Some(Standing {
                        lift: t + (0.5 * (strike - t)).min(away),
                        strike,
                        forward: stride * (first - p.phase) + leg.stand_ahead,
                    });
                }
            }
        }
        Ok(planted)
    }

    /// The stride phase of frame `f` (module docs).
    pub(super) fn sigma(&self, p: &WalkerParams, f: usize) -> f64 {
        let lead = p.lead_in_frames;
        if f < lead {
            let u = f as f64 / lead as f64;
            p.phase - lead as f64 / p.period_frames * (0.5 - u.powi(3) + 0.5 * u.powi(4))
        } else {
            p.phase + (f - lead) as f64 / p.period_frames
        }
    }

    /// Where the feet strike and how high the root goes: of the strike
    /// positions tried (the stance centred under the hips, then shifted
    /// back or forward), the one whose fitted root height is highest.
    fn fit_height(&mut self, root_at: &impl Fn(f64) -> RootPose) -> Result<(), SynthError> {
        let centred = [self.legs[0].strike_ahead, self.legs[1].strike_ahead];
        let mut best: Option<(Height, f64)> = None;
        let mut refused = None;
        for i in 0..=STRIKE_SHIFTS {
            let shift = (i as f64 - 0.5 * STRIKE_SHIFTS as f64) * STRIKE_STEP * self.unit;
            for (leg, c) in self.legs.iter_mut().zip(centred) {
                leg.strike_ahead = c - shift;
            }
            match self.height_under_ceiling(root_at) {
                Ok(h) if best.is_none_or(|(b, _)| h[0] > b[0]) => best = Some((h, shift)),
                Ok(_) => {}
                Err(e) => refused = refused.or(Some(e)),
            }
        }
        let Some((height, shift)) = best else {
            return Err(refused.unwrap_or_else(|| invalid("speed", "no reachable stride".into())));
        };
        for (leg, c) in self.legs.iter_mut().zip(centred) {
            leg.strike_ahead = c - shift;
        }
        self.height = height;
        Ok(())
    }

    /// The root height as the smooth fit of the legs' ceiling over one
    /// cycle, lowered until it stays under the ceiling.
    fn height_under_ceiling(
        &self,
        root_at: &impl Fn(f64) -> RootPose,
    ) -> Result<Height, SynthError> {
        let n = CEILING_SAMPLES;
        let sigma = |i: usize| self.phase + i as f64 / n as f64;
        let ceiling: Vec<f64> = (0..n)
            .map(|i| self.ceiling(sigma(i), &root_at(sigma(i))))
            .collect::<Result<_, _>>()?;
        let mut coef = [0.0; 2 * HEIGHT_HARMONICS + 1];
        for (i, c) in ceiling.iter().enumerate() {
            let x = std::f64::consts::TAU * sigma(i);
            coef[0] += c / n as f64;
            for k in 1..=HEIGHT_HARMONICS {
                let (s, cs) = (k as f64 * x).sin_cos();
                coef[2 * k - 1] += 2.0 * c * cs / n as f64;
                coef[2 * k] += 2.0 * c * s / n as f64;
            }
        }
        let above = (0..n)
            .map(|i| fitted(&coef, sigma(i)) - ceiling[i])
            .fold(f64::MIN, f64::max);
        coef[0] -= above + CEILING_MARGIN * self.unit;
        Ok(coef)
    }

    /// The highest root at which both legs reach their feet with at most
    /// [`REACH`] of their length.
    fn ceiling(&self, sigma: f64, root: &RootPose) -> Result<f64, SynthError> {
        let mut lowest = f64::INFINITY;
        for leg in &self.legs {
            let (ankle, _, _) = self.foot_pose(leg, &self.foot_state(leg, sigma));
            let hip = root.1.to_rotation_matrix() * leg.hip_in_root;
            let dx = root.0[0] + hip.x - ankle.x;
            let dz = root.0[1] + hip.z - ankle.z;
            let reach = REACH * (leg.chain.upper_len + leg.chain.lower_len);
            let rest = reach * reach - dx * dx - dz * dz;
            if rest.is_nan() || rest <= 0.0 {
                return Err(invalid(
                    "speed",
                    format!(
                        "a stride of {:.1} (speed * period) puts the feet {:.1} from the hips, \
                         beyond the legs' reach of {reach:.1} length units; walk slower or with a \
                         shorter period",
                        self.stride,
                        dx.hypot(dz)
                    ),
                ));
            }
            lowest = lowest.min(ankle.y - hip.y + rest.sqrt());
        }
        Ok(lowest)
    }

    /// Where `leg`'s foot is at stride phase `sigma` (module docs).
    pub(super) fn foot_state_of(&self, side: usize, sigma: f64) -> FootState {
        self.foot_state(&self.legs[side], sigma)
    }

    fn foot_state(&self, leg: &Leg, sigma: f64) -> FootState {
        let flat = |forward: f64, stance: Option<i64>| FootState {
            forward,
            lift: 0.0,
            pitch: 0.0,
            ankle_planted: true,
            toe_planted: true,
            stance,
        };
        if self.standing_still {
            return flat(leg.stand_ahead, None);
        }
        let g = &self.gait;
        let t = sigma - leg.offset;
        let strike_at = |k: f64| self.stride * (k + leg.offset - self.phase) + leg.strike_ahead;
        if let Some(st) = leg.standing.filter(|st| t < st.strike) {
            if t < st.lift {
                return flat(st.forward, None);
            }
            let u = (t - st.lift) / (st.strike - st.lift);
            return self.swing(st.forward, strike_at(st.strike), u, 0.0, None);
        }
        let k = t.floor();
        let s = t - k;
        let at = strike_at(k);
        let stance = Some(k as i64);
        if s < g.heel_off {
            flat(at, stance)
        } else if s < g.duty {
            FootState {
                pitch: g.roll * (s - g.heel_off) / (g.duty - g.heel_off),
                ankle_planted: false,
                ..flat(at, stance)
            }
        } else {
            let u = (s - g.duty) / (1.0 - g.duty);
            self.swing(at, at + self.stride, u, g.roll, stance)
        }
    }

    /// A swing from `from` to `to` (forward positions) at `u` in [0, 1),
    /// the heel lift falling from `pitch` to 0. The toe leaves and lands
    /// at half the mean swing speed, and rises `clearance` at mid swing.
    fn swing(&self, from: f64, to: f64, u: f64, pitch: f64, stance: Option<i64>) -> FootState {
        let tau = std::f64::consts::TAU;
        FootState {
            forward: from + (to - from) * (u - 0.5 * (tau * u).sin() / tau),
            lift: self.gait.clearance * self.unit * (std::f64::consts::PI * u).sin(),
            pitch: pitch * (1.0 - u),
            ankle_planted: false,
            toe_planted: false,
            stance,
        }
    }

    /// World position of the ankle, orientation of the foot and of the toe.
    fn foot_pose(
        &self,
        leg: &Leg,
        state: &FootState,
    ) -> (Vector3<f64>, Rotation3<f64>, Rotation3<f64>) {
        let toe_joint = self.world(
            state.forward,
            leg.lateral,
            TOE_FLOOR * self.unit + state.lift,
        );
        let pitch = Rotation3::from_axis_angle(&Vector3::x_axis(), state.pitch);
        let foot = self.heading * pitch * leg.flat_foot;
        (
            toe_joint - foot * leg.toe_offset,
            foot,
            self.heading * leg.flat_toe,
        )
    }

    fn world(&self, forward: f64, lateral: f64, up: f64) -> Vector3<f64> {
        let [x, z] = self.origin;
        Vector3::new(x, up, z) + forward * self.forward_dir + lateral * self.lateral_dir
    }

    /// World position of `side`'s toe point (End Site, or the toe joint)
    /// in `state`.
    pub(super) fn toe_point(&self, side: usize, state: &FootState) -> [f64; 3] {
        let leg = &self.legs[side];
        let (ankle, foot, toe) = self.foot_pose(leg, state);
        let p = ankle + foot * leg.toe_offset + toe * leg.toe_tip;
        [p.x, p.y, p.z]
    }

    /// The legs' joint angles and the root height of frame `f`, whose
    /// root has the clean pose `root`.
    pub(super) fn frame(
        &self,
        p: &WalkerParams,
        f: usize,
        root: &RootPose,
    ) -> Result<PlantedFrame, SynthError> {
        let sigma = self.sigma(p, f);
        let ceiling = self.ceiling(sigma, root)?;
        let height = if self.standing_still {
            ceiling
        } else {
            fitted(&self.height, sigma).min(ceiling)
        };
        let root_rot = root.1.to_rotation_matrix();
        let root_pos = Vector3::new(root.0[0], height, root.0[1]);
        let mut triples = [(0, [0.0; 3]); 8];
        for (side, leg) in self.legs.iter().enumerate() {
            let (ankle, foot, toe) = self.foot_pose(leg, &self.foot_state(leg, sigma));
            let hip = root_pos + root_rot * leg.hip_in_root;
            let (upper, bend_deg) = leg
                .chain
                .solve(&hip, &ankle, &self.forward_dir)
                .ok_or_else(|| {
                    invalid(
                        "speed",
                        format!(
                            "frame {f}: the legs cannot reach the feet at this speed and period"
                        ),
                    )
                })?;
            let hinge = Rotation3::from_axis_angle(
                &Unit::new_normalize(leg.chain.hinge_axis),
                bend_deg.to_radians(),
            );
            let parent = root_rot * leg.parent_in_root;
            let locals = [
                parent.inverse() * upper,
                hinge,
                (upper * hinge).inverse() * foot,
                foot.inverse() * toe,
            ];
            for (k, local) in locals.iter().enumerate() {
                let q = UnitQuaternion::from_rotation_matrix(local);
                triples[4 * side + k] = (
                    leg.joints[k],
                    quat_to_euler(self.order, &q, Some(leg.near[k])),
                );
            }
        }
        Ok(PlantedFrame {
            root_height: height,
            triples,
        })
    }

    /// The flat foot's floors: ankle and toe point heights (length units).
    pub(super) fn floors(&self) -> (f64, f64) {
        (ANKLE_FLOOR * self.unit, TOE_FLOOR * self.unit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bones(bone: Vector3<f64>, hinge: Vector3<f64>) -> LegBones {
        LegBones {
            upper_len: 39.0,
            lower_len: 41.0,
            bone_axis: bone,
            hinge_axis: hinge,
        }
    }

    #[test]
    fn a_solved_leg_puts_its_ankle_on_the_target_with_the_knee_ahead() {
        let hip = Vector3::new(3.0, 88.0, -2.0);
        let ahead = Vector3::z();
        let legs = [
            bones(Vector3::x(), Vector3::y()),
            bones(-Vector3::x(), Vector3::y()),
            bones(-Vector3::y(), Vector3::x()),
            bones(Vector3::new(0.0, 0.0, 2.0), -Vector3::x()),
        ];
        let targets = [
            Vector3::new(5.0, 20.0, 25.0),
            Vector3::new(2.0, 20.0, -30.0),
            Vector3::new(6.0, 60.0, 10.0),
            Vector3::new(3.0, 8.5, -2.0),
        ];
        for leg in &legs {
            for target in &targets {
                let (upper, bend_deg) = leg.solve(&hip, target, &ahead).unwrap();
                // Forward kinematics of the solved leg: the knee a hinge.
                let b = leg.bone_axis.normalize();
                let hinge = Rotation3::from_axis_angle(
                    &Unit::new_normalize(leg.hinge_axis),
                    bend_deg.to_radians(),
                );
                let knee = hip + upper * (b * leg.upper_len);
                let ankle = knee + upper * hinge * (b * leg.lower_len);
                assert!((ankle - target).norm() < 1e-9, "{:?}", ankle - target);
                assert!((upper.matrix().determinant() - 1.0).abs() < 1e-12);
                assert!((0.0..180.0).contains(&bend_deg));
                assert!(knee.z > hip.z.min(target.z), "the knee bends ahead");
                // The knee lies in the plane of the hip, the target and `ahead`.
                let normal = (target - hip).cross(&ahead).normalize();
                assert!(normal.dot(&(knee - hip)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn an_ankle_out_of_reach_or_a_skew_hinge_has_no_leg() {
        let leg = bones(-Vector3::y(), Vector3::x());
        let hip = Vector3::zeros();
        let ahead = Vector3::z();
        assert!(
            leg.solve(&hip, &Vector3::new(0.0, -80.5, 0.0), &ahead)
                .is_none()
        );
        assert!(
            leg.solve(&hip, &Vector3::new(0.0, -1.0, 0.0), &ahead)
                .is_none()
        );
        assert!(
            leg.solve(&hip, &Vector3::new(f64::NAN, -60.0, 0.0), &ahead)
                .is_none()
        );
        let skew = bones(-Vector3::y(), Vector3::new(1.0, 1.0, 0.0));
        assert!(
            skew.solve(&hip, &Vector3::new(0.0, -60.0, 0.0), &ahead)
                .is_none()
        );
        // The full length is still reached (no soft zone here).
        let (upper, bend) = leg
            .solve(&hip, &Vector3::new(0.0, -80.0, 0.0), &ahead)
            .unwrap();
        assert!(bend.abs() < 1e-6);
        assert!(
            (upper * Vector3::new(0.0, -80.0, 0.0) - Vector3::new(0.0, -80.0, 0.0)).norm() < 1e-6
        );
    }
}
