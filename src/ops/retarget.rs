//! Humanoid maps and retargeting (`domain::humanoid`, `domain::retarget`):
//! `POST /v1/skeleton/map`, `POST /v1/retarget` and the CLI subcommands
//! `skeleton-map` and `retarget`.
//!
//! Maps are plain JSON objects from canonical bone (`hips`,
//! `leftUpperLeg`, ...) to joint name; the map answer is the form a client
//! corrects and sends back as `map` or `target_map`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::{ClipAnswer, OutputOptions};
use super::ground::{self, Ground, GroundOut, GroundParams, GroundPlan};
use super::parse_clip;
use super::problem::Problem;
use crate::domain::bvh::{Bvh, BvhLimits};
use crate::domain::contact::{self, FeetSpec, FootPaths};
use crate::domain::gait::GaitModel;
use crate::domain::humanoid::{self, Bone, HumanoidMap, MapError, ResolvedMap};
use crate::domain::retarget::{self, RestPose, RetargetError, RetargetOptions, RetargetReport};

impl From<MapError> for Problem {
    fn from(e: MapError) -> Self {
        let detail = e.to_string();
        match e {
            MapError::Incomplete { .. } => {
                Problem::unprocessable(detail).with_type("skeleton/unmapped-bones")
            }
            _ => Problem::unprocessable(detail).with_type("skeleton/invalid-map"),
        }
    }
}

impl From<RetargetError> for Problem {
    fn from(e: RetargetError) -> Self {
        match e {
            RetargetError::Contact(c) => c.into(),
            _ => Problem::unprocessable(e.to_string()).with_type("retarget/unusable-skeleton"),
        }
    }
}

/// A humanoid map: canonical bone -> joint name, e.g.
/// `{"hips": "Hips", "leftUpperLeg": "LeftUpLeg", ...}`. Bones: `hips`,
/// `spine`, `chest`, `neck`, `head`, and `left`/`right` + `Shoulder`,
/// `UpperArm`, `LowerArm`, `Hand`, `UpperLeg`, `LowerLeg`, `Foot`, `Toes`.
#[allow(dead_code)]
#[derive(ToSchema)]
#[schema(as = HumanoidMap, value_type = Object)]
pub struct HumanoidMapDoc(());

/// The skeleton-map request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct SkeletonMapBody {
    /// Any clip on the skeleton (BVH text).
    pub bvh: String,
    /// A map to check instead of finding one from the names.
    #[serde(default)]
    #[schema(value_type = Option<HumanoidMapDoc>)]
    pub map: Option<HumanoidMap>,
}

/// The map of a skeleton and what it leaves out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SkeletonMapResponse {
    /// Canonical bone -> joint name.
    #[schema(value_type = HumanoidMapDoc)]
    pub map: HumanoidMap,
    /// Canonical bones without a joint (none of them required).
    pub unmapped_bones: Vec<String>,
    /// Joints no bone names (they keep their rest rotation on a target).
    pub unmapped_joints: Vec<String>,
}

fn names(bones: &[Bone]) -> Vec<String> {
    bones.iter().map(|b| b.name().to_string()).collect()
}

impl SkeletonMapBody {
    /// The map found (or the one given, checked); 422
    /// `skeleton/unmapped-bones` listing the bones without a joint when a
    /// required one is missing.
    pub fn run(&self, limits: &BvhLimits) -> Result<SkeletonMapResponse, Problem> {
        let clip = parse_clip(&self.bvh, limits).map_err(|e| e.in_field("bvh"))?;
        let resolved =
            humanoid::resolve(&clip, self.map.as_ref()).map_err(|e| map_problem(e, "map"))?;
        Ok(SkeletonMapResponse {
            unmapped_bones: names(&resolved.unmapped_bones),
            unmapped_joints: resolved.unmapped_joints,
            map: resolved.map,
        })
    }
}

/// A map error as a problem, in field `field` when the map was given.
fn map_problem(e: MapError, field: &str) -> Problem {
    let given = !matches!(e, MapError::Incomplete { .. });
    let p = Problem::from(e);
    if given { p.in_field(field) } else { p }
}

/// Which pose of the target its unmapped joints keep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RestPoseParam {
    /// The target's first frame as it is (the default).
    #[default]
    FirstFrame,
    /// Spine upright, legs straight down, arms level out to the sides.
    T,
    /// As `t` with the arms 45 degrees down.
    A,
}

impl From<RestPoseParam> for RestPose {
    fn from(r: RestPoseParam) -> Self {
        match r {
            RestPoseParam::FirstFrame => RestPose::FirstFrame,
            RestPoseParam::T => RestPose::T,
            RestPoseParam::A => RestPose::A,
        }
    }
}

