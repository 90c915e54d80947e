//! The command line's humanoid-skeleton commands: `skeleton-map` and
//! `retarget`.

use std::path::Path;

use super::args::{RetargetArgs, SkeletonMapArgs, SourceRestArgs, TargetArgs};
use super::{Failure, Reader, Sources, display, emit_clip, emit_json};
use crate::domain::bvh::BvhLimits;
use crate::ops::problem::Problem;
use crate::ops::retarget::{RetargetBody, SkeletonMapBody, SourceRestParam, TargetParams};

/// A humanoid map file (JSON), or none.
fn read_map(
    reader: &mut Reader,
    path: Option<&Path>,
) -> Result<Option<crate::domain::humanoid::HumanoidMap>, Failure> {
    let Some(path) = path else {
        return Ok(None);
    };
    let bytes = reader.bytes(path)?;
    serde_json::from_slice(&bytes).map(Some).map_err(|e| {
        Sources::one(path).failure(
            Problem::bad_request(format!("not a humanoid map: {e}"))
                .with_type("skeleton/invalid-map"),
        )
    })
}

pub(super) fn skeleton_map(a: SkeletonMapArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let mut reader = Reader::default();
    let body = SkeletonMapBody {
        bvh: reader.text(&a.input, &limits)?,
        map: read_map(&mut reader, a.map.as_deref())?,
    };
    let answer = body
        .run(&limits)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_json(&a.out, &answer)
}

pub(super) fn retarget(a: RetargetArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let mut reader = Reader::default();
    let body = RetargetBody {
        bvh: reader.text(&a.input, &limits)?,
        target: reader.text(&a.target, &limits)?,
        map: read_map(&mut reader, a.map.as_deref())?,
        target_map: read_map(&mut reader, a.target_map.as_deref())?,
        rest: a.rest,
        bvh_rest: optional_text(&mut reader, a.bvh_rest.as_deref(), &limits)?,
        ground: a.ground.params(),
        output: a.out.encoding.options(),
    };
    let sources = Sources::fields(vec![
        ("bvh".into(), display(&a.input)),
        ("target".into(), display(&a.target)),
    ]);
    let answer = body.run(&limits).map_err(|e| sources.failure(e))?;
    emit_clip(&a.out, &answer, None)
}

/// The text of an optional BVH file.
pub(super) fn optional_text(
    reader: &mut Reader,
    path: Option<&Path>,
    limits: &BvhLimits,
) -> Result<Option<String>, Failure> {
    path.map(|p| reader.text(p, limits)).transpose()
}

/// The edits' `target` options from their flags (files read here).
pub(super) fn target_params(
    reader: &mut Reader,
    a: &TargetArgs,
    limits: &BvhLimits,
) -> Result<TargetParams, Failure> {
    Ok(TargetParams {
        target: optional_text(reader, a.target.as_deref(), limits)?,
        target_map: read_map(reader, a.target_map.as_deref())?,
        target_rest: a.target_rest,
    })
}

/// The edits' `bvh_rest` from `--bvh-rest` (the file read here).
pub(super) fn source_rest(
    reader: &mut Reader,
    a: &SourceRestArgs,
    limits: &BvhLimits,
) -> Result<SourceRestParam, Failure> {
    Ok(SourceRestParam {
        bvh_rest: optional_text(reader, a.bvh_rest.as_deref(), limits)?,
    })
}
