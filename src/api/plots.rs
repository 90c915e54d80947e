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
use super::error::ApiError;
use super::input::blocking;
use super::models::{ModelProblems, resolve};
use super::output::{ClipFormat, OutputFormat};
use crate::domain::gait::GaitModel;
use crate::domain::plot::{self, PlotError};

/// Media type of the answers.
pub const SVG: &str = "image/svg+xml";

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(scree))
        .routes(routes!(scores))
        .routes(routes!(importance))
        .routes(routes!(group_means))
}

impl From<PlotError> for ApiError {
    fn from(e: PlotError) -> Self {
        let slug = match &e {
            PlotError::NoComponent { .. } => "plots/no-component",
            PlotError::NoAttribute { .. } => "plots/no-attribute",
            PlotError::NoChannel { .. } | PlotError::NoRotationChannel => "plots/no-channel",
            _ => "plots/unusable-model",
        };
        ApiError::unprocessable(e.to_string()).with_type(slug)
    }
}

/// The model named in the path.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Path)]
pub struct ModelPath {
    /// Id of a cached model (from `POST /v1/analyze` or an import).
    pub id: String,
}

/// Components and colouring of the scores plot.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ScoresQuery {
    /// Component on the x axis, from 1 (default 1).
    pub x: Option<usize>,
    /// Component on the y axis, from 1 (default 2).
    pub y: Option<usize>,
    /// Labelled attribute whose groups colour the points (e.g. `gender`);
    /// without it, one series of all clips.
    pub attribute: Option<String>,
}

/// The component of the importance plot.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ImportanceQuery {
    /// Component, from 1 (default 1).
    pub component: Option<usize>,
}

/// Channel and attribute of the group-means plot.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct GroupMeansQuery {
    /// Variable to plot as `Joint.axis` (e.g. `UpperArm_L.Zrotation`, or
    /// `UpperArm_L.rz` for a rotation-vector model); default: the variable
    /// that matters most to the attribute's component.
    pub channel: Option<String>,
    /// Labelled attribute whose groups are averaged (default: the model's
    /// first attribute).
    pub attribute: Option<String>,
}

/// The `plot` option of extract-cycle, loop and connect: whether to draw.
///
/// The chart travels as the `plot` string of the JSON answer, beside the
/// clip and the report, so one request gives a front end all three (and
/// the edit is not computed twice); the BVH-only answer has no room for
/// it, so asking for both is refused.
/// `plot` may come in the body's options or in the query string (so that
/// `?plot=true` works with a JSON body too); either asks for it.
pub fn plot_requested(
    body: Option<bool>,
    query: Option<bool>,
    format: OutputFormat,
) -> Result<bool, ApiError> {
    let plot = body.unwrap_or(false) || query.unwrap_or(false);
    if plot && format.0 == ClipFormat::Bvh {
        return Err(ApiError::bad_request(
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
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        let Query(param) = Query::<PlotParam>::try_from_uri(&parts.uri).map_err(|_| {
            ApiError::bad_request("`plot` must be `true` or `false`").with_type("query")
        })?;
        Ok(param)
    }
}

/// An SVG document as the answer.
pub fn svg_response(body: String) -> Response {
    ([(header::CONTENT_TYPE, SVG)], body).into_response()
}

/// Renders off the async threads (group means touch every variable).
async fn render<F>(model: Arc<GaitModel>, draw: F) -> Result<Response, ApiError>
where
    F: FnOnce(&GaitModel) -> Result<String, PlotError> + Send + 'static,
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
) -> Result<Response, ApiError> {
    let model = resolve(&state, Some(&id), None)?;
    render(model, |m| Ok(plot::model::scree(m))).await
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
) -> Result<Response, ApiError> {
    let model = resolve(&state, Some(&id), None)?;
    let Query(q) = query?;
    let (x, y) = (q.x.unwrap_or(1), q.y.unwrap_or(2));
    let groups = match &q.attribute {
        Some(a) => Some(clip_groups(&model, a)?),
        None => None,
    };
    render(model, move |m| {
        let colour = q.attribute.as_deref().zip(groups.as_deref());
        plot::model::scores(m, x, y, colour)
    })
    .await
}

/// Each training clip's group for `attribute`, in the model's clip order.
///
/// Models exported before the clips' labels were stored do not know them;
/// their scores plot cannot be coloured truthfully and the request is
/// refused rather than guessed.
fn clip_groups(model: &GaitModel, attribute: &str) -> Result<Vec<Option<String>>, ApiError> {
    if !model.features.iter().any(|f| f.attribute == attribute) {
        let known: Vec<&str> = model
            .features
            .iter()
            .map(|f| f.attribute.as_str())
            .collect();
        return Err(PlotError::NoAttribute {
            attribute: attribute.to_string(),
            known: if known.is_empty() {
                "none (the model was trained without labels)".into()
            } else {
                known.join(", ")
            },
        }
        .into());
    }
    model.clip_groups(attribute).ok_or_else(|| {
        ApiError::unprocessable(format!(
            "this model was exported without its training clips' labels, so the scores \
             cannot be coloured by `{attribute}`; retrain it, or leave out `attribute`"
        ))
        .with_type("plots/no-clip-labels")
    })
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
) -> Result<Response, ApiError> {
    let model = resolve(&state, Some(&id), None)?;
    let Query(q) = query?;
    let component = q.component.unwrap_or(1);
    render(model, move |m| plot::model::importance(m, component)).await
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
) -> Result<Response, ApiError> {
    let model = resolve(&state, Some(&id), None)?;
    let Query(q) = query?;
    let attribute = match q.attribute {
        Some(a) => a,
        None => model
            .features
            .first()
            .map(|f| f.attribute.clone())
            .ok_or_else(|| {
                ApiError::unprocessable(
                    "the model was trained without labels: it has no groups to average",
                )
                .with_type("plots/no-attribute")
            })?,
    };
    render(model, move |m| {
        plot::model::group_means(m, &attribute, q.channel.as_deref())
    })
    .await
}
