//! The editor's operations and the C and D scores (`domain::edit`,
//! `domain::evaluate`): loop, connect, blend and evaluate, behind
//! `POST /v1/loop`, `/v1/connect`, `/v1/blend`, `/v1/evaluate` and the
//! CLI subcommands of the same names.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::{ClipAnswer, OutputOptions};
use super::ground::{self, ContactParams, Ground, GroundOut, GroundParams};
use super::parse_clip;
use super::problem::Problem;
use super::retarget::{RetargetedOnto, SourceRestParam, TargetParams};
use crate::domain::bvh::{Bvh, BvhLimits};
use crate::domain::contact;
use crate::domain::cycle::{CycleOptions, extract_cycle};
use crate::domain::edit::{
    self, BlendAlign, BlendOptions, BlendRotation, ClipAlignment, ConnectOptions, EditError,
    LoopOptions, MethodScore, SeamMethod, SeamScores,
};
use crate::domain::evaluate::{self, EvaluateError, EvaluateOptions};
use crate::domain::interrupt::Interrupt;
use crate::domain::plot;

/// Largest `cycles`, `m`, `n`, `i`, `j` and `max_m` a request may ask for.
const MAX_COUNT: usize = 1000;

impl From<EditError> for Problem {
    fn from(e: EditError) -> Self {
        match e {
            EditError::TooManyFrames { .. } => {
                Problem::too_large(e.to_string()).with_type("edit/too-many-frames")
            }
            EditError::DifferentSkeletons { .. } => {
                Problem::unprocessable(e.to_string()).with_type("edit/different-skeletons")
            }
            _ => Problem::unprocessable(e.to_string()).with_type("edit/unusable-input"),
        }
    }
}

impl From<EvaluateError> for Problem {
    fn from(e: EvaluateError) -> Self {
        Problem::unprocessable(e.to_string()).with_type("evaluate/unusable-input")
    }
}

/// Seam repair method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    None,
    Lagrange,
    Spline,
    Inertialization,
    /// Score every method and pick one (calm seam first, then C and D).
    #[default]
    Auto,
}

impl From<Method> for SeamMethod {
    fn from(m: Method) -> Self {
        match m {
            Method::None => SeamMethod::None,
            Method::Lagrange => SeamMethod::Lagrange,
            Method::Spline => SeamMethod::Spline,
            Method::Inertialization => SeamMethod::Inertialization,
            Method::Auto => SeamMethod::Auto,
        }
    }
}

impl From<SeamMethod> for Method {
    fn from(m: SeamMethod) -> Self {
        match m {
            SeamMethod::None => Method::None,
            SeamMethod::Lagrange => Method::Lagrange,
            SeamMethod::Spline => Method::Spline,
            SeamMethod::Inertialization => Method::Inertialization,
            _ => Method::Auto,
        }
    }
}

/// Scores of one method on one seam.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Score {
    /// Periodicity C (lower is better); null when no channel has two amplitudes.
    pub c: Option<f64>,
    /// Smoothness D, degrees per frame squared (lower is better).
    pub d: f64,
    /// Largest velocity jump across the seam, degrees per frame.
    pub max_velocity_jump: f64,
    /// Mean joint rotation angle between the frames either side, degrees.
    pub pose_distance: f64,
    /// Share of the moving rotation channels that step calmly across the seam.
    pub calm: f64,
    /// Whether the root position steps calmly across the seam.
    pub root_calm: bool,
}

impl From<&MethodScore> for Score {
    fn from(s: &MethodScore) -> Self {
        Score {
            c: s.c,
            d: s.d,
            max_velocity_jump: s.max_velocity_jump,
            pose_distance: s.pose_distance,
            calm: s.calm,
            root_calm: s.root_calm,
        }
    }
}

/// Every method's scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Scores {
    pub none: Score,
    pub lagrange: Score,
    pub spline: Score,
    pub inertialization: Score,
}

impl From<&SeamScores> for Scores {
    fn from(s: &SeamScores) -> Self {
        Scores {
            none: (&s.none).into(),
            lagrange: (&s.lagrange).into(),
            spline: (&s.spline).into(),
            inertialization: (&s.inertialization).into(),
        }
    }
}

