//! `POST /v1/variations`: many sampled individuals of a gait model, each
//! one's walk foot-locked ([`crate::ops::variations`]).

use axum::extract::State;
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{Budget, JsonBody};
use super::models::{ModelProblems, resolve};
use super::output::{FormatParam, OutputFormat};
use crate::ops::answer::ClipFormat;
use crate::ops::problem::Problem;
use crate::ops::variations::{VariationsBody, VariationsResponse};

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(variations))
}

/// Sample individuals from a model: `count` walks, each a seamless loop of
/// `cycles` cycles with its own scores, cycle length and phase, the root
/// following the legs, the feet locked.
///
/// Deterministic from `seed`. JSON only: `format` other than `json` is a
/// 422 (`variations/format`); `bvh_form` picks the BVH text.
#[utoipa::path(
    post,
    path = "/v1/variations",
    tag = "models",
    params(FormatParam),
    request_body(content = VariationsBody, content_type = "application/json"),
    responses(
        (status = 200, description = "The walks and their reports", body = VariationsResponse),
        ModelProblems,
    )
)]
async fn variations(
    State(state): State<AppState>,
    budget: Budget,
    format: OutputFormat,
    JsonBody(mut body): JsonBody<VariationsBody>,
) -> Result<Response, Problem> {
    let model = resolve(&state, body.model_id.as_deref(), body.model.take()).await?;
    // JSON whatever `Accept` prefers: a BVH text alone cannot hold many walks.
    let output = format
        .defaulting_to(ClipFormat::Json)
        .with_body(&body.output);
    budget
        .run(move |stop| {
            let answer = body.variations(&model, &output, stop)?;
            Ok::<_, Problem>(axum::Json(answer).into_response())
        })
        .await
}
