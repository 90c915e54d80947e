//! The offline subcommands' flags. Each option flag is the JSON option of
//! the matching endpoint in kebab case (`max_m` is `--max-m`), with the same
//! meaning and default (an unset flag leaves the field unset, so the
//! endpoint's code picks the default); the conversion to the endpoint's
//! request type is in [`super`].

use std::path::PathBuf;

use clap::{Args, Subcommand};
use serde::de::DeserializeOwned;

use crate::config::ParserLimits;
use crate::domain::gait::{CycleMode, EmphasisMode, Representation};
use crate::domain::pca::Centering;
use crate::ops::answer::{BvhForm, ClipFormat, OutputOptions};
use crate::ops::edit::{Align, Method, Rotation};
use crate::ops::gait::{ComponentShiftIn, FeatureShiftIn};
use crate::ops::ground::{ContactParams, GroundParams, RootMotionParam};
use crate::ops::mirror::MirrorAxis;
use crate::ops::retarget::RestPoseParam;
use crate::ops::variations::{FeatureConditionIn, PaceIn, SpeedConditionIn};

/// The operations the binary runs without a server.
#[derive(Debug, Subcommand)]
pub enum Operation {
    /// A clip's skeleton and timing as JSON (POST /v1/inspect), or with
    /// `--bvh` the clip written back.
    Inspect(InspectArgs),
    /// One cycle of a periodic clip (POST /v1/extract-cycle).
    ExtractCycle(ExtractCycleArgs),
    /// Loop a one-cycle clip with seam repair (POST /v1/loop).
    Loop(LoopArgs),
    /// Connect two clips of one skeleton (POST /v1/connect).
    Connect(ConnectArgs),
    /// Blend clips of one skeleton with weights (POST /v1/blend).
    Blend(BlendArgs),
    /// Periodicity C and smoothness D of a clip as JSON (POST /v1/evaluate).
    Evaluate(EvaluateArgs),
    /// Train a gait model from labelled clips and write the exported model
    /// JSON (POST /v1/analyze, then GET /v1/models/{id}/export).
    Analyze(AnalyzeArgs),
    /// Emphasise a clip's gait features with an exported model
    /// (POST /v1/emphasize).
    Emphasize(EmphasizeArgs),
    /// A clip's scores in an exported model as JSON (POST /v1/score).
    Score(ScoreArgs),
    /// Mirror a clip left for right (POST /v1/mirror).
    Mirror(MirrorArgs),
    /// A skeleton's humanoid map as JSON (POST /v1/skeleton/map).
    SkeletonMap(SkeletonMapArgs),
    /// A clip on another skeleton (POST /v1/retarget).
    Retarget(RetargetArgs),
    /// Sampled individuals of an exported model, each one's walk a BVH
    /// file (POST /v1/variations).
    Variations(VariationsArgs),
}

/// Parses a flag value as the JSON string the endpoint takes, so the CLI
/// accepts exactly the API's spellings (`spline`, `whole`, `rotvec`, ...).
fn api_value<T: DeserializeOwned>(text: &str) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(text.to_string())).map_err(|e| e.to_string())
}

/// `ATTRIBUTE:TOWARD:AMOUNT`, e.g. `gender:female:3`.
fn feature_shift(text: &str) -> Result<FeatureShiftIn, String> {
    let shape = || format!("`{text}`: expected ATTRIBUTE:TOWARD:AMOUNT, e.g. gender:female:3");
    let (rest, amount) = text.rsplit_once(':').ok_or_else(shape)?;
    let (attribute, toward) = rest.split_once(':').ok_or_else(shape)?;
    if attribute.is_empty() || toward.is_empty() {
        return Err(shape());
    }
    Ok(FeatureShiftIn {
        attribute: attribute.to_string(),
        toward: toward.to_string(),
        amount: amount.trim().parse().map_err(|_| shape())?,
    })
}