fn count(field: &'static str, v: Option<usize>, default: usize) -> Result<usize, Problem> {
    let v = v.unwrap_or(default);
    if v > MAX_COUNT {
        return Err(
            Problem::unprocessable(format!("`{field}` is {v}; at most {MAX_COUNT}"))
                .in_field(field),
        );
    }
    Ok(v)
}

/// Options of `POST /v1/loop` (JSON fields next to `bvh`, or query
/// parameters for a raw BVH body).
#[derive(Debug, Default, Deserialize, ToSchema)]
pub struct LoopParams {
    #[serde(default)]
    pub method: Option<Method>,
    /// Correction frames at the end (default 3).
    #[serde(default)]
    pub m: Option<usize>,
    /// Correction frames at the start (default 3).
    #[serde(default)]
    pub n: Option<usize>,
    /// Input points before the end correction (default 2).
    #[serde(default)]
    pub i: Option<usize>,
    /// Input points after the start correction (default 2).
    #[serde(default)]
    pub j: Option<usize>,
    /// Cycles written out (default 1).
    #[serde(default)]
    pub cycles: Option<usize>,
    /// Extract one cycle first (default false: the clip is one cycle).
    #[serde(default)]
    pub extract_cycle: Option<bool>,
    /// Add `plot` to the JSON answer: SVG of one channel (degrees) over the
    /// output frames, the cycle repeated as is ("before") against the
    /// looped clip ("after"), seams marked (paper figs. 9, 11). Default false.
    #[serde(default)]
    pub plot: Option<bool>,
    /// Channel of the plot as `Joint.Channel` (e.g. `Spine.Xrotation`);
    /// default: the rotation channel, off the root, that moves most.
    #[serde(default)]
    pub plot_channel: Option<String>,
    #[serde(flatten)]
    pub ground: GroundParams,
    #[serde(flatten)]
    pub target: TargetParams,
    #[serde(flatten)]
    pub rest: SourceRestParam,
}

impl LoopParams {
    /// The operation behind `POST /v1/loop` and `motionsmith loop`:
    /// `limits.max_frames` bounds the output; the cycle extraction (with
    /// `extract_cycle`) stops when `interrupt` says so.
    pub fn loop_clip(
        &self,
        clip: Bvh,
        limits: &BvhLimits,
        interrupt: &dyn Interrupt,
    ) -> Result<ClipAnswer<LoopReport>, Problem> {
        let d = LoopOptions::default();
        let o = LoopOptions {
            method: self.method.unwrap_or_default().into(),
            m: count("m", self.m, d.m)?,
            n: count("n", self.n, d.n)?,
            i: count("i", self.i, d.i)?,
            j: count("j", self.j, d.j)?,
            cycles: count("cycles", self.cycles, d.cycles)?,
            max_frames: limits.max_frames,
            ..d
        };
        let target = self.target.parse(limits)?;
        let rest = self.rest.parse(&clip, limits)?;
        let (cycle, start) = if self.extract_cycle.unwrap_or(false) {
            let (cycle, report) = extract_cycle(&clip, &CycleOptions::default(), interrupt)
                .map_err(|e| Problem::unprocessable(e.to_string()).with_type("cycle/not-found"))?;
            (cycle, Some(report.start_frame))
        } else {
            (clip, None)
        };
        let (out, r) = edit::loop_clip(&cycle, &o)?;
        let plan = self.ground.plan();
        let floor = plan
            .wants_feet()
            .then(|| contact::common_floor(&[&cycle], &plan.feet))
            .flatten();
        let at = Ground {
            floors: floor.as_ref(),
            cycle_frames: Some(r.cycle_frames as f64),
        };
        // With a target the plot shows the loop on the input's skeleton.
        let looped = target.as_ref().map(|_| out.clone());
        let (out, ground, on_target) =
            self.target
                .deliver(target.as_ref(), out, rest.as_ref(), &plan, at)?;
        let svg = self
            .plot
            .unwrap_or(false)
            .then(|| {
                let channel = self.plot_channel.as_deref();
                let plotted = looped.as_ref().unwrap_or(&out);
                plot::loop_plot(&cycle, plotted, &r.seam_frames, r.method.name(), channel)
            })
            .transpose()?;
        let report = LoopReport {
            method: r.method.into(),
            m: r.m,
            n: r.n,
            cycles: r.cycles,
            cycle_frames: r.cycle_frames,
            cycle_start_frame: start,
            displacement: r.displacement,
            seam_frames: r.seam_frames,
            scores: (&r.scores).into(),
            ground,
            on_target,
        };
        Ok(ClipAnswer {
            clip: out,
            report,
            plot: svg,
        })
    }
}