/// The retarget request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct RetargetBody {
    /// The clip to retarget (BVH text).
    pub bvh: String,
    /// Any clip on the target skeleton (BVH text): its hierarchy, and its
    /// first frame as the rest pose.
    pub target: String,
    /// The source's map, when its names are not recognised.
    #[serde(default)]
    #[schema(value_type = Option<HumanoidMapDoc>)]
    pub map: Option<HumanoidMap>,
    /// The target's map, likewise.
    #[serde(default)]
    #[schema(value_type = Option<HumanoidMapDoc>)]
    pub target_map: Option<HumanoidMap>,
    /// `first_frame` (default), `t` or `a`.
    #[serde(default)]
    pub rest: Option<RestPoseParam>,
    /// Any clip on `bvh`'s skeleton whose first frame is that skeleton's
    /// rest pose (default: `bvh`'s own first frame). Bone rolls are matched
    /// between the two rest poses, so give each skeleton one rest pose: a
    /// clip retargeted away and back with them returns unchanged.
    #[serde(default)]
    pub bvh_rest: Option<String>,
    /// Ground options; the target's ankle joints come from its map unless
    /// `left_foot`/`right_foot` name them.
    #[serde(flatten)]
    pub ground: GroundParams,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// What retargeting did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RetargetReportOut {
    /// Bones whose motion went onto the target.
    pub transferred: Vec<String>,
    /// Bones mapped on the source only (their motion is dropped).
    pub source_only: Vec<String>,
    /// Target joints kept at their rest rotation.
    pub rest_joints: Vec<String>,
    /// Target leg length over source leg length: the root's travel and
    /// height are multiplied by it.
    pub scale: f64,
    /// Hip to knee to ankle of the left leg at rest, source units.
    pub source_leg_length: f64,
    /// The same on the target, target units.
    pub target_leg_length: f64,
    pub rest: RestPoseParam,
    /// The maps used.
    #[schema(value_type = HumanoidMapDoc)]
    pub map: HumanoidMap,
    #[schema(value_type = HumanoidMapDoc)]
    pub target_map: HumanoidMap,
    /// Contacts and foot locking on the result (absent with `contacts:
    /// false`, `foot_lock: false` and `root_motion: keep`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundOut>,
}

/// A clip on another skeleton, retargeted: the clip on `target`, the
/// maps and the domain's report. Used by retarget and by the edits'
/// `target`.
pub struct Retargeted {
    pub clip: Bvh,
    pub map: ResolvedMap,
    pub target_map: ResolvedMap,
    pub report: RetargetReport,
}

impl Retargeted {
    /// Where foot locking on the target (feet `target_feet`) makes its
    /// feet go: the feet of `source` (the clip retargeted) scaled onto it
    /// ([`retarget::source_feet_on_target`]).
    pub fn source_feet(&self, source: &Bvh, target_feet: &FeetSpec) -> Option<FootPaths> {
        retarget::source_feet_on_target(
            source,
            &self.map,
            &self.clip,
            target_feet,
            self.report.scale,
        )
    }
}

/// `clip` onto `target` with the maps given or found (errors name `field`
/// and `target_field`), no foot locking (the caller's ground plan does it).
/// `source_rest` is a clip on `clip`'s skeleton whose first frame is that
/// skeleton's rest pose (default `clip`'s first frame).
pub fn retarget_clip(
    clip: &Bvh,
    map: Option<&HumanoidMap>,
    target: &Bvh,
    target_map: Option<&HumanoidMap>,
    rest: RestPose,
    source_rest: Option<&Bvh>,
) -> Result<Retargeted, Problem> {
    let map = humanoid::resolve(clip, map)
        .map_err(|e| in_field_if_unset(map_problem(e, "map"), "bvh"))?;
    let target_map = humanoid::resolve(target, target_map)
        .map_err(|e| in_field_if_unset(map_problem(e, "target_map"), "target"))?;
    let o = RetargetOptions {
        rest,
        foot_lock: None,
        source_rest: source_rest.map(|r| r.frame(0).to_vec()),
    };
    let (out, report) = retarget::retarget(clip, &map, target, &target_map, &o)?;
    Ok(Retargeted {
        clip: out,
        map,
        target_map,
        report,
    })
}

