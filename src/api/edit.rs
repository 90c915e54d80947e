//! `POST /v1/loop`, `/v1/connect`, `/v1/blend` and `/v1/evaluate`: the
//! editor's operations and the C and D scores (`domain::edit`,
//! `domain::evaluate`). Handlers extract the request, run the operation of
//! [`crate::ops::edit`] on the blocking pool and render its answer.

use axum::extract::State;
use axum::response::Response;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{Budget, ClipInput, JsonBody, blocking};
use super::output::{FormatParam, OutputFormat};
use super::plots::{PlotParam, plot_requested};
use super::problems::ClipProblems;
use crate::ops::answer::ClipResponse;
use crate::ops::edit::{
    BlendReport, BlendRequest, ConnectReport, ConnectRequest, EvaluateParams, EvaluateRequest,
    EvaluateResponse, LoopParams, LoopReport, LoopRequest,
};
use crate::ops::problem::Problem;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(loop_clip))
        .routes(routes!(connect))
        .routes(routes!(blend))
        .routes(routes!(evaluate_clip))
}

/// Loop a one-cycle clip.
///
/// Repairs the seam from the last frames back to the first (Lagrange,
/// spline, inertialization, or `auto`, which scores all), and repeats the
/// cycle with the root advancing.
#[utoipa::path(
    post,
    path = "/v1/loop",
    tag = "edit",
    params(FormatParam, PlotParam),
    request_body(
        description = "JSON with `bvh` and options, or raw BVH with options in the query.",
        content(
            (LoopRequest = "application/json"),
            (String = "text/plain"),
            (String = "application/octet-stream"),
        )
    ),
    responses(
        (status = 200, description = "The looped clip and report",
            content(
                (ClipResponse<LoopReport> = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ClipProblems,
    )
)]
async fn loop_clip(
    State(state): State<AppState>,
    budget: Budget,
    format: OutputFormat,
    query: PlotParam,
    ClipInput {
        bvh,
        mut options,
        output,
    }: ClipInput<LoopParams>,
) -> Result<Response, Problem> {
    let output = format.with_body(&output);
    options.plot = Some(plot_requested(options.plot, query.plot, output.format)?);
    options.plot_channel = options.plot_channel.or(query.plot_channel);
    budget
        .run(move |stop| options.loop_clip(bvh, &state.limits, stop)?.render(&output))
        .await
}

/// Connect two clips.
///
/// Clip 2 continues where clip 1 ends (root carried on); the seam is
/// repaired over m frames chosen by correlation among the calm choices.
#[utoipa::path(
    post,
    path = "/v1/connect",
    tag = "edit",
    params(FormatParam, PlotParam),
    request_body(content = ConnectRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The connected clip and report",
            content(
                (ClipResponse<ConnectReport> = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ClipProblems,
    )
)]
async fn connect(
    State(state): State<AppState>,
    format: OutputFormat,
    query: PlotParam,
    JsonBody(mut body): JsonBody<ConnectRequest>,
) -> Result<Response, Problem> {
    let output = format.with_body(&body.output);
    body.plot = Some(plot_requested(body.plot, query.plot, output.format)?);
    body.plot_channel = body.plot_channel.or(query.plot_channel);
    blocking(move || body.connect(&state.limits)?.render(&output)).await
}

/// Blend clips of one skeleton.
///
/// Time-normalises the clips to a common length and mixes them with
/// weights: rotations by quaternion slerp or normalised average.
#[utoipa::path(
    post,
    path = "/v1/blend",
    tag = "edit",
    params(FormatParam),
    request_body(content = BlendRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The blended clip and report",
            content(
                (ClipResponse<BlendReport> = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ClipProblems,
    )
)]
async fn blend(
    State(state): State<AppState>,
    format: OutputFormat,
    JsonBody(body): JsonBody<BlendRequest>,
) -> Result<Response, Problem> {
    let output = format.with_body(&body.output);
    blocking(move || body.blend(&state.limits)?.render(&output)).await
}

/// Score a clip with C and D.
///
/// The paper's periodicity and smoothness indices over a frame range, per
/// moving rotation channel and averaged.
#[utoipa::path(
    post,
    path = "/v1/evaluate",
    tag = "edit",
    request_body(
        description = "JSON with `bvh` and options, or raw BVH with options in the query.",
        content(
            (EvaluateRequest = "application/json"),
            (String = "text/plain"),
            (String = "application/octet-stream"),
        )
    ),
    responses(
        (status = 200, description = "The scores", body = EvaluateResponse),
        ClipProblems,
    )
)]
async fn evaluate_clip(
    ClipInput { bvh, options, .. }: ClipInput<EvaluateParams>,
) -> Result<axum::Json<EvaluateResponse>, Problem> {
    blocking(move || options.evaluate(&bvh).map(axum::Json)).await
}