/// JSON request of `POST /v1/loop`.
#[derive(Debug, Deserialize, ToSchema)]
pub struct LoopRequest {
    /// The clip as BVH text.
    pub bvh: String,
    #[serde(flatten)]
    pub options: LoopParams,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// What the loop did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LoopReport {
    /// The method applied.
    pub method: Method,
    /// Correction frames used at the end and start.
    pub m: usize,
    pub n: usize,
    pub cycles: usize,
    /// Frames of one cycle.
    pub cycle_frames: usize,
    /// First frame of the extracted cycle in the input, when extracted.
    pub cycle_start_frame: Option<usize>,
    /// Root displacement per cycle (x, y, z), file length unit.
    pub displacement: [f64; 3],
    /// Output frames that begin a new cycle.
    pub seam_frames: Vec<usize>,
    pub scores: Scores,
    /// Foot contacts, measures and foot locking (on the input's floor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
    /// Present with `target`: the result was delivered on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_target: Option<RetargetedOnto>,
}

/// JSON request of `POST /v1/connect`.
#[derive(Debug, Deserialize, ToSchema)]
pub struct ConnectRequest {
    /// Clip 1 as BVH text.
    pub first: String,
    /// Clip 2 as BVH text (same skeleton).
    pub second: String,
    #[serde(default)]
    pub method: Option<Method>,
    /// Input points before (clip 1) and after (clip 2) the correction (default 2).
    #[serde(default)]
    pub i: Option<usize>,
    #[serde(default)]
    pub j: Option<usize>,
    /// Largest correction frame count searched (default 30).
    #[serde(default)]
    pub max_m: Option<usize>,
    /// Turn clip 2 onto clip 1's heading (default false).
    #[serde(default)]
    pub match_heading: Option<bool>,
    /// Add `plot` to the JSON answer: SVG of one channel (degrees) over the
    /// output frames, the clips simply concatenated ("before") against the
    /// connected clip ("after"), the seam marked (paper fig. 13). Default false.
    #[serde(default)]
    pub plot: Option<bool>,
    /// Channel of the plot as `Joint.Channel` (e.g. `Spine.Xrotation`);
    /// default: the rotation channel, off the root, that moves most.
    #[serde(default)]
    pub plot_channel: Option<String>,
    #[serde(flatten)]
    pub ground: GroundParams,
    #[serde(flatten)]
    pub target: TargetParams,
    #[serde(flatten)]
    pub rest: SourceRestParam,
    #[serde(flatten)]
    pub output: OutputOptions,
}

impl ConnectRequest {
    /// The operation behind `POST /v1/connect` (and `motionsmith connect`):
    /// parses both clips and connects them.
    pub fn connect(&self, limits: &BvhLimits) -> Result<ClipAnswer<ConnectReport>, Problem> {
        let plan = self.ground.plan();
        let d = ConnectOptions::default();
        let o = ConnectOptions {
            // Foot locking pins the feet; the seam must not take the root
            // (and so the feet) through the floor first.
            keep_floor: plan.foot_lock.then(|| plan.feet.clone()),
            method: self.method.unwrap_or_default().into(),
            i: count("i", self.i, d.i)?,
            j: count("j", self.j, d.j)?,
            max_m: count("max_m", self.max_m, d.max_m)?.max(d.min_m),
            match_heading: self.match_heading.unwrap_or(d.match_heading),
            max_frames: limits.max_frames,
            ..d
        };
        let first = parse_clip(&self.first, limits).map_err(|e| e.in_field("first"))?;
        let second = parse_clip(&self.second, limits).map_err(|e| e.in_field("second"))?;
        let target = self.target.parse(limits)?;
        let rest = self.rest.parse(&first, limits)?;
        let (out, r) = edit::connect(&first, &second, &o)?;
        // With foot locking the connect has found the common floor already.
        let floor = match &r.floor {
            Some(f) => Some(f.floors),
            None if plan.wants_feet() => contact::common_floor(&[&first, &second], &plan.feet),
            None => None,
        };
        // With a target the plot shows the connection on the input's skeleton.
        let connected = target.as_ref().map(|_| out.clone());
        let at = Ground::on(floor.as_ref());
        let (out, ground, on_target) =
            self.target
                .deliver(target.as_ref(), out, rest.as_ref(), &plan, at)?;
        let svg = self
            .plot
            .unwrap_or(false)
            .then(|| {
                let channel = self.plot_channel.as_deref();
                plot::connect_plot(
                    &first,
                    &second,
                    connected.as_ref().unwrap_or(&out),
                    r.seam_frame,
                    r.method.name(),
                    channel,
                )
            })
            .transpose()?;
        let report = ConnectReport {
            method: r.method.into(),
            m: r.m,
            seam_frame: r.seam_frame,
            correlation: r.correlation,
            root_offset: r.root_offset,
            heading_turn_deg: r.heading_turn_deg,
            scores: (&r.scores).into(),
            ground,
            on_target,
        };
        Ok(ClipAnswer {
            clip: out,
            report,
            plot: svg,
        })
    }
}

