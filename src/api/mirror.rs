//! `POST /v1/mirror`: a clip reflected left for right
//! ([`crate::ops::mirror`]).

use axum::response::Response;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{ClipInput, blocking};
use super::output::{FormatParam, OutputFormat};
use super::problems::ClipProblems;
use crate::ops::answer::ClipResponse;
use crate::ops::mirror::{MirrorParams, MirrorReport, MirrorRequest};
use crate::ops::problem::Problem;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(mirror))
}

/// Mirror a clip left for right.
///
/// Reflects the motion across a vertical world plane and swaps the
/// channels of left/right joint pairs (found by name, or given), on the
/// clip's own skeleton. Raw BVH takes `axis` in the query; `pairs` needs
/// the JSON body.
#[utoipa::path(
    post,
    path = "/v1/mirror",
    tag = "edit",
    params(FormatParam),
    request_body(
        description = "JSON with `bvh` and options, or raw BVH with `axis` in the query.",
        content(
            (MirrorRequest = "application/json"),
            (String = "text/plain"),
            (String = "application/octet-stream"),
        )
    ),
    responses(
        (status = 200, description = "The mirrored clip and report",
            content(
                (ClipResponse<MirrorReport> = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ClipProblems,
    )
)]
async fn mirror(
    format: OutputFormat,
    ClipInput {
        bvh,
        options,
        output,
    }: ClipInput<MirrorParams>,
) -> Result<Response, Problem> {
    let output = format.with_body(&output);
    blocking(move || options.mirror(&bvh)?.render(&output)).await
}
