//! `POST /v1/inspect`: a clip's skeleton and timing, or (`?format=bvh`) the
//! clip written back, which makes the endpoint a round-trip check.

use axum::response::Response;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{ClipInput, blocking};
use super::output::{FormatParam, OutputFormat, encoded};
use super::problems::ClipProblems;
use crate::ops::answer::ClipFormat;
use crate::ops::inspect::{BvhRequest, InspectResponse, NoOptions};
use crate::ops::problem::Problem;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(inspect))
}

/// Summarise a clip.
///
/// Takes JSON `{"bvh": "..."}` or the BVH itself as the body. With
/// `?format=bvh` (or `Accept: text/plain`) the answer is the clip written
/// back by the service's lossless writer (`bvh_form=portable`: in the
/// portable form); `format=gltf` or `glb` gives the clip as glTF.
#[utoipa::path(
    post,
    path = "/v1/inspect",
    tag = "clips",
    params(FormatParam),
    request_body(
        description = "The clip: JSON with a `bvh` field, or raw BVH text.",
        content(
            (BvhRequest = "application/json"),
            (String = "text/plain"),
            (String = "application/octet-stream"),
        )
    ),
    responses(
        (status = 200, description = "The clip's summary, or the clip written back",
            content(
                (InspectResponse = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ClipProblems,
    )
)]
async fn inspect(
    format: OutputFormat,
    ClipInput { bvh, output, .. }: ClipInput<NoOptions>,
) -> Result<Response, Problem> {
    let output = format.with_body(&output);
    let answer = move || {
        let summary =
            || serde_json::to_vec(&InspectResponse::from(&bvh)).map_err(Problem::internal);
        output.encode_clip(&bvh, summary).map(encoded)
    };
    // The summary is a few microseconds of work (one entry per joint): a
    // second hop to the blocking pool would cost more than it. Writing the
    // clip (BVH, glTF) is work in proportion to the frames and goes there.
    if output.format == ClipFormat::Json {
        answer()
    } else {
        blocking(answer).await
    }
}
