//! `POST /v1/inspect`: a clip's skeleton and timing, or (`?format=bvh`) the
//! clip written back, which makes the endpoint a round-trip check.

use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{ClipInput, blocking};
use super::output::{FormatParam, OutputFormat, bvh_text};
use super::problems::ClipProblems;
use crate::domain::bvh;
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
/// back by the service's lossless writer.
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
            )
        ),
        ClipProblems,
    )
)]
async fn inspect(
    format: OutputFormat,
    ClipInput { bvh, .. }: ClipInput<NoOptions>,
) -> Result<Response, Problem> {
    blocking(move || {
        Ok::<_, Problem>(match format.0 {
            ClipFormat::Bvh => bvh_text(bvh::write(&bvh)),
            ClipFormat::Json => axum::Json(InspectResponse::from(&bvh)).into_response(),
        })
    })
    .await
}
