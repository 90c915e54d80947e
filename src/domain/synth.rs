//! A parametric synthetic walker: the test oracle of the project.
//!
//! Each rotation channel of the periodic part is its neutral angle plus a sum
//! of harmonics of the stride frequency `1 / period_frames`, so every channel
//! is exactly periodic with `period_frames` (when `noise_deg` is 0). Right
//! joints run half a period behind left ones, so the sum of a symmetric pair
//! carries the half-period component. The moving root advances along its
//! heading by exactly `speed * t` (t in seconds from the first periodic
//! frame), with a vertical bob at twice the stride frequency and a lateral
//! sway at the stride frequency. A standing lead-in (neutral pose, root still)
//! can precede the periodic part; it blends into the motion with a smoothstep
//! so angles and root velocity are continuous. With [`FootModel::Planted`]
//! (the default) the legs are not harmonics: each foot stays exactly where
//! it struck during its stance and swings one stride ahead, the hips, knees,
//! ankles and toes come from two-bone IK, and the root height from the
//! legs (the bob is theirs); [`planted_frames`] gives the exact planted
//! frames and strike positions (the contact oracle). [`FootModel::Swinging`]
//! is the walker before planted feet, bit for bit. Style shifts add a constant to
//! chosen channels (the planted style axes). Deterministic from `seed`
//! (noise only). [`labelled_walkers`] builds sets of walkers with planted,
//! labelled style shifts: the training data of the gait tests.
//!
//! ```
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let clip = walker(&WalkerParams::default()).unwrap();
//! assert_eq!(clip.joints.len(), 22);
//! assert_eq!(clip.frames, 120);
//! ```

mod labelled;
mod mixamo;
mod planted;
mod tables;

use nalgebra::UnitQuaternion;

use crate::domain::bvh::{Axis, Bvh, Channel, Joint};
use crate::domain::motion::rotation::{EulerOrder, axis_quat, euler_to_quat, quat_to_euler};
use crate::domain::motion::{find_channel, rotation_channels, wrap_degrees};
use crate::domain::rng::SplitMix64;
pub use labelled::{
    LabelledWalker, LabelledWalkers, MAX_ATTRIBUTES, PlantedAttribute, PlantedValue,
    WalkerVariation, every_rotation_channel, labelled_walkers,
};
pub use mixamo::{MIXAMO_HIPS_HEIGHT, MIXAMO_PREFIX, mixamo_like};
pub use planted::{ANKLE_FLOOR, REACH, TOE_FLOOR};
use planted::{PlantedLegs, RootPose};
use tables::{BANDAI, BANDAI_WAVE, CMU, CMU_WAVE, Chan, Part, Side, SynthJoint};

/// Most frames the walker makes.
pub const MAX_FRAMES: usize = 1_000_000;

/// Which skeleton to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkeletonKind {
    /// 22 joints named as in the Bandai Namco data, 6 channels each
    /// (`Xposition Yposition Zposition Zrotation Xrotation Yrotation`);
    /// `joint_Root` stays at zero and `Hips` carries the translation.
    /// Lengths in centimetres, Y up.
    Bandai,
    /// CMU-like: root `Hips` with 6 channels, 24 other joints with 3
    /// (`Zrotation Yrotation Xrotation`), T-pose, Y up.
    Cmu,
}

impl SkeletonKind {
    /// Name of the joint that carries the body's translation and heading.
    pub fn moving_root(self) -> &'static str {
        "Hips"
    }

    /// Height (length units) of the moving root above the floor in the
    /// neutral pose, before the bob.
    pub fn root_height(self) -> f64 {
        match self {
            SkeletonKind::Bandai => 90.0,
            SkeletonKind::Cmu => 16.6,
        }
    }

    fn table(self) -> &'static [SynthJoint] {
        match self {
            SkeletonKind::Bandai => &BANDAI,
            SkeletonKind::Cmu => &CMU,
        }
    }

    /// The Euler order of every joint.
    pub fn rotation_order(self) -> EulerOrder {
        match self {
            SkeletonKind::Bandai => EulerOrder::Zxy,
            SkeletonKind::Cmu => EulerOrder::Zyx,
        }
    }

    /// Lengths relative to the Bandai skeleton (for bob and sway).
    fn unit(self) -> f64 {
        self.root_height() / SkeletonKind::Bandai.root_height()
    }
}