/// `INDEX:AMOUNT`, e.g. `2:1.5` (components are numbered from 1).
fn component_shift(text: &str) -> Result<ComponentShiftIn, String> {
    let shape = || format!("`{text}`: expected INDEX:AMOUNT, e.g. 2:1.5");
    let (index, amount) = text.split_once(':').ok_or_else(shape)?;
    Ok(ComponentShiftIn {
        index: index.trim().parse().map_err(|_| shape())?,
        amount: amount.trim().parse().map_err(|_| shape())?,
    })
}

/// `AMOUNT` or `AMOUNT:SPREAD` at the end of `parts`: the numbers and the
/// parts before them.
fn amount_and_spread<'a>(parts: &'a [&'a str]) -> Option<(&'a [&'a str], f64, Option<f64>)> {
    let number = |t: &str| t.trim().parse::<f64>().ok();
    match parts {
        [rest @ .., a, s] if rest.len() >= 2 && number(a).is_some() && number(s).is_some() => {
            Some((rest, number(a)?, number(s)))
        }
        [rest @ .., a] => Some((rest, number(a)?, None)),
        [] => None,
    }
}

/// `ATTRIBUTE:TOWARD:AMOUNT[:SPREAD]`, e.g. `gender:female:1.5:0.5`.
fn feature_condition(text: &str) -> Result<FeatureConditionIn, String> {
    let shape = || {
        format!("`{text}`: expected ATTRIBUTE:TOWARD:AMOUNT[:SPREAD], e.g. gender:female:1.5:0.5")
    };
    let parts: Vec<&str> = text.split(':').collect();
    let (rest, amount, spread) = amount_and_spread(&parts).ok_or_else(shape)?;
    match rest {
        [attribute, toward @ ..] if !attribute.is_empty() && !toward.join(":").is_empty() => {
            Ok(FeatureConditionIn {
                attribute: attribute.to_string(),
                toward: toward.join(":"),
                amount,
                spread,
            })
        }
        _ => Err(shape()),
    }
}

/// `fast|slow:AMOUNT[:SPREAD]`, e.g. `fast:1:0.3`.
fn speed_condition(text: &str) -> Result<SpeedConditionIn, String> {
    let shape = || format!("`{text}`: expected fast|slow:AMOUNT[:SPREAD], e.g. fast:1:0.3");
    let parts: Vec<&str> = text.split(':').collect();
    let (toward, amount, spread) = match parts.as_slice() {
        [t, a] => (*t, a.trim().parse().map_err(|_| shape())?, None),
        [t, a, s] => (
            *t,
            a.trim().parse().map_err(|_| shape())?,
            Some(s.trim().parse().map_err(|_| shape())?),
        ),
        _ => return Err(shape()),
    };
    Ok(SpeedConditionIn {
        toward: api_value::<PaceIn>(toward).map_err(|_| shape())?,
        amount,
        spread,
    })
}

/// Where a clip-producing subcommand writes.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct ClipOutput {
    /// Write the endpoint's JSON answer `{"bvh": ..., "report": ...}`
    /// instead of the BVH alone (the same as `--format json`).
    #[arg(long)]
    pub json: bool,
    /// Write to this file instead of stdout; a name ending in `.glb` or
    /// `.gltf` picks that format when `--format` is not given.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub encoding: EncodingArgs,
}

/// The output options of every clip answer (the endpoints' `format`,
/// `bvh_form` and `unit_scale`).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct EncodingArgs {
    /// `bvh` (the BVH alone, unless `--json` or an `--output` name ending
    /// in `.glb` or `.gltf` says otherwise), `json`, `gltf` (glTF JSON,
    /// buffer embedded) or `glb` (binary glTF), the report in the glTF
    /// `extras`.
    #[arg(long, value_parser = api_value::<ClipFormat>)]
    pub format: Option<ClipFormat>,
    /// `lossless` (default) or `portable` (constant position channels of
    /// non-root joints folded into OFFSET, zero OFFSET where position
    /// channels stay: three.js's BVHLoader reads it right).
    #[arg(long, value_parser = api_value::<BvhForm>)]
    pub bvh_form: Option<BvhForm>,
    /// Metres per length unit of the clip for glTF (default 0.01:
    /// centimetres; the synthetic CMU skeleton's unit is about 0.056444 m).
    #[arg(long)]
    pub unit_scale: Option<f64>,
}

