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
use super::ground::{self, Ground, GroundOut, GroundParams};
use super::parse_clip;
use super::problem::Problem;
use crate::domain::bvh::{Bvh, BvhLimits};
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

/// `clip` onto `target` with the maps given or found (errors name `field`
/// and `target_field`), no foot locking (the caller's ground plan does it).
pub fn retarget_clip(
    clip: &Bvh,
    map: Option<&HumanoidMap>,
    target: &Bvh,
    target_map: Option<&HumanoidMap>,
    rest: RestPose,
) -> Result<Retargeted, Problem> {
    let map = humanoid::resolve(clip, map)
        .map_err(|e| in_field_if_unset(map_problem(e, "map"), "bvh"))?;
    let target_map = humanoid::resolve(target, target_map)
        .map_err(|e| in_field_if_unset(map_problem(e, "target_map"), "target"))?;
    let o = RetargetOptions {
        rest,
        foot_lock: None,
    };
    let (out, report) = retarget::retarget(clip, &map, target, &target_map, &o)?;
    Ok(Retargeted {
        clip: out,
        map,
        target_map,
        report,
    })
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
        let done = retarget_clip(
            &clip,
            self.map.as_ref(),
            &target,
            self.target_map.as_ref(),
            rest.into(),
        )?;
        let mut plan = self.ground.plan();
        let foot = |b: Bone| done.target_map.map.joint(b).map(str::to_string);
        plan.feet.left = plan.feet.left.clone().or_else(|| foot(Bone::LeftFoot));
        plan.feet.right = plan.feet.right.clone().or_else(|| foot(Bone::RightFoot));
        let (out, ground) = ground::apply(done.clip, &plan, Ground::on(None))?;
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
/// (the model's reference cycle as target, its first frame the rest pose,
/// feet locked) with what was done.
pub fn into_skeleton_of(
    clip: Bvh,
    model: &crate::domain::gait::GaitModel,
) -> Result<(Bvh, Option<RetargetedInto>), Problem> {
    let reference = model
        .reference()
        .map_err(|e| Problem::unprocessable(e.to_string()).with_type("models/invalid"))?;
    if clip.same_skeleton(&reference) {
        return Ok((clip, None));
    }
    let done = retarget_clip(&clip, None, &reference, None, RestPose::FirstFrame)?;
    let spec = crate::domain::contact::FeetSpec {
        left: done
            .target_map
            .map
            .joint(Bone::LeftFoot)
            .map(str::to_string),
        right: done
            .target_map
            .map
            .joint(Bone::RightFoot)
            .map(str::to_string),
    };
    let clip = if done.clip.frames >= 3 {
        let o = crate::domain::contact::FootLockOptions::default();
        crate::domain::contact::foot_lock(&done.clip, &spec, None, None, &o)
            .map(|(locked, _)| locked)
            .unwrap_or(done.clip)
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