/// What the walker does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SynthMotion {
    Walk,
    /// Larger leg and arm amplitudes, more knee flexion, more bob.
    Run,
    /// Standing; only the right arm moves periodically (root still, `speed`
    /// ignored); the rest gets only `noise_deg` noise.
    WaveRightHand,
}

/// How the walker's legs move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FootModel {
    /// Every leg channel follows its own harmonics, like the rest of the
    /// body, and the root height is the skeleton's [`SkeletonKind::root_height`]
    /// plus a harmonic bob: the feet never stop (slowest toe about
    /// 23 cm/s). The walker as it was before planted feet, bit for bit.
    Swinging,
    /// Each foot stays where it struck for its stance and swings one
    /// stride ahead; legs from two-bone IK, root height from the legs (see
    /// [`planted_frames`] for the exact planted frames).
    #[default]
    Planted,
}

/// A constant shift of one rotation channel: a planted style axis.
#[derive(Debug, Clone, PartialEq)]
pub struct StyleShift {
    pub joint: String,
    /// A rotation channel of that joint.
    pub channel: Channel,
    pub degrees: f64,
}

impl StyleShift {
    pub fn new(joint: &str, axis: Axis, degrees: f64) -> Self {
        StyleShift {
            joint: joint.to_string(),
            channel: Channel::new(crate::domain::bvh::ChannelKind::Rotation, axis),
            degrees,
        }
    }
}

/// Parameters of [`walker`].
#[derive(Debug, Clone, PartialEq)]
pub struct WalkerParams {
    pub skeleton: SkeletonKind,
    pub motion: SynthMotion,
    /// Stride period (two steps) in frames; need not be an integer.
    pub period_frames: f64,
    /// Total frames, lead-in included.
    pub frames: usize,
    /// Standing frames before the periodic part.
    pub lead_in_frames: usize,
    /// Frames per second (`frame_time = 1 / fps`).
    pub fps: f64,
    /// Root speed along the heading, length units per second.
    pub speed: f64,
    /// Heading in degrees about +Y; 0 walks towards +Z, 180 towards -Z
    /// (the root's yaw channel then sits near +-180 and crosses it).
    pub heading_deg: f64,
    /// Standard deviation of Gaussian noise added to every rotation channel
    /// of every moving joint, degrees.
    pub noise_deg: f64,
    pub seed: u64,
    pub styles: Vec<StyleShift>,
    /// Multiplies every harmonic amplitude (angles, bob and sway).
    pub amplitude_scale: f64,
    /// Stride phase (cycles) at the first periodic frame.
    pub phase: f64,
    /// Horizontal root position (x, z) at the first periodic frame.
    pub origin: [f64; 2],
    /// Planted feet (default) or swinging legs.
    pub feet: FootModel,
}

impl Default for WalkerParams {
    /// A Bandai-like walk: 30 fps, period 32 frames, 120 frames, 140 cm/s,
    /// heading 0, no noise, no lead-in, planted feet.
    fn default() -> Self {
        WalkerParams {
            skeleton: SkeletonKind::Bandai,
            motion: SynthMotion::Walk,
            period_frames: 32.0,
            frames: 120,
            lead_in_frames: 0,
            fps: 30.0,
            speed: 140.0,
            heading_deg: 0.0,
            noise_deg: 0.0,
            seed: 1,
            styles: Vec::new(),
            amplitude_scale: 1.0,
            phase: 0.0,
            origin: [0.0, 0.0],
            feet: FootModel::Planted,
        }
    }
}

impl WalkerParams {
    /// A CMU-like walk: 120 fps, period 128 frames, 480 frames, 25 units/s.
    pub fn cmu() -> Self {
        WalkerParams {
            skeleton: SkeletonKind::Cmu,
            period_frames: 128.0,
            frames: 480,
            fps: 120.0,
            speed: 25.0,
            ..WalkerParams::default()
        }
    }
}