impl EncodingArgs {
    /// The request's output options.
    pub fn options(&self) -> OutputOptions {
        OutputOptions {
            format: self.format,
            bvh_form: self.bvh_form,
            unit_scale: self.unit_scale,
        }
    }
}

/// Where a JSON-producing subcommand writes.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct JsonOutput {
    /// Write to this file instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// `motionsmith inspect`.
#[derive(Debug, Clone, Args)]
pub struct InspectArgs {
    /// The BVH file (`-` for stdin).
    pub input: PathBuf,
    /// Write the clip back (the service's lossless writer) instead of the
    /// JSON summary (the same as `--format bvh`).
    #[arg(long)]
    pub bvh: bool,
    #[command(flatten)]
    pub out: JsonOutput,
    // `--format json` (default) is the summary, `bvh` the clip written
    // back; an `--output` name ending in `.glb` or `.gltf` picks glTF.
    #[command(flatten)]
    pub encoding: EncodingArgs,
    #[command(flatten)]
    pub limits: ParserLimits,
}

/// `motionsmith extract-cycle`.
#[derive(Debug, Clone, Args)]
pub struct ExtractCycleArgs {
    /// The BVH file (`-` for stdin).
    pub input: PathBuf,
    /// Keep channels whose range is at least this fraction of the largest (default 0.1).
    #[arg(long)]
    pub epsilon: Option<f64>,
    /// Of those, keep the fewest largest channels whose squared ranges make
    /// up this share of their sum, in (0, 1] (default 1: keeps them all, as
    /// the paper does).
    #[arg(long)]
    pub energy_share: Option<f64>,
    /// Shortest period considered, seconds (default 0.25).
    #[arg(long)]
    pub min_period_s: Option<f64>,
    /// Longest period considered, seconds (default 3).
    #[arg(long)]
    pub max_period_s: Option<f64>,
    /// Best first-peak height below which the clip is not periodic (default 0.5).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Move the cut by a frame or two where the loop closes better (default
    /// true; `--refine-cut=false` to turn off).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub refine_cut: Option<bool>,
    /// Cut off a non-periodic ending before correlating (default true).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub trim_end: Option<bool>,
    /// Rank starts by peak height times the cycle-to-cycle spread ratio (default true).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub balanced_start: Option<bool>,
    /// Seam ratio above which the cut does not close (default 3): the
    /// search widens to nearby starts and periods, and a cut still above
    /// it is reported as a warning on stderr.
    #[arg(long)]
    pub seam_ratio_limit: Option<f64>,
    /// Score a cut of that wider search may lose against the best
    /// autocorrelation peak (default 0.05).
    #[arg(long)]
    pub closing_score_tolerance: Option<f64>,
    /// Add A(tau) at the chosen start to the report (with `--json`).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub curve: Option<bool>,
    /// Also draw A(tau) over the lag with the period marked (the endpoint's
    /// `plot`) and write the SVG to this file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub out: ClipOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
    #[command(flatten)]
    pub contact: ContactArgs,
}

/// Foot contacts in the report (the endpoints' `contacts`, `left_foot`,
/// `right_foot`).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct ContactArgs {
    /// Add `ground` to the report: contacts, stance phases, slide, sink
    /// and plant measures (default true; `--contacts=false` to leave out).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub contacts: Option<bool>,
    /// The left ankle joint, when its name is not recognised.
    #[arg(long, value_name = "JOINT")]
    pub left_foot: Option<String>,
    /// The right ankle joint, when its name is not recognised.
    #[arg(long, value_name = "JOINT")]
    pub right_foot: Option<String>,
}

