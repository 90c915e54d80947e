//! `POST /v1/emphasize` and `POST /v1/score`: a clip against a gait model
//! ([`crate::ops::gait`]), the model named by `model_id` (this replica's
//! cache) or carried inline.

use axum::extract::State;
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{Budget, JsonBody};
use super::models::{ModelProblems, resolve};
use super::output::{FormatParam, OutputFormat};
use crate::ops::gait::{EmphasizeBody, EmphasizeReport, ScoreBody, ScoreResponse};
use crate::ops::problem::Problem;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(emphasize))
        .routes(routes!(score))
}

/// Emphasise a clip's gait features (or generate from the mean walk).
///
/// Answers `{bvh, report}`, the BVH alone with `?format=bvh` or
/// `Accept: text/plain`, or glTF with `format=gltf` or `glb`.
#[utoipa::path(
    post,
    path = "/v1/emphasize",
    tag = "models",
    params(FormatParam),
    request_body(content = EmphasizeBody, content_type = "application/json"),
    responses(
        (status = 200, description = "The emphasised clip and its scores",
            content(
                (crate::ops::answer::ClipResponse<EmphasizeReport> = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ModelProblems,
    )
)]
async fn emphasize(
    State(state): State<AppState>,
    budget: Budget,
    format: OutputFormat,
    JsonBody(mut body): JsonBody<EmphasizeBody>,
) -> Result<Response, Problem> {
    let model = resolve(&state, body.model_id.as_deref(), body.model.take()).await?;
    let output = format.with_body(&body.output);
    budget
        .run(move |stop| body.emphasize(&model, &state.limits, stop)?.render(&output))
        .await
}

/// Score a clip: its component scores and where it sits on each feature axis.
#[utoipa::path(
    post,
    path = "/v1/score",
    tag = "models",
    request_body(content = ScoreBody, content_type = "application/json"),
    responses((status = 200, description = "The clip's scores", body = ScoreResponse), ModelProblems)
)]
async fn score(
    State(state): State<AppState>,
    budget: Budget,
    JsonBody(mut body): JsonBody<ScoreBody>,
) -> Result<Response, Problem> {
    let model = resolve(&state, body.model_id.as_deref(), body.model.take()).await?;
    budget
        .run(move |stop| {
            let answer = body.score(&model, &state.limits, stop)?;
            Ok::<_, Problem>(axum::Json(answer).into_response())
        })
        .await
}
