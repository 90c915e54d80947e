//! `POST /v1/extract-cycle`: one cycle of a periodic clip (SPEC section 2),
//! as BVH with the extraction report, or (`?format=bvh`) the BVH alone.

use axum::extract::Query;
use axum::extract::rejection::QueryRejection;
use axum::response::Response;
use serde::Deserialize;
use utoipa::IntoParams;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{Budget, ClipInput};
use super::output::{FormatParam, OutputFormat};
use super::plots::plot_requested;
use super::problems::ClipProblems;
use crate::ops::answer::ClipResponse;
use crate::ops::cycle::{CycleParams, CycleReportBody, CycleRequest};
use crate::ops::problem::Problem;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(extract_cycle))
}

/// `?curve=true` and `?plot=true` also work with a JSON body.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct CurveParam {
    /// Add A(tau) at the chosen start to the report.
    #[serde(default)]
    pub curve: Option<bool>,
    /// Add `plot`, an SVG chart of A(tau), to the JSON answer.
    #[serde(default)]
    pub plot: Option<bool>,
}

/// Extract one cycle.
///
/// Finds the start frame and period by autocorrelation of the clip's
/// rotation channels (paper section 4.2) and cuts frames
/// `[start_frame, start_frame + period_frames)`. A clip with no periodic
/// motion, too short for two cycles, or with nothing moving is a 422.
#[utoipa::path(
    post,
    path = "/v1/extract-cycle",
    tag = "clips",
    params(FormatParam, CurveParam),
    request_body(
        description = "JSON with `bvh` and options, or raw BVH with options in the query.",
        content(
            (CycleRequest = "application/json"),
            (String = "text/plain"),
            (String = "application/octet-stream"),
        )
    ),
    responses(
        (status = 200, description = "The one-cycle clip and the report, or the clip alone",
            content(
                (ClipResponse<CycleReportBody> = "application/json"),
                (String = "text/plain"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        ClipProblems,
    )
)]
async fn extract_cycle(
    budget: Budget,
    format: OutputFormat,
    query: Result<Query<CurveParam>, QueryRejection>,
    ClipInput {
        bvh,
        mut options,
        output,
    }: ClipInput<CycleParams>,
) -> Result<Response, Problem> {
    let Query(query) = query?;
    let curve_query = query.curve.unwrap_or(false);
    let output = format.with_body(&output);
    options.plot = Some(plot_requested(options.plot, query.plot, output.format)?);
    budget
        .run(move |stop| options.extract(&bvh, curve_query, stop)?.render(&output))
        .await
}