impl ContactArgs {
    pub fn params(&self) -> ContactParams {
        ContactParams {
            contacts: self.contacts,
            left_foot: self.left_foot.clone(),
            right_foot: self.right_foot.clone(),
        }
    }
}

/// Ground options of the edits (the endpoints' `foot_lock` and
/// `root_motion`, with the contact options).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct GroundArgs {
    #[command(flatten)]
    pub contact: ContactArgs,
    /// Pin stance feet where they strike and keep toes out of the floor
    /// (default true; `--foot-lock=false` gives the edit unlocked).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub foot_lock: Option<bool>,
    /// `keep` (default) or `in_place` (horizontal travel taken out, its
    /// velocity per frame in the report).
    #[arg(long, value_parser = api_value::<RootMotionParam>)]
    pub root_motion: Option<RootMotionParam>,
}

impl GroundArgs {
    pub fn params(&self) -> GroundParams {
        GroundParams {
            contact: self.contact.params(),
            foot_lock: self.foot_lock,
            root_motion: self.root_motion,
        }
    }
}

/// The skeleton an edit's result is delivered on (the endpoints'
/// `target`, `target_map` and `target_rest`).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct TargetArgs {
    /// Deliver the result on this skeleton: any BVH file on it. The result
    /// is retargeted onto it, then the ground options run on it.
    #[arg(long, value_name = "FILE")]
    pub target: Option<PathBuf>,
    /// The target's map (JSON), when its names are not recognised.
    #[arg(long, value_name = "FILE")]
    pub target_map: Option<PathBuf>,
    /// The target's rest pose: first_frame (default), t or a.
    #[arg(long, value_parser = api_value::<RestPoseParam>)]
    pub target_rest: Option<RestPoseParam>,
}

/// The input skeleton's rest pose for an edit delivered on `--target` (the
/// endpoints' `bvh_rest` on loop, connect and blend).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct SourceRestArgs {
    /// With --target: any BVH file on the input's skeleton whose first
    /// frame is its rest pose (default: the result's own first frame).
    #[arg(long, value_name = "FILE")]
    pub bvh_rest: Option<PathBuf>,
}

/// The seam chart of loop and connect (the endpoints' `plot` and
/// `plot_channel`).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct SeamPlotArgs {
    /// Also draw one channel before and after with the seams marked (the
    /// endpoint's `plot`) and write the SVG to this file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Channel of the plot as `Joint.Channel` (e.g. `Spine.Xrotation`);
    /// default: the rotation channel, off the root, that moves most.
    #[arg(long, value_name = "JOINT.CHANNEL")]
    pub plot_channel: Option<String>,
}

/// `motionsmith loop`.
#[derive(Debug, Clone, Args)]
pub struct LoopArgs {
    /// The BVH file (`-` for stdin): one cycle, or any periodic clip with
    /// `--extract-cycle`.
    pub input: PathBuf,
    /// Seam repair: none, lagrange, spline, inertialization or auto (default).
    #[arg(long, value_parser = api_value::<Method>)]
    pub method: Option<Method>,
    /// Correction frames at the end (default 3).
    #[arg(short, long)]
    pub m: Option<usize>,
    /// Correction frames at the start (default 3).
    #[arg(short, long)]
    pub n: Option<usize>,
    /// Input points before the end correction (default 2).
    #[arg(short, long)]
    pub i: Option<usize>,
    /// Input points after the start correction (default 2).
    #[arg(short, long)]
    pub j: Option<usize>,
    /// Cycles written out (default 1).
    #[arg(long)]
    pub cycles: Option<usize>,
    /// Extract one cycle first (default false: the clip is one cycle).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub extract_cycle: Option<bool>,
    #[command(flatten)]
    pub seam_plot: SeamPlotArgs,
    #[command(flatten)]
    pub out: ClipOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
    #[command(flatten)]
    pub ground: GroundArgs,
    #[command(flatten)]
    pub target: TargetArgs,
    #[command(flatten)]
    pub rest: SourceRestArgs,
}

