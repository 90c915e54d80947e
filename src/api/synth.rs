//! `GET /v1/synth`: a clip from the synthetic walker, so that examples and
//! the preview page have a clip without uploading one. Answers the BVH text
//! by default, `{bvh, report}` with `?format=json`, glTF with `gltf` or
//! `glb`.

use axum::extract::{Query, State};
use axum::response::Response;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::blocking;
use super::output::{FormatParam, OutputFormat};
use super::problems::QueryProblems;
use crate::ops::answer::{ClipFormat, ClipResponse};
use crate::ops::problem::Problem;
use crate::ops::synth::{SynthQuery, SynthReport, synthesize};

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(synth_clip))
}

/// Make a synthetic clip.
///
/// A walker with an exactly known stride period, speed and style: the
/// project's test oracle, and a clip to try the other endpoints on.
#[utoipa::path(
    get,
    path = "/v1/synth",
    tag = "clips",
    params(SynthQuery, FormatParam),
    responses(
        (status = 200, description = "The synthetic clip (BVH unless `format` says otherwise)",
            content(
                (String = "text/plain"),
                (ClipResponse<SynthReport> = "application/json"),
                (crate::ops::answer::GltfDocument = "model/gltf+json"),
                (crate::ops::answer::GlbFile = "model/gltf-binary"),
            )
        ),
        QueryProblems,
    )
)]
async fn synth_clip(
    State(state): State<AppState>,
    format: OutputFormat,
    query: Result<Query<SynthQuery>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, Problem> {
    let Query(query) = query?;
    // The BVH text unless the query asks for another format, whatever
    // `Accept` says: a GET of a clip file.
    let output = format.defaulting_to(ClipFormat::Bvh).from_query();
    let max_frames = state.config.parser.max_frames;
    blocking(move || synthesize(&query, max_frames)?.render(&output)).await
}