/// What the connect did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ConnectReport {
    pub method: Method,
    /// Correction frames on each side of the seam.
    pub m: usize,
    /// First frame of clip 2 in the output.
    pub seam_frame: usize,
    /// Mean correlation for each m tried: `[m, value]`.
    pub correlation: Vec<(usize, f64)>,
    /// Offset added to clip 2's root (x, y, z); y decays over 2 s.
    pub root_offset: [f64; 3],
    /// Turn applied to clip 2 about the vertical, degrees.
    pub heading_turn_deg: f64,
    pub scores: Scores,
    /// Foot contacts, measures and foot locking (on one floor of both clips).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
    /// Present with `target`: the result was delivered on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_target: Option<RetargetedOnto>,
}

/// One clip of a blend.
#[derive(Debug, Deserialize, ToSchema)]
pub struct BlendInput {
    /// The clip as BVH text.
    pub bvh: String,
    /// Its weight (finite, >= 0; weights are normalised).
    pub weight: f64,
}

/// Rotation mixing of a blend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Rotation {
    #[default]
    Slerp,
    Average,
}

/// Time alignment of a blend's clips before mixing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Align {
    /// Phase alignment when every clip is one cycle (it closes as a loop),
    /// else registration by footsteps when every clip's feet strike, else
    /// none.
    #[default]
    Auto,
    /// Each clip shifted along its cycle to the first clip's phase (every
    /// clip must be one cycle).
    Phase,
    /// Registration by footsteps: each clip's strikes paired in order with
    /// the first clip's of the same foot and every clip warped piecewise
    /// linearly onto their common timeline; the blend covers the stretch
    /// every weighted clip has frames for.
    Steps,
    /// Dynamic time warping onto the first clip's timeline (band: a tenth
    /// of the frames).
    Dtw,
    /// Linear time normalisation only.
    Off,
}

impl From<Align> for BlendAlign {
    fn from(a: Align) -> Self {
        match a {
            Align::Auto => BlendAlign::Auto,
            Align::Phase => BlendAlign::Phase,
            Align::Steps => BlendAlign::Steps,
            Align::Dtw => BlendAlign::Dtw,
            Align::Off => BlendAlign::Off,
        }
    }
}

/// How one clip of a blend was moved in time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ClipAlignmentOut {
    /// Phase alignment: the clip starts later along its cycle by this
    /// fraction of it (0 for the first clip).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_fraction: Option<f64>,
    /// The same shift in the clip's own frames.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_frames: Option<f64>,
    /// What the phase was found from: `strikes` (the feet's strikes) or
    /// `correlation` (of the rotation channels, for clips without strikes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_from: Option<String>,
    /// Aligned by phase or footsteps: how far the clip was turned about the
    /// vertical onto the first clip's heading, degrees (left out when it was
    /// not turned; every clip is also moved to start where the first clip
    /// starts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_turn_deg: Option<f64>,
    /// Registration by footsteps: strikes paired with the other clips'.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_strikes: Option<usize>,
    /// Registration by footsteps: the clip's frames used, `[first, last]`
    /// (its own frame times; the blend's first and last frames).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_frames: Option<[f64; 2]>,
    /// Registration by footsteps: the slowest and fastest rate of the warp,
    /// clip frames per blend frame, `[slowest, fastest]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_rate: Option<[f64; 2]>,
    /// Time warping: mean distance (frames of the blend) between a frame
    /// and the clip frame matched to it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warp_mean_frames: Option<f64>,
    /// Time warping: the largest such distance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warp_max_frames: Option<f64>,
    /// Time warping: half width of the band searched, frames.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warp_band_frames: Option<usize>,
}