/// `motionsmith connect`.
#[derive(Debug, Clone, Args)]
pub struct ConnectArgs {
    /// Clip 1 (`-` for stdin).
    pub first: PathBuf,
    /// Clip 2, same skeleton (`-` for stdin).
    pub second: PathBuf,
    /// Seam repair: none, lagrange, spline, inertialization or auto (default).
    #[arg(long, value_parser = api_value::<Method>)]
    pub method: Option<Method>,
    /// Input points before the correction, in clip 1 (default 2).
    #[arg(short, long)]
    pub i: Option<usize>,
    /// Input points after the correction, in clip 2 (default 2).
    #[arg(short, long)]
    pub j: Option<usize>,
    /// Largest correction frame count searched (default 30).
    #[arg(long)]
    pub max_m: Option<usize>,
    /// Turn clip 2 onto clip 1's heading (default false).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub match_heading: Option<bool>,
    #[command(flatten)]
    pub seam_plot: SeamPlotArgs,
    #[command(flatten)]
    pub out: ClipOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
    #[command(flatten)]
    pub ground: GroundArgs,
    #[command(flatten)]
    pub target: TargetArgs,
    #[command(flatten)]
    pub rest: SourceRestArgs,
}

/// `motionsmith blend`.
#[derive(Debug, Clone, Args)]
pub struct BlendArgs {
    /// Two or more BVH files of one skeleton (one of them may be `-`).
    #[arg(required = true, num_args = 2..)]
    pub inputs: Vec<PathBuf>,
    /// The clips' weights in order, comma separated (finite, >= 0;
    /// normalised). Default: equal weights.
    #[arg(long, value_delimiter = ',')]
    pub weights: Vec<f64>,
    /// Common frame count (default: the weighted mean length).
    #[arg(long)]
    pub frames: Option<usize>,
    /// Rotation mixing: slerp (default) or average.
    #[arg(long, value_parser = api_value::<Rotation>)]
    pub rotation: Option<Rotation>,
    /// auto (default: phase alignment when every clip is one cycle, else
    /// registration by footsteps when every clip's feet strike), phase,
    /// steps, dtw or off.
    #[arg(long, value_parser = api_value::<Align>)]
    pub align: Option<Align>,
    #[command(flatten)]
    pub out: ClipOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
    #[command(flatten)]
    pub ground: GroundArgs,
    #[command(flatten)]
    pub target: TargetArgs,
    #[command(flatten)]
    pub rest: SourceRestArgs,
}

/// `motionsmith evaluate`.
#[derive(Debug, Clone, Args)]
pub struct EvaluateArgs {
    /// The BVH file (`-` for stdin).
    pub input: PathBuf,
    /// First frame scored (default 0).
    #[arg(long)]
    pub start_frame: Option<usize>,
    /// One past the last frame scored (default: the clip's end).
    #[arg(long)]
    pub end_frame: Option<usize>,
    #[command(flatten)]
    pub out: JsonOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
    #[command(flatten)]
    pub contact: ContactArgs,
}

