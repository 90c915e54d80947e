//! `GET /v1/models/{id}/plots/*.svg`: the paper's model figures as SVG,
//! rendered by [`crate::domain::plot`]: explained variance (scree), clip
//! scores on two components by group (figs. 1-2), per joint-axis
//! importance of a component (fig. 4) and group-mean curves of one channel
//! (fig. 5). An unknown model is a 404, a parameter the model cannot
//! satisfy (a component it does not have, an attribute it was not trained
//! with) a 422.

use std::sync::Arc;

use axum::extract::rejection::QueryRejection;
use axum::extract::{FromRequestParts, Path, Query, State};
use axum::http::header;
use axum::http::request::Parts;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::IntoParams;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::blocking;
use super::models::{ModelProblems, resolve};
use crate::domain::gait::GaitModel;
use crate::ops::answer::ClipFormat;
use crate::ops::plots::{self, GroupMeansQuery, ImportanceQuery, ScoresQuery};
use crate::ops::problem::Problem;

/// Media type of the answers.
pub const SVG: &str = "image/svg+xml";

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(scree))
        .routes(routes!(scores))
        .routes(routes!(importance))
        .routes(routes!(group_means))
}

/// The model named in the path.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Path)]
pub struct ModelPath {
    /// Id of a cached model (from `POST /v1/analyze` or an import).
    pub id: String,
}

/// The `plot` option of extract-cycle, loop and connect: whether to draw.
///
/// The chart travels as the `plot` string of the JSON answer, beside the
/// clip and the report, so one request gives a front end all three (and
/// the edit is not computed twice); the BVH-only answer has no room for
/// it, so asking for both is refused (glTF and GLB carry it in `extras`).
/// `plot` may come in the body's options or in the query string (so that
/// `?plot=true` works with a JSON body too); either asks for it.
pub fn plot_requested(
    body: Option<bool>,
    query: Option<bool>,
    format: ClipFormat,
) -> Result<bool, Problem> {
    let plot = body.unwrap_or(false) || query.unwrap_or(false);
    if plot && format == ClipFormat::Bvh {
        return Err(Problem::bad_request(
            "`plot` adds an SVG string to the JSON answer; it cannot be combined with \
             `format=bvh` (or an `Accept` preferring text/plain)",
        )
        .with_type("plots/needs-json"));
    }
    Ok(plot)
}

/// `plot` and `plot_channel` of loop and connect in the query string,
/// whatever the body (they may also be fields of a JSON body).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlotParam {
    /// Add `plot`, an SVG chart of the edit, to the JSON answer.
    pub plot: Option<bool>,
    /// Channel of the chart as `Joint.Channel` (e.g. `Spine.Xrotation`).
    pub plot_channel: Option<String>,
}

impl<S: Send + Sync> FromRequestParts<S> for PlotParam {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        let Query(param) = Query::<PlotParam>::try_from_uri(&parts.uri).map_err(|_| {
            Problem::bad_request("`plot` must be `true` or `false`").with_type("query")
        })?;
        Ok(param)
    }
}

/// An SVG document as the answer.
pub fn svg_response(body: String) -> Response {
    ([(header::CONTENT_TYPE, SVG)], body).into_response()
}

/// Renders off the async threads (group means touch every variable).
async fn render<F>(model: Arc<GaitModel>, draw: F) -> Result<Response, Problem>
where
    F: FnOnce(&GaitModel) -> Result<String, Problem> + Send + 'static,
{
    blocking(move || draw(&model)).await.map(svg_response)
}

/// Explained variance per component.
///
/// One bar per kept component (percent of the total variance, which
/// includes what the dropped components carry) and the cumulative
/// percentage as a line.
#[utoipa::path(
    get,
    path = "/v1/models/{id}/plots/scree.svg",
    tag = "models",
    params(ModelPath),
    responses(
        (status = 200, description = "SVG chart: explained variance (%) per component",
            content_type = "image/svg+xml", body = String),
        ModelProblems,
    )
)]
async fn scree(
    State(state): State<AppState>,
    Path(ModelPath { id }): Path<ModelPath>,
) -> Result<Response, Problem> {
    let model = resolve(&state, Some(&id), None).await?;
    render(model, |m| Ok(plots::scree(m))).await
}

/// Training-clip scores on two components, coloured by a label.
///
/// The paper's figs. 1-2: each training clip is a point at its scores on
/// components `x` and `y` (degrees), one colour (series, legend entry) per
/// group of `attribute`, groups in sorted order and clips without a label
/// last as `(unlabelled)`. A model exported before clip labels were stored
/// answers 422 `plots/no-clip-labels` to `attribute`.
#[utoipa::path(
    get,
    path = "/v1/models/{id}/plots/scores.svg",
    tag = "models",
    params(ModelPath, ScoresQuery),
    responses(
        (status = 200, description = "SVG scatter: one series per group",
            content_type = "image/svg+xml", body = String),
        ModelProblems,
    )
)]
async fn scores(
    State(state): State<AppState>,
    Path(ModelPath { id }): Path<ModelPath>,
    query: Result<Query<ScoresQuery>, QueryRejection>,
) -> Result<Response, Problem> {
    let model = resolve(&state, Some(&id), None).await?;
    let Query(q) = query?;
    render(model, move |m| plots::scores(m, &q)).await
}

/// Per joint-axis importance of one component.
///
/// The paper's fig. 4: for each joint axis, its share (percent) of the
/// component's squared entries, summed over the cycle's frames.
#[utoipa::path(
    get,
    path = "/v1/models/{id}/plots/importance.svg",
    tag = "models",
    params(ModelPath, ImportanceQuery),
    responses(
        (status = 200, description = "SVG bars: share of the component per joint axis",
            content_type = "image/svg+xml", body = String),
        ModelProblems,
    )
)]
async fn importance(
    State(state): State<AppState>,
    Path(ModelPath { id }): Path<ModelPath>,
    query: Result<Query<ImportanceQuery>, QueryRejection>,
) -> Result<Response, Problem> {
    let model = resolve(&state, Some(&id), None).await?;
    let Query(q) = query?;
    render(model, move |m| plots::importance(m, &q)).await
}

/// Group-mean curves of one channel over the normalised cycle.
///
/// The paper's fig. 5: for each group of `attribute`, the mean over its
/// clips of `channel` across one cycle (percent), as the kept components
/// reconstruct it.
#[utoipa::path(
    get,
    path = "/v1/models/{id}/plots/group-means.svg",
    tag = "models",
    params(ModelPath, GroupMeansQuery),
    responses(
        (status = 200, description = "SVG curves: one series per group",
            content_type = "image/svg+xml", body = String),
        ModelProblems,
    )
)]
async fn group_means(
    State(state): State<AppState>,
    Path(ModelPath { id }): Path<ModelPath>,
    query: Result<Query<GroupMeansQuery>, QueryRejection>,
) -> Result<Response, Problem> {
    let model = resolve(&state, Some(&id), None).await?;
    let Query(q) = query?;
    render(model, move |m| plots::group_means(m, &q)).await
}