/// Why the walker refused its parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SynthError {
    #[error("parameter `{name}` is invalid: {reason}")]
    InvalidParameter { name: &'static str, reason: String },
    #[error("{frames} frames requested; the limit is {limit}")]
    TooManyFrames { frames: usize, limit: usize },
    #[error("style shift on `{joint}.{channel}`: no such rotation channel")]
    UnknownStyleChannel { joint: String, channel: String },
}

fn check(name: &'static str, ok: bool, reason: &str) -> Result<(), SynthError> {
    if ok {
        Ok(())
    } else {
        Err(SynthError::InvalidParameter {
            name,
            reason: reason.to_string(),
        })
    }
}

fn validate(p: &WalkerParams) -> Result<(), SynthError> {
    let pos = |x: f64| x.is_finite() && x > 0.0;
    check(
        "period_frames",
        pos(p.period_frames),
        "must be finite and > 0",
    )?;
    check("fps", pos(p.fps), "must be finite and > 0")?;
    check("speed", p.speed.is_finite(), "must be finite")?;
    check("heading_deg", p.heading_deg.is_finite(), "must be finite")?;
    check(
        "noise_deg",
        p.noise_deg.is_finite() && p.noise_deg >= 0.0,
        "must be finite and >= 0",
    )?;
    check(
        "amplitude_scale",
        p.amplitude_scale.is_finite(),
        "must be finite",
    )?;
    check("phase", p.phase.is_finite(), "must be finite")?;
    check(
        "origin",
        p.origin.iter().all(|x| x.is_finite()),
        "must be finite",
    )?;
    check(
        "lead_in_frames",
        p.lead_in_frames <= p.frames,
        "must not exceed frames",
    )?;
    if p.frames > MAX_FRAMES {
        return Err(SynthError::TooManyFrames {
            frames: p.frames,
            limit: MAX_FRAMES,
        });
    }
    for s in &p.styles {
        check("styles", s.degrees.is_finite(), "degrees must be finite")?;
    }
    Ok(())
}

/// The skeleton of `kind` with zero frames (frame time 1/30 s).
pub fn skeleton(kind: SkeletonKind) -> Bvh {
    let axes = kind.rotation_order().axes();
    let rot = axes.map(|a| Channel::new(crate::domain::bvh::ChannelKind::Rotation, a));
    let pos = [
        Channel::X_POSITION,
        Channel::Y_POSITION,
        Channel::Z_POSITION,
    ];
    let joints = kind
        .table()
        .iter()
        .map(|sj| {
            let six = kind == SkeletonKind::Bandai || sj.parent.is_none();
            let mut channels = Vec::with_capacity(6);
            if six {
                channels.extend_from_slice(&pos);
            }
            channels.extend_from_slice(&rot);
            Joint {
                name: sj.name.to_string(),
                parent: sj.parent,
                offset: sj.offset,
                channels,
                end_site: sj.end_site,
            }
        })
        .collect();
    Bvh {
        joints,
        frame_time: 1.0 / 30.0,
        frames: 0,
        values: Vec::new(),
    }
}

/// Per rotation channel of `kind`'s skeleton (in [`rotation_channels`]
/// order), the degrees the style shifts add: the planted style direction
/// (not normalized). Errors on a shift naming no rotation channel.
pub fn style_vector(kind: SkeletonKind, styles: &[StyleShift]) -> Result<Vec<f64>, SynthError> {
    let layout = skeleton(kind);
    let rot = rotation_channels(&layout);
    let mut v = vec![0.0; rot.len()];
    for s in styles {
        let c = style_channel(&layout, s)?;
        // `c` is a rotation channel, so it is in `rot`.
        if let Some(i) = rot.iter().position(|&r| r == c) {
            v[i] += s.degrees;
        }
    }
    Ok(v)
}

fn style_channel(layout: &Bvh, s: &StyleShift) -> Result<usize, SynthError> {
    find_channel(layout, &s.joint, s.channel)
        .filter(|_| s.channel.is_rotation())
        .ok_or_else(|| SynthError::UnknownStyleChannel {
            joint: s.joint.clone(),
            channel: s.channel.name().to_string(),
        })
}