/// `motionsmith analyze`.
#[derive(Debug, Clone, Args)]
pub struct AnalyzeArgs {
    /// BVH files, or folders (every `.bvh` directly inside, in name order,
    /// labelled by the `labels.csv` in the folder, else in its parent,
    /// unless `--labels` is given).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Labels table: CSV like `bandai-namco-2/labels.csv` (a `file` column,
    /// then one column per attribute) or JSON `{file: {attribute: group}}`;
    /// rows match the clips by their path relative to the table's folder,
    /// else by file name.
    #[arg(long, value_name = "FILE")]
    pub labels: Option<PathBuf>,
    /// Frames per normalised cycle (default: the set's mean cycle length).
    #[arg(long)]
    pub frames: Option<usize>,
    /// mean (default) or none (the paper's formulation).
    #[arg(long, value_parser = api_value::<Centering>)]
    pub centering: Option<Centering>,
    /// Components kept (default 16, at most 200).
    #[arg(long)]
    pub components: Option<usize>,
    /// Joints to use, comma separated (default: all but the roots, toes and fingers).
    #[arg(long, value_delimiter = ',')]
    pub joints: Option<Vec<String>>,
    /// auto (default: extract one cycle per clip) or whole.
    #[arg(long, value_parser = api_value::<CycleMode>)]
    pub cycle: Option<CycleMode>,
    /// rotvec (default) or euler.
    #[arg(long, value_parser = api_value::<Representation>)]
    pub representation: Option<Representation>,
    /// Also train on each clip's mirror (left for right), its labels copied
    /// (default false).
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    pub mirror: Option<bool>,
    /// Also write the analysis (the JSON answer of POST /v1/analyze) to
    /// this file.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub out: JsonOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
}

/// `motionsmith emphasize`.
#[derive(Debug, Clone, Args)]
pub struct EmphasizeArgs {
    /// The clip to emphasise (`-` for stdin); without it, the model's mean walk.
    pub input: Option<PathBuf>,
    /// The exported model (from `motionsmith analyze` or GET
    /// /v1/models/{id}/export).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// Move toward a group, in standard deviations: ATTRIBUTE:TOWARD:AMOUNT
    /// (repeatable), e.g. `gender:female:3`.
    #[arg(long = "features", visible_alias = "feature", value_name = "ATTRIBUTE:TOWARD:AMOUNT", value_parser = feature_shift)]
    pub features: Vec<FeatureShiftIn>,
    /// Move along (shift) or multiply (scale) a component numbered from 1:
    /// INDEX:AMOUNT (repeatable).
    #[arg(long = "components", visible_alias = "component", value_name = "INDEX:AMOUNT", value_parser = component_shift)]
    pub components: Vec<ComponentShiftIn>,
    /// Cycle duration factor (default 1): 1.25 plays the cycle in 1/1.25 of its time.
    #[arg(long)]
    pub speed: Option<f64>,
    /// shift (default: standard deviations along an axis) or scale.
    #[arg(long, value_parser = api_value::<EmphasisMode>)]
    pub mode: Option<EmphasisMode>,
    /// Looped cycles in the output (default 1), the body advancing.
    #[arg(long)]
    pub cycles: Option<usize>,
    /// How to cut the input: auto or whole (default: the model's training setting).
    #[arg(long, value_parser = api_value::<CycleMode>)]
    pub cycle: Option<CycleMode>,
    #[command(flatten)]
    pub out: ClipOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
    #[command(flatten)]
    pub ground: GroundArgs,
    /// When the input is on another skeleton than the model's: any BVH file
    /// on the input's skeleton whose first frame is its rest pose.
    #[arg(long, value_name = "FILE")]
    pub bvh_rest: Option<PathBuf>,
    #[command(flatten)]
    pub target: TargetArgs,
}

/// `motionsmith score`.
#[derive(Debug, Clone, Args)]
pub struct ScoreArgs {
    /// The clip (`-` for stdin).
    pub input: PathBuf,
    /// The exported model.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// How to cut the input: auto or whole (default: the model's training setting).
    #[arg(long, value_parser = api_value::<CycleMode>)]
    pub cycle: Option<CycleMode>,
    /// When the input is on another skeleton than the model's: any BVH file
    /// on the input's skeleton whose first frame is its rest pose.
    #[arg(long, value_name = "FILE")]
    pub bvh_rest: Option<PathBuf>,
    #[command(flatten)]
    pub out: JsonOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
}

/// `motionsmith skeleton-map`.
#[derive(Debug, Clone, Args)]
pub struct SkeletonMapArgs {
    /// Any clip on the skeleton (`-` for stdin).
    pub input: PathBuf,
    /// A map (JSON object, bone -> joint) to check instead of finding one.
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    #[command(flatten)]
    pub out: JsonOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
}