impl From<&ClipAlignment> for ClipAlignmentOut {
    fn from(a: &ClipAlignment) -> Self {
        let mut out = ClipAlignmentOut {
            phase_fraction: None,
            phase_frames: None,
            phase_from: None,
            heading_turn_deg: None,
            steps_strikes: None,
            steps_frames: None,
            steps_rate: None,
            warp_mean_frames: None,
            warp_max_frames: None,
            warp_band_frames: None,
        };
        match *a {
            ClipAlignment::None => {}
            ClipAlignment::Phase {
                fraction,
                frames,
                by_strikes,
            } => {
                out.phase_fraction = Some(fraction);
                out.phase_frames = Some(frames);
                out.phase_from = Some(if by_strikes { "strikes" } else { "correlation" }.into());
            }
            ClipAlignment::Steps {
                strikes,
                from_frame,
                to_frame,
                rate_min,
                rate_max,
            } => {
                out.steps_strikes = Some(strikes);
                out.steps_frames = Some([from_frame, to_frame]);
                out.steps_rate = Some([rate_min, rate_max]);
            }
            ClipAlignment::Warp {
                mean_shift_frames,
                max_shift_frames,
                band_frames,
            } => {
                out.warp_mean_frames = Some(mean_shift_frames);
                out.warp_max_frames = Some(max_shift_frames);
                out.warp_band_frames = Some(band_frames);
            }
        }
        out
    }
}

/// JSON request of `POST /v1/blend`.
#[derive(Debug, Deserialize, ToSchema)]
pub struct BlendRequest {
    /// Two or more clips of one skeleton (fewer is a 422).
    #[schema(min_items = 2)]
    pub motions: Vec<BlendInput>,
    /// Common frame count (default: the weighted mean length; registered
    /// by footsteps, the registered stretch at the mean step rate).
    #[serde(default)]
    pub frames: Option<usize>,
    #[serde(default)]
    pub rotation: Option<Rotation>,
    /// `auto` (default: phase alignment when every clip is one cycle, else
    /// registration by footsteps when every clip's feet strike), `phase`,
    /// `steps`, `dtw` or `off`.
    #[serde(default)]
    pub align: Option<Align>,
    #[serde(flatten)]
    pub ground: GroundParams,
    #[serde(flatten)]
    pub target: TargetParams,
    #[serde(flatten)]
    pub rest: SourceRestParam,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// What the blend did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BlendReport {
    pub frames: usize,
    /// Weights after normalisation.
    pub weights: Vec<f64>,
    /// Frames of each input.
    pub source_frames: Vec<usize>,
    pub rotation: Rotation,
    /// The alignment made (`phase`, `steps` or `dtw`; left out when none
    /// was).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub align: Option<Align>,
    /// How each clip was moved in time, in input order (left out when
    /// none was).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub alignment: Vec<ClipAlignmentOut>,
    /// Foot contacts, measures and foot locking (on one floor of all clips).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
    /// Present with `target`: the result was delivered on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_target: Option<RetargetedOnto>,
}