/// The motion of one joint's three rotation channels for the chosen motion.
fn joint_motion(p: &WalkerParams, sj: &SynthJoint) -> ([Chan; 3], f64) {
    let waves = match (p.skeleton, p.motion) {
        (SkeletonKind::Bandai, SynthMotion::WaveRightHand) => Some(&BANDAI_WAVE[..]),
        (SkeletonKind::Cmu, SynthMotion::WaveRightHand) => Some(&CMU_WAVE[..]),
        _ => None,
    };
    match waves {
        // Waving: the listed arm joints move, everything else holds its
        // neutral angles.
        Some(w) => match w.iter().find(|(n, _)| *n == sj.name) {
            Some((_, chans)) => (*chans, 1.0),
            None => (sj.rot, 0.0),
        },
        None => {
            let gain = match (p.motion, sj.part) {
                (SynthMotion::Run, Part::Leg | Part::Knee) => 1.5,
                (SynthMotion::Run, Part::Arm) => 1.3,
                (SynthMotion::Run, _) => 1.2,
                _ => 1.0,
            };
            (sj.rot, gain)
        }
    }
}

fn harmonics(chan: &Chan, phase_cycles: f64, side: Side) -> f64 {
    let half = if side == Side::Right { 0.5 } else { 0.0 };
    chan.waves
        .iter()
        .map(|&(k, amp, ph)| {
            let k = f64::from(k);
            amp * (std::f64::consts::TAU * k * (phase_cycles + half) + ph.to_radians()).sin()
        })
        .sum()
}

/// The clean (noise-free) triple of one joint: neutral angles plus the
/// scaled harmonics.
fn clean_triple(chans: &[Chan; 3], gain: f64, scale: f64, cycles: f64, side: Side) -> [f64; 3] {
    let mut triple = [0.0; 3];
    for (i, ch) in chans.iter().enumerate() {
        triple[i] = ch.base + scale * gain * harmonics(ch, cycles, side);
    }
    triple
}

/// Bob and sway amplitudes (length units) of the moving root.
fn bob_and_sway(p: &WalkerParams) -> (f64, f64) {
    let unit = p.skeleton.unit();
    match p.motion {
        SynthMotion::Walk => (2.5 * unit, 2.5 * unit),
        SynthMotion::Run => (4.5 * unit, 2.0 * unit),
        SynthMotion::WaveRightHand => (0.0, 0.0),
    }
}

/// The moving root's horizontal position (x, z) for a forward travel
/// `forward` and a lateral sway `sway` (length units).
fn root_ground(p: &WalkerParams, forward: f64, sway: f64) -> [f64; 2] {
    let (h_sin, h_cos) = p.heading_deg.to_radians().sin_cos();
    [
        p.origin[0] + forward * h_sin + sway * h_cos,
        p.origin[1] + forward * h_cos - sway * h_sin,
    ]
}

/// The moving root's clean world orientation at `cycles` with harmonics
/// scaled by `scale`.
fn root_rotation(p: &WalkerParams, cycles: f64, scale: f64) -> UnitQuaternion<f64> {
    let table = p.skeleton.table();
    let order = p.skeleton.rotation_order();
    let heading = axis_quat(Axis::Y, p.heading_deg);
    match table.iter().find(|sj| sj.part == Part::Root) {
        Some(sj) => {
            let (chans, gain) = joint_motion(p, sj);
            heading * euler_to_quat(order, clean_triple(&chans, gain, scale, cycles, sj.side))
        }
        None => heading,
    }
}

/// The root's clean pose in the periodic part at stride phase `sigma`.
fn periodic_root(p: &WalkerParams, sigma: f64) -> RootPose {
    let (_, sway_amp) = bob_and_sway(p);
    let forward = p.speed * (sigma - p.phase) * p.period_frames / p.fps;
    let sway = p.amplitude_scale * (sway_amp * (std::f64::consts::TAU * sigma).sin());
    (
        root_ground(p, forward, sway),
        root_rotation(p, sigma, p.amplitude_scale),
    )
}