/// `motionsmith retarget`.
#[derive(Debug, Clone, Args)]
pub struct RetargetArgs {
    /// The clip to retarget (`-` for stdin).
    pub input: PathBuf,
    /// Any clip on the target skeleton; its first frame is the rest pose.
    #[arg(long, value_name = "FILE")]
    pub target: PathBuf,
    /// The source's map (JSON), when its names are not recognised.
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// The target's map (JSON), likewise.
    #[arg(long, value_name = "FILE")]
    pub target_map: Option<PathBuf>,
    /// The target's rest pose: first_frame (default), t or a.
    #[arg(long, value_parser = api_value::<RestPoseParam>)]
    pub rest: Option<RestPoseParam>,
    /// Any BVH file on the input's skeleton whose first frame is its rest
    /// pose (default: the input's first frame).
    #[arg(long, value_name = "FILE")]
    pub bvh_rest: Option<PathBuf>,
    #[command(flatten)]
    pub out: ClipOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
    #[command(flatten)]
    pub ground: GroundArgs,
}

/// `motionsmith variations`.
#[derive(Debug, Clone, Args)]
pub struct VariationsArgs {
    /// The exported model.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// How many individuals (1..=100).
    #[arg(long)]
    pub count: usize,
    /// Seed of the draw (default 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Cycles of each walk (default 4, at most 20).
    #[arg(long)]
    pub cycles: Option<usize>,
    /// Condition an attribute: ATTRIBUTE:TOWARD:AMOUNT[:SPREAD] in standard
    /// deviations (repeatable), e.g. `gender:female:1.5:0.5`.
    #[arg(long = "features", visible_alias = "feature", value_name = "ATTRIBUTE:TOWARD:AMOUNT[:SPREAD]", value_parser = feature_condition)]
    pub features: Vec<FeatureConditionIn>,
    /// Condition the cycle duration: fast|slow:AMOUNT[:SPREAD] in standard
    /// deviations of the training cycle durations, e.g. `fast:1:0.3`.
    #[arg(long, value_name = "fast|slow:AMOUNT[:SPREAD]", value_parser = speed_condition)]
    pub speed: Option<SpeedConditionIn>,
    /// Write each walk to `DIR/variation-NNN.bvh` (and with `--report` the
    /// reports) instead of the endpoint's JSON answer on stdout.
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Also write the reports (a JSON array, in walk order) to this file.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub encoding: EncodingArgs,
    #[command(flatten)]
    pub ground: GroundArgs,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::command::{Cli, Command};
    use clap::Parser;

    fn operation(args: &[&str]) -> Operation {
        let cli = Cli::try_parse_from(args).expect("the arguments parse");
        match cli.into_command() {
            Command::Offline(op) => op,
            other => panic!("not an offline operation: {other:?}"),
        }
    }

    #[test]
    fn a_boolean_flag_before_the_input_does_not_swallow_it() {
        let Operation::Loop(a) = operation(&[
            "motionsmith",
            "loop",
            "--method",
            "spline",
            "--extract-cycle",
            "walk.bvh",
        ]) else {
            panic!("loop parses as loop");
        };
        assert_eq!(a.extract_cycle, Some(true));
        assert_eq!(a.method, Some(Method::Spline));
        assert_eq!(a.input, PathBuf::from("walk.bvh"));
        assert_eq!((a.m, a.cycles, a.out.json), (None, None, false));
        let Operation::ExtractCycle(a) =
            operation(&["motionsmith", "extract-cycle", "--refine-cut=false", "-"])
        else {
            panic!("extract-cycle parses as extract-cycle");
        };
        assert_eq!((a.refine_cut, a.trim_end), (Some(false), None));
        assert_eq!(a.input, PathBuf::from("-"));
    }