impl BlendRequest {
    /// The operation behind `POST /v1/blend` (and `motionsmith blend`):
    /// parses the clips and blends them.
    pub fn blend(&self, limits: &BvhLimits) -> Result<ClipAnswer<BlendReport>, Problem> {
        let rotation = self.rotation.unwrap_or_default();
        let plan = self.ground.plan();
        let o = BlendOptions {
            frames: self.frames,
            rotation: match rotation {
                Rotation::Slerp => BlendRotation::Slerp,
                Rotation::Average => BlendRotation::Average,
            },
            max_frames: limits.max_frames,
            keep_floor: plan.foot_lock.then(|| plan.feet.clone()),
            align: self.align.unwrap_or_default().into(),
        };
        let clips = self
            .motions
            .iter()
            .enumerate()
            .map(|(k, m)| {
                parse_clip(&m.bvh, limits)
                    .map(|c| (c, m.weight))
                    .map_err(|e| e.in_field(&format!("motions[{k}].bvh")))
            })
            .collect::<Result<Vec<_>, Problem>>()?;
        let target = self.target.parse(limits)?;
        let rest = match clips.first() {
            Some((first, _)) => self.rest.parse(first, limits)?,
            None => None,
        };
        let refs: Vec<(&Bvh, f64)> = clips.iter().map(|(c, w)| (c, *w)).collect();
        let (out, r) = edit::blend(&refs, &o)?;
        // With foot locking the blend has found the common floor already.
        let floor = match &r.floor {
            Some(f) => Some(f.floors),
            None if plan.wants_feet() => {
                let inputs: Vec<&Bvh> = clips.iter().map(|(c, _)| c).collect();
                contact::common_floor(&inputs, &plan.feet)
            }
            None => None,
        };
        let at = Ground::on(floor.as_ref());
        let (out, ground, on_target) =
            self.target
                .deliver(target.as_ref(), out, rest.as_ref(), &plan, at)?;
        let report = BlendReport {
            frames: r.frames,
            weights: r.weights,
            source_frames: r.source_frames,
            rotation,
            align: match r.align {
                BlendAlign::Phase => Some(Align::Phase),
                BlendAlign::Steps => Some(Align::Steps),
                BlendAlign::Dtw => Some(Align::Dtw),
                _ => None,
            },
            alignment: match r.align {
                BlendAlign::Phase | BlendAlign::Steps | BlendAlign::Dtw => {
                    let mut out: Vec<ClipAlignmentOut> =
                        r.alignment.iter().map(ClipAlignmentOut::from).collect();
                    if r.align != BlendAlign::Dtw {
                        for (a, &turn) in out.iter_mut().zip(&r.heading_turns_deg) {
                            a.heading_turn_deg = (turn != 0.0).then_some(turn);
                        }
                    }
                    out
                }
                _ => Vec::new(),
            },
            ground,
            on_target,
        };
        Ok(ClipAnswer {
            clip: out,
            report,
            plot: None,
        })
    }
}

/// Options of `POST /v1/evaluate`.
#[derive(Debug, Default, Deserialize, ToSchema)]
pub struct EvaluateParams {
    /// First frame scored (default 0).
    #[serde(default)]
    pub start_frame: Option<usize>,
    /// One past the last frame scored (default: the clip's end).
    #[serde(default)]
    pub end_frame: Option<usize>,
    #[serde(flatten)]
    pub contacts: ContactParams,
}

/// JSON request of `POST /v1/evaluate`.
#[derive(Debug, Deserialize, ToSchema)]
pub struct EvaluateRequest {
    /// The clip as BVH text.
    pub bvh: String,
    #[serde(flatten)]
    pub options: EvaluateParams,
}

/// Scores of one channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ChannelScore {
    /// `Joint.Channel`.
    pub name: String,
    pub c: Option<f64>,
    pub d: f64,
}

/// C and D of a clip: means over the moving rotation channels, and each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EvaluateResponse {
    /// Mean periodicity C (null when no channel has two amplitudes).
    pub c: Option<f64>,
    /// Mean smoothness D, degrees per frame squared.
    pub d: f64,
    pub channels: Vec<ChannelScore>,
    /// Foot contacts and measures over the whole clip (its own floor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
}

impl EvaluateParams {
    /// The operation behind `POST /v1/evaluate` (and `motionsmith evaluate`).
    pub fn evaluate(&self, clip: &Bvh) -> Result<EvaluateResponse, Problem> {
        let start = self.start_frame.unwrap_or(0);
        let end = self.end_frame.unwrap_or(clip.frames);
        let o = EvaluateOptions {
            frames: Some(start..end),
            ..EvaluateOptions::default()
        };
        let e = evaluate::evaluate(clip, &o)?;
        let ground = ground::report(clip, &self.contacts.plan(), Ground::default())?;
        Ok(EvaluateResponse {
            ground,
            c: e.c,
            d: e.d,
            channels: e
                .channels
                .into_iter()
                .map(|c| ChannelScore {
                    name: c.name,
                    c: c.c,
                    d: c.d,
                })
                .collect(),
        })
    }
}