fn planted_legs(p: &WalkerParams) -> Result<Option<PlantedLegs>, SynthError> {
    match p.feet {
        FootModel::Swinging => Ok(None),
        FootModel::Planted => PlantedLegs::new(p, |sigma| periodic_root(p, sigma)).map(Some),
    }
}

/// Builds the synthetic clip (see the module docs for what it contains).
pub fn walker(p: &WalkerParams) -> Result<Bvh, SynthError> {
    validate(p)?;
    let mut bvh = skeleton(p.skeleton);
    bvh.frame_time = 1.0 / p.fps;
    bvh.frames = p.frames;
    let shifts: Vec<(usize, f64)> = p
        .styles
        .iter()
        .map(|s| style_channel(&bvh, s).map(|c| (c, s.degrees)))
        .collect::<Result<_, _>>()?;
    let planted = planted_legs(p)?;
    let table = p.skeleton.table();
    let offsets = bvh.channel_offsets();
    let cc = bvh.channel_count();
    let order = p.skeleton.rotation_order();
    let heading = axis_quat(Axis::Y, p.heading_deg);
    let motions: Vec<([Chan; 3], f64)> = table.iter().map(|sj| joint_motion(p, sj)).collect();
    let rot_cols = rotation_channels(&bvh);
    let mut rng = SplitMix64::new(p.seed);
    let mut values = vec![0.0; p.frames * cc];
    let lead = p.lead_in_frames;
    let lead_s = lead as f64 / p.fps;
    let moving = p.motion != SynthMotion::WaveRightHand;
    let (bob_amp, sway_amp) = bob_and_sway(p);
    for f in 0..p.frames {
        // Blend weight: smoothstep over the lead-in, 1 in the periodic part.
        let (weight, forward) = if f < lead {
            let u = f as f64 / lead as f64;
            // Forward position: the integral of speed * smoothstep, ending
            // at 0 on the first periodic frame.
            let fwd = -p.speed * lead_s * (0.5 - u.powi(3) + 0.5 * u.powi(4));
            (u * u * (3.0 - 2.0 * u), fwd)
        } else {
            (1.0, p.speed * (f - lead) as f64 / p.fps)
        };
        let cycles = p.phase + (f as f64 - lead as f64) / p.period_frames;
        let scale = weight * p.amplitude_scale;
        let (bob, sway, fwd) = if moving {
            let bob = bob_amp * (std::f64::consts::TAU * 2.0 * cycles).cos();
            let sway = sway_amp * (std::f64::consts::TAU * cycles).sin();
            (scale * bob, scale * sway, forward)
        } else {
            (0.0, 0.0, 0.0)
        };
        let ground = root_ground(p, fwd, sway);
        let legs = match &planted {
            Some(legs) => Some(legs.frame(p, f, &(ground, root_rotation(p, cycles, scale)))?),
            None => None,
        };
        let height = match &legs {
            Some(legs) => legs.root_height,
            None => p.skeleton.root_height() + bob,
        };
        let row = &mut values[f * cc..(f + 1) * cc];
        for (ji, sj) in table.iter().enumerate() {
            let first = offsets[ji];
            let (chans, gain) = &motions[ji];
            let rot_first = first + bvh.joints[ji].channels.len() - 3;
            let ik = legs
                .as_ref()
                .and_then(|l| l.triples.iter().find(|(j, _)| *j == ji));
            let mut triple = match ik {
                Some((_, t)) => *t,
                None => clean_triple(chans, *gain, scale, cycles, sj.side),
            };
            if sj.part != Part::Placeholder && p.noise_deg > 0.0 {
                for v in &mut triple {
                    *v += p.noise_deg * rng.normal();
                }
            }
            if sj.part == Part::Root && p.heading_deg != 0.0 {
                let q: UnitQuaternion<f64> = heading * euler_to_quat(order, triple);
                triple = quat_to_euler(order, &q, None);
            }
            row[rot_first..rot_first + 3].copy_from_slice(&triple);
            if rot_first > first {
                let pos = if sj.part == Part::Root {
                    [ground[0], height, ground[1]]
                } else {
                    sj.offset
                };
                row[first..first + 3].copy_from_slice(&pos);
            }
        }
        for &(c, deg) in &shifts {
            row[c] += deg;
        }
        for &c in &rot_cols {
            row[c] = wrap_degrees(row[c]);
        }
    }
    bvh.values = values;
    Ok(bvh)
}