    #[test]
    fn shifts_parse_and_bad_ones_are_refused() {
        let f = feature_shift("gender:female:3").expect("parses");
        assert_eq!(
            (f.attribute.as_str(), f.toward.as_str(), f.amount),
            ("gender", "female", 3.0)
        );
        let f = feature_shift("style:a:b:-1.5").expect("the group may hold a colon");
        assert_eq!((f.toward.as_str(), f.amount), ("a:b", -1.5));
        for bad in [
            "gender",
            "gender:female",
            ":female:3",
            "gender::3",
            "gender:female:x",
        ] {
            assert!(feature_shift(bad).is_err(), "{bad}");
        }
        let c = component_shift("2:1.5").expect("parses");
        assert_eq!((c.index, c.amount), (2, 1.5));
        for bad in ["2", "x:1", "2:y", "-1:2"] {
            assert!(component_shift(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn conditions_parse_with_and_without_a_spread() {
        let f = feature_condition("gender:female:1.5:0.5").expect("parses");
        assert_eq!(
            (f.attribute.as_str(), f.toward.as_str(), f.amount, f.spread),
            ("gender", "female", 1.5, Some(0.5))
        );
        let f = feature_condition("gender:female:-2").expect("no spread");
        assert_eq!(
            (f.toward.as_str(), f.amount, f.spread),
            ("female", -2.0, None)
        );
        let f = feature_condition("style:a:b:1").expect("a colon in the group");
        assert_eq!((f.toward.as_str(), f.amount), ("a:b", 1.0));
        for bad in [
            "gender",
            "gender:female",
            ":female:1",
            "gender::1",
            "gender:f:x",
        ] {
            assert!(feature_condition(bad).is_err(), "{bad}");
        }
        let s = speed_condition("fast:1:0.3").expect("parses");
        assert_eq!(
            (s.toward, s.amount, s.spread),
            (PaceIn::Fast, 1.0, Some(0.3))
        );
        let s = speed_condition("slow:0.5").expect("no spread");
        assert_eq!((s.toward, s.spread), (PaceIn::Slow, None));
        for bad in ["fast", "quick:1", "fast:x", "fast:1:y:2"] {
            assert!(speed_condition(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn enum_values_are_the_apis_spellings() {
        assert_eq!(
            api_value::<Method>("inertialization"),
            Ok(Method::Inertialization)
        );
        assert_eq!(api_value::<CycleMode>("whole"), Ok(CycleMode::Whole));
        let e = api_value::<Rotation>("lerp").unwrap_err();
        assert!(e.contains("slerp") && e.contains("average"), "{e}");
    }
}

/// `LEFT:RIGHT`, e.g. `Shoulder_L:Shoulder_R`.
fn joint_pair(text: &str) -> Result<[String; 2], String> {
    match text.split_once(':') {
        Some((l, r)) if !l.is_empty() && !r.is_empty() && !r.contains(':') => {
            Ok([l.to_string(), r.to_string()])
        }
        _ => Err(format!(
            "`{text}`: expected LEFT:RIGHT joint names, e.g. Shoulder_L:Shoulder_R"
        )),
    }
}

/// `motionsmith mirror`.
#[derive(Debug, Clone, Args)]
pub struct MirrorArgs {
    /// The BVH file (`-` for stdin).
    pub input: PathBuf,
    /// A left/right pair as `LEFT:RIGHT` (repeat the flag, or separate by
    /// commas); given pairs are the only ones swapped (default: found by
    /// name).
    #[arg(long, value_delimiter = ',', value_parser = joint_pair)]
    pub pairs: Vec<[String; 2]>,
    /// The world axis the reflection negates: x, y or z (default: the
    /// horizontal axis nearest the pairs' left-to-right direction).
    #[arg(long, value_parser = api_value::<MirrorAxis>)]
    pub axis: Option<MirrorAxis>,
    #[command(flatten)]
    pub out: ClipOutput,
    #[command(flatten)]
    pub limits: ParserLimits,
}