/// The rest clip `text` of field `field`, which must be on `clip`'s
/// skeleton and have a frame.
pub fn parse_rest_of(
    text: Option<&str>,
    clip: &Bvh,
    field: &str,
    limits: &BvhLimits,
) -> Result<Option<Bvh>, Problem> {
    let Some(text) = text else {
        return Ok(None);
    };
    let rest = parse_clip(text, limits).map_err(|e| e.in_field(field))?;
    if !rest.same_skeleton(clip) || rest.frames == 0 {
        return Err(Problem::unprocessable(format!(
            "`{field}` must be a clip with a frame on the skeleton of the clip it is the rest pose of"
        ))
        .with_type("retarget/unusable-skeleton")
        .in_field(field));
    }
    Ok(Some(rest))
}

/// `p` in `field` unless it names a field already.
fn in_field_if_unset(p: Problem, field: &str) -> Problem {
    if p.field.is_some() {
        p
    } else {
        p.in_field(field)
    }
}

impl RetargetBody {
    /// Runs the retarget: the clip on the target skeleton, then the ground
    /// plan (foot locking by default) on it.
    pub fn run(&self, limits: &BvhLimits) -> Result<ClipAnswer<RetargetReportOut>, Problem> {
        let clip = parse_clip(&self.bvh, limits).map_err(|e| e.in_field("bvh"))?;
        let target = parse_clip(&self.target, limits).map_err(|e| e.in_field("target"))?;
        let rest = self.rest.unwrap_or_default();
        let source_rest = parse_rest_of(self.bvh_rest.as_deref(), &clip, "bvh_rest", limits)?;
        let done = retarget_clip(
            &clip,
            self.map.as_ref(),
            &target,
            self.target_map.as_ref(),
            rest.into(),
            source_rest.as_ref(),
        )?;
        let mut plan = self.ground.plan();
        let feet = feet_of(&done.target_map);
        plan.feet.left = plan.feet.left.clone().or(feet.left);
        plan.feet.right = plan.feet.right.clone().or(feet.right);
        let paths = done.source_feet(&clip, &plan.feet);
        let (out, ground) =
            ground::apply_following(done.clip, &plan, Ground::on(None), paths.as_ref())?;
        let r = &done.report;
        Ok(ClipAnswer {
            clip: out,
            report: RetargetReportOut {
                transferred: names(&r.transferred),
                source_only: names(&r.source_only),
                rest_joints: r.rest_joints.clone(),
                scale: r.scale,
                source_leg_length: r.source_leg_length,
                target_leg_length: r.target_leg_length,
                rest,
                map: done.map.map,
                target_map: done.target_map.map,
                ground,
            },
            plot: None,
        })
    }
}

/// How a clip on another skeleton was brought onto a model's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RetargetedInto {
    /// Bones whose motion went onto the model's skeleton.
    pub transferred: Vec<String>,
    /// Model leg length over the clip's: the root's travel and height were
    /// multiplied by it.
    pub scale: f64,
    /// The clip's map (found from its names).
    #[schema(value_type = HumanoidMapDoc)]
    pub map: HumanoidMap,
}

/// `clip` as is when it is on `model`'s skeleton, else retargeted into it
/// (the model's reference cycle as target, its first frame the rest pose;
/// `rest` the first frame of which is the rest pose of `clip`'s skeleton,
/// default `clip`'s first frame; feet locked) with what was done.
pub fn into_skeleton_of(
    clip: Bvh,
    model: &GaitModel,
    rest: Option<&Bvh>,
) -> Result<(Bvh, Option<RetargetedInto>), Problem> {
    let reference = model_reference(model)?;
    if clip.same_skeleton(&reference) {
        return Ok((clip, None));
    }
    let done = retarget_clip(&clip, None, &reference, None, RestPose::FirstFrame, rest)?;
    let clip = if done.clip.frames >= 3 {
        let o = contact::FootLockOptions::default();
        let feet = feet_of(&done.target_map);
        let locked = match done.source_feet(&clip, &feet) {
            Some(paths) => contact::foot_lock_following(&done.clip, &feet, None, None, &o, &paths),
            None => contact::foot_lock(&done.clip, &feet, None, None, &o),
        };
        locked.map(|(locked, _)| locked).unwrap_or(done.clip)
    } else {
        done.clip
    };
    Ok((
        clip,
        Some(RetargetedInto {
            transferred: names(&done.report.transferred),
            scale: done.report.scale,
            map: done.map.map,
        }),
    ))
}

/// The model's reference cycle, whose first frame is the rest pose of the
/// model's skeleton: score retargets into it and emphasize delivers from it.
pub fn model_reference(model: &GaitModel) -> Result<Bvh, Problem> {
    model
        .reference()
        .map_err(|e| Problem::unprocessable(e.to_string()).with_type("models/invalid"))
}