/// One foot of [`planted_frames`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlantedFoot {
    /// The ankle joint's name.
    pub ankle: String,
    /// The toe joint's name; the toe point is its End Site (which for the
    /// Bandai skeleton sits at the joint).
    pub toe: String,
    /// Per frame: the ankle joint is where it struck (the foot is flat).
    pub ankle_planted: Vec<bool>,
    /// Per frame: the toe point is where it struck (flat or rolling).
    pub toe_planted: Vec<bool>,
    /// World position (x, y, z; length units) of the toe point in each
    /// stance that has a planted frame in the clip, in order. With a
    /// lead-in, a foot that stands before its first step has its standing
    /// position first; after it, strikes are one stride apart.
    pub toe_strikes: Vec<[f64; 3]>,
}

/// The exact planted frames of a walker (noise and style shifts aside,
/// which unplant the feet slightly).
#[derive(Debug, Clone, PartialEq)]
pub struct WalkerFeet {
    pub left: PlantedFoot,
    pub right: PlantedFoot,
    /// Height (length units) of the ankle joint while its foot is flat.
    pub ankle_floor: f64,
    /// Height (length units) of the toe point while it is down; no toe
    /// point goes lower.
    pub toe_floor: f64,
}

/// The oracle of the planted walker: per foot and frame, whether its ankle
/// and toe point are planted, and where each stance put the toe. The
/// [`FootModel::Swinging`] walker plants nothing (all frames `false`, no
/// strikes, floors 0). Errors as [`walker`] does.
pub fn planted_frames(p: &WalkerParams) -> Result<WalkerFeet, SynthError> {
    validate(p)?;
    let legs = planted_legs(p)?;
    let foot = |side: usize| -> PlantedFoot {
        let (ankle, toe) = planted::foot_names(p.skeleton, side);
        let mut out = PlantedFoot {
            ankle: ankle.to_string(),
            toe: toe.to_string(),
            ankle_planted: vec![false; p.frames],
            toe_planted: vec![false; p.frames],
            toe_strikes: Vec::new(),
        };
        let Some(legs) = &legs else {
            return out;
        };
        let mut last = None;
        for f in 0..p.frames {
            let state = legs.foot_state_of(side, legs.sigma(p, f));
            out.ankle_planted[f] = state.ankle_planted;
            out.toe_planted[f] = state.toe_planted;
            if state.toe_planted && last != Some(state.stance) {
                last = Some(state.stance);
                out.toe_strikes.push(legs.toe_point(side, &state));
            }
        }
        out
    };
    let (ankle_floor, toe_floor) = legs.as_ref().map_or((0.0, 0.0), |l| l.floors());
    Ok(WalkerFeet {
        left: foot(0),
        right: foot(1),
        ankle_floor,
        toe_floor,
    })
}

/// The committed fixture clips (file name under `tests/fixtures/`, walker
/// parameters), written by `cargo run --example gen_fixtures`.
///
/// `walk.bvh`: Bandai-like walk, 120 frames at 30 fps, heading 180 (the root
/// yaw crosses +-180), a 10-frame standing lead-in, period 32 frames, speed
/// 140 cm/s, noise 0.2 degrees, seed 7.
pub fn fixtures() -> Vec<(&'static str, WalkerParams)> {
    vec![(
        "walk.bvh",
        WalkerParams {
            frames: 120,
            lead_in_frames: 10,
            period_frames: 32.0,
            heading_deg: 180.0,
            noise_deg: 0.2,
            seed: 7,
            feet: FootModel::Swinging,
            ..WalkerParams::default()
        },
    )]
}
