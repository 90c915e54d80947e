//! `POST /v1/analyze`: train a gait model (PCA features) from labelled
//! clips, cache it under a content-hash id and report the analysis.
//!
//! JSON: `{"motions": [{"name", "bvh", "labels": {attribute: group}}],
//! ...options}`. Multipart: one part per BVH file (named by its file name),
//! a `labels` part (CSV like `bandai-namco-2/labels.csv`, or JSON
//! `{file: {attribute: group}}`) and the options in the query string.

use std::collections::BTreeMap;

use axum::Json;
use axum::extract::{FromRequest, Multipart, Query, Request, State};
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{BodyKind, Budget, blocking, body_bytes};
use super::models::ModelProblems;
use crate::ops::analyze::{
    AnalyzeOptions, AnalyzeRequest, AnalyzeResponse, MAX_MOTIONS, MotionInput, apply_labels,
    train_model,
};
use crate::ops::problem::Problem;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(analyze))
}

/// Reads a multipart request: BVH parts and an optional `labels` part.
async fn read_multipart(req: Request, state: &AppState) -> Result<Vec<MotionInput>, Problem> {
    let mut multipart = Multipart::from_request(req, state)
        .await
        .map_err(|e| Problem::bad_request(e.body_text()).with_type("multipart"))?;
    let mut motions = Vec::new();
    let mut labels_text: Option<String> = None;
    while let Some(field) = multipart
        .next_field()
        .await
        .map_err(|e| Problem::bad_request(e.body_text()).with_type("multipart"))?
    {
        let field_name = field.name().unwrap_or("").to_string();
        let file_name = field.file_name().map(str::to_string);
        let text = field
            .text()
            .await
            .map_err(|e| Problem::bad_request(e.body_text()).with_type("multipart"))?;
        if field_name == "labels" {
            labels_text = Some(text);
        } else {
            if motions.len() >= MAX_MOTIONS {
                return Err(Problem::too_large(format!(
                    "at most {MAX_MOTIONS} motions per request"
                )));
            }
            motions.push(MotionInput {
                name: file_name.unwrap_or(field_name),
                bvh: text,
                labels: BTreeMap::new(),
            });
        }
    }
    if let Some(text) = labels_text {
        apply_labels(&mut motions, &text)?;
    }
    Ok(motions)
}

/// Train a gait model from labelled clips and report its features.
///
/// The model is cached under `model_id` (a hash of the clips, labels and
/// options): `emphasize` and `score` can then name it. The same request
/// gives the same id on any replica; a cached id is answered without
/// training again.
#[utoipa::path(
    post,
    path = "/v1/analyze",
    tag = "models",
    params(AnalyzeOptions),
    request_body(
        description = "JSON with `motions`, or multipart/form-data: one part per BVH file and a `labels` part (CSV or JSON)",
        content(
            (AnalyzeRequest = "application/json"),
            (String = "multipart/form-data"),
        )
    ),
    responses((status = 200, description = "The analysis and the model id", body = AnalyzeResponse), ModelProblems)
)]
async fn analyze(
    State(state): State<AppState>,
    budget: Budget,
    req: Request,
) -> Result<Response, Problem> {
    let content_type = req
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_ascii_lowercase();
    let (motions, options) = if content_type.starts_with("multipart/form-data") {
        let Query(options) = Query::<AnalyzeOptions>::try_from_uri(req.uri())?;
        (read_multipart(req, &state).await?, options)
    } else if content_type.contains("json")
        && matches!(BodyKind::of(req.headers()), Ok(BodyKind::Json))
    {
        // The documented query options apply to JSON requests too (a field
        // of the body wins), so a bad one is refused here as well.
        let Query(query) = Query::<AnalyzeOptions>::try_from_uri(req.uri())?;
        let bytes = body_bytes(req, &state).await?;
        let body: AnalyzeRequest =
            blocking(move || serde_json::from_slice::<AnalyzeRequest>(&bytes)).await?;
        (body.motions, body.options.or(query))
    } else {
        return Err(Problem::unsupported_media_type(
            "analyze takes application/json or multipart/form-data",
        ));
    };
    let mirror = options.mirror.unwrap_or(false);
    let options = options.training()?;
    let limits = state.limits.clone();
    let cache = state.models.clone();
    let (id, model, answer) = budget
        .run(move |stop| {
            let (id, model) = train_model(motions, &options, mirror, &limits, Some(&cache), stop)?;
            let answer = Json(AnalyzeResponse::from_model(&id, &model)).into_response();
            Ok::<_, Problem>((id, model, answer))
        })
        .await?;
    // Stored before answering, so the id works on every replica at once.
    super::models::share(&state, &id, &model).await;
    Ok(answer)
}