/// The ankle joints a map names.
fn feet_of(map: &ResolvedMap) -> FeetSpec {
    let foot = |b: Bone| map.map.joint(b).map(str::to_string);
    FeetSpec {
        left: foot(Bone::LeftFoot),
        right: foot(Bone::RightFoot),
    }
}

/// The skeleton an edit's result is delivered on: `target` on loop,
/// connect, blend and emphasize.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct TargetParams {
    /// Deliver the result on this skeleton: any clip on it (BVH text). The
    /// result is retargeted onto it as `POST /v1/retarget` does, then the
    /// ground options run on the target (its feet from `target_map`, on its
    /// own floor). Default: the input's skeleton.
    #[serde(default)]
    pub target: Option<String>,
    /// The target's map, when its names are not recognised.
    #[serde(default)]
    #[schema(value_type = Option<HumanoidMapDoc>)]
    pub target_map: Option<HumanoidMap>,
    /// The target's rest pose: `first_frame` (default), `t` or `a`.
    #[serde(default)]
    pub target_rest: Option<RestPoseParam>,
}

/// The input skeleton's rest pose for loop, connect and blend delivered on
/// `target` (emphasize has its own `bvh_rest`: its input may be on yet
/// another skeleton).
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct SourceRestParam {
    /// With `target`: any clip on the input's skeleton whose first frame is
    /// that skeleton's rest pose (default: the result's own first frame).
    /// Bone rolls are matched between the two rest poses, as with
    /// `bvh_rest` of `POST /v1/retarget`.
    #[serde(default)]
    pub bvh_rest: Option<String>,
}

impl SourceRestParam {
    /// The rest clip, checked to be on `clip`'s skeleton (field
    /// `bvh_rest`), or `None` without one.
    pub fn parse(&self, clip: &Bvh, limits: &BvhLimits) -> Result<Option<Bvh>, Problem> {
        parse_rest_of(self.bvh_rest.as_deref(), clip, "bvh_rest", limits)
    }
}

/// How an edit's result was delivered on the `target` skeleton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RetargetedOnto {
    /// Bones whose motion went onto the target.
    pub transferred: Vec<String>,
    /// Target joints kept at their rest rotation.
    pub rest_joints: Vec<String>,
    /// Target leg length over the input's: the root's travel and height
    /// were multiplied by it.
    pub scale: f64,
    /// The target's map used.
    #[schema(value_type = HumanoidMapDoc)]
    pub target_map: HumanoidMap,
}

/// An edit's answer: the clip, its ground report and, with a target, how
/// it got there.
pub type Delivered = (Bvh, Option<GroundOut>, Option<RetargetedOnto>);

impl TargetParams {
    /// The target clip (field `target`), or `None` without one.
    pub fn parse(&self, limits: &BvhLimits) -> Result<Option<Bvh>, Problem> {
        self.target
            .as_deref()
            .map(|t| parse_clip(t, limits).map_err(|e| e.in_field("target")))
            .transpose()
    }

    /// The last step of an edit: `clip` (its result on the input's
    /// skeleton, whose rest pose is `source_rest`'s first frame, default
    /// `clip`'s) onto `target` when there is one, then the ground `plan`:
    /// on the target with its own feet and floor, else as `at` says.
    pub fn deliver(
        &self,
        target: Option<&Bvh>,
        clip: Bvh,
        source_rest: Option<&Bvh>,
        plan: &GroundPlan,
        at: Ground<'_>,
    ) -> Result<Delivered, Problem> {
        let Some(target) = target else {
            let (clip, ground) = ground::apply(clip, plan, at)?;
            return Ok((clip, ground, None));
        };
        let rest = self.target_rest.unwrap_or_default();
        let done = retarget_clip(
            &clip,
            None,
            target,
            self.target_map.as_ref(),
            rest.into(),
            source_rest,
        )?;
        // `left_foot`/`right_foot` name the input's joints.
        let on_target = GroundPlan {
            feet: feet_of(&done.target_map),
            ..plan.clone()
        };
        let at = Ground { floors: None, ..at };
        let paths = done.source_feet(&clip, &on_target.feet);
        let (out, ground) = ground::apply_following(done.clip, &on_target, at, paths.as_ref())?;
        let onto = RetargetedOnto {
            transferred: names(&done.report.transferred),
            rest_joints: done.report.rest_joints,
            scale: done.report.scale,
            target_map: done.target_map.map,
        };
        Ok((out, ground, Some(onto)))
    }
}
