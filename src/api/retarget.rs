//! `POST /v1/skeleton/map` and `POST /v1/retarget`: humanoid maps and
//! retargeting ([`crate::ops::retarget`]).

use axum::extract::State;
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{JsonBody, blocking};
use super::output::{FormatParam, OutputFormat};
use super::problems::ClipProblems;
use crate::ops::answer::ClipResponse;
use crate::ops::problem::Problem;
use crate::ops::retarget::{RetargetBody, RetargetReportOut, SkeletonMapBody, SkeletonMapResponse};

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(skeleton_map))
        .routes(routes!(retarget))
}

/// Find a skeleton's humanoid map.
///
/// Canonical bones (VRM-style: `hips`, `spine`, `chest`, `neck`, `head`,
/// `leftUpperArm`, ...) to joint names, recognised for the Bandai, CMU and
/// Mixamo naming families, with the bones and joints left out. With `map`,
/// checks that map instead. A skeleton whose names are not recognised is a
/// 422 `skeleton/unmapped-bones` listing the bones it could not map: send
/// a corrected map back as `map` or `target_map`.
#[utoipa::path(
    post,
    path = "/v1/skeleton/map",
    tag = "edit",
    request_body(content = SkeletonMapBody, content_type = "application/json"),
    responses(
        (status = 200, description = "The map and what it leaves out", body = SkeletonMapResponse),
        ClipProblems,
    )
)]
async fn skeleton_map(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<SkeletonMapBody>,
) -> Result<Response, Problem> {
    blocking(move || Ok::<_, Problem>(axum::Json(body.run(&state.limits)?).into_response())).await
}

/// Retarget a clip onto another skeleton.
///
/// `target` is any clip on the target skeleton: its hierarchy, and its first
/// frame (or `rest: t` / `a`) as the rest pose. Each mapped bone takes the
/// source bone's world direction and roll, unmapped target joints keep
/// their rest rotation, the root's travel and height scale by the ratio of
/// leg lengths, and foot locking (default on) keeps the feet planted.
#[utoipa::path(
    post,
    path = "/v1/retarget",
    tag = "edit",
    params(FormatParam),
    request_body(content = RetargetBody, content_type = "application/json"),
    responses(
        (status = 200, description = "The clip on the target skeleton and the report",
            content(
                (ClipResponse<RetargetReportOut> = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ClipProblems,
    )
)]
async fn retarget(
    State(state): State<AppState>,
    format: OutputFormat,
    JsonBody(body): JsonBody<RetargetBody>,
) -> Result<Response, Problem> {
    let output = format.with_body(&body.output);
    blocking(move || body.run(&state.limits)?.render(&output)).await
}
