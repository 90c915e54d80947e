//! `/v1/models`: the cache of trained gait models. List, summary, delete,
//! export as JSON and import (any replica can then serve the model), plus the
//! shared pieces of the model endpoints: resolving `model_id` or an inline
//! `model`, mapping domain errors, and preloading a model at start-up.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use axum::Json;
use axum::extract::{Path as UrlPath, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use utoipa::openapi::{RefOr, Response as OaResponse};
use utoipa::{IntoResponses, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::analyze::AnalyzeResponse;
use super::error::ApiError;
use super::input::{blocking, body_bytes};
use super::problems::{
    BAD_REQUEST, NOT_FOUND, TOO_LARGE, UNAUTHORIZED, UNAVAILABLE, UNPROCESSABLE,
    UNSUPPORTED_MEDIA_TYPE, problem_responses,
};
use crate::cache::{CacheError, ModelCache};
use crate::config::Config;
use crate::domain::bvh::{self, BvhLimits};
use crate::domain::gait::EmphasisError;
use crate::domain::gait::FeatureParams;
use crate::domain::gait::{self, GaitModel, TrainingClip, TrainingError, TrainingOptions};
use crate::domain::interrupt::Never;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(list_models))
        .routes(routes!(get_model, delete_model))
        .routes(routes!(export_model))
        .routes(routes!(import_model))
}

/// Errors of the endpoints that name a model.
pub struct ModelProblems;

impl IntoResponses for ModelProblems {
    fn responses() -> BTreeMap<String, RefOr<OaResponse>> {
        problem_responses(&[
            BAD_REQUEST,
            UNAUTHORIZED,
            NOT_FOUND,
            TOO_LARGE,
            UNSUPPORTED_MEDIA_TYPE,
            UNPROCESSABLE,
            UNAVAILABLE,
        ])
    }
}

impl From<TrainingError> for ApiError {
    fn from(e: TrainingError) -> Self {
        if let TrainingError::Interrupted(stopped) = e {
            return stopped.into();
        }
        let slug = match &e {
            TrainingError::Cycle { .. } => "analyze/no-cycle",
            TrainingError::BadModel { .. } => "models/invalid",
            _ => "analyze/unusable-input",
        };
        ApiError::unprocessable(e.to_string()).with_type(slug)
    }
}

impl From<EmphasisError> for ApiError {
    fn from(e: EmphasisError) -> Self {
        match e {
            EmphasisError::Training(t) => t.into(),
            other => ApiError::unprocessable(other.to_string()).with_type("emphasize/invalid"),
        }
    }
}

impl From<CacheError> for ApiError {
    fn from(e: CacheError) -> Self {
        match e {
            CacheError::Pinned { .. } => {
                ApiError::unprocessable(e.to_string()).with_type("models/pinned")
            }
            other => ApiError::too_large(other.to_string()).with_type("models/cache-budget"),
        }
    }
}

/// The model cache sized by the configuration, with the preloaded model of
/// `config.preload` pinned in it (a failure is logged, and the service
/// starts without it).
pub fn cache_from_config(config: &Config) -> ModelCache {
    let cache = ModelCache::new(config.cache_models, config.cache_bytes);
    if let Some(dir) = &config.preload {
        match preload(&cache, dir, &config.bvh_limits()) {
            Ok(id) => tracing::info!(model_id = %id, dir = %dir.display(), "preloaded gait model"),
            Err(e) => tracing::error!(dir = %dir.display(), error = %e, "preloading failed"),
        }
    }
    cache
}

/// Trains a model from a folder of BVH files with a `labels.csv` (the layout
/// of the Bandai Namco set: files directly in `dir` or in its `walk/`
/// folder) and pins it. Returns its id.
pub fn preload(cache: &ModelCache, dir: &Path, limits: &BvhLimits) -> Result<String, String> {
    let labels_text = std::fs::read_to_string(dir.join("labels.csv")).unwrap_or_default();
    let table = if labels_text.is_empty() {
        BTreeMap::new()
    } else {
        gait::parse_labels_csv(&labels_text).map_err(|e| format!("labels.csv: {e}"))?
    };
    let folder = if dir.join("walk").is_dir() {
        dir.join("walk")
    } else {
        dir.to_path_buf()
    };
    let mut files: Vec<_> = std::fs::read_dir(&folder)
        .map_err(|e| format!("{}: {e}", folder.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("bvh")))
        .collect();
    files.sort();
    let mut clips = Vec::with_capacity(files.len());
    for path in &files {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
        let bvh = bvh::parse(&text, limits).map_err(|e| format!("{name}: {e}"))?;
        let mut labels = gait::labels_for(&table, &name).cloned().unwrap_or_default();
        // `content` names the action of the whole folder: no contrast to learn.
        labels.remove("content");
        clips.push(TrainingClip { name, bvh, labels });
    }
    let options = TrainingOptions::default();
    let id = gait::model_id(&clips, &options);
    let model = gait::train(&clips, &options, &FeatureParams::default(), &Never)
        .map_err(|e| e.to_string())?;
    cache.pin(&id, Arc::new(model)).map_err(|e| e.to_string())?;
    Ok(id)
}

/// The id of an imported model: a hash of its canonical JSON.
pub fn imported_id(model: &GaitModel) -> Result<String, ApiError> {
    let canonical = serde_json::to_vec(model).map_err(ApiError::internal)?;
    let digest = Sha256::digest(&canonical);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// The model a request names: a cached `model_id`, or an inline exported
/// `model` (checked for consistency).
pub fn resolve(
    state: &AppState,
    model_id: Option<&str>,
    inline: Option<GaitModel>,
) -> Result<Arc<GaitModel>, ApiError> {
    match (model_id, inline) {
        (_, Some(model)) => {
            let bytes = crate::cache::model_bytes(&model);
            let cap = state.config.max_model_bytes;
            if bytes > cap {
                return Err(ApiError::too_large(format!(
                    "the inline model needs about {bytes} bytes; at most {cap} are accepted \
                     (train it here with analyze and name it by model_id instead)"
                ))
                .with_type("models/too-large")
                .in_field("model"));
            }
            validated(model)
        }
        (Some(id), None) => state.models.get(id).ok_or_else(|| unknown(id)),
        (None, None) => Err(
            ApiError::bad_request("give `model_id` or an exported `model`").in_field("model_id"),
        ),
    }
}

/// An exported model given inline (or read from a file by the CLI), checked
/// for consistency.
pub fn validated(model: GaitModel) -> Result<Arc<GaitModel>, ApiError> {
    model.validate()?;
    Ok(Arc::new(model))
}

/// The bytes of `GET /v1/models/{id}/export` (and of `motionsmith analyze`).
pub fn export_bytes(model: &GaitModel) -> Result<Vec<u8>, ApiError> {
    serde_json::to_vec(model).map_err(ApiError::internal)
}

fn unknown(id: &str) -> ApiError {
    ApiError::not_found(format!(
        "no model `{}` in this replica's cache: analyze again (same request, same id) or pass the exported `model` inline",
        id.chars().take(80).collect::<String>()
    ))
    .with_type("models/unknown")
}

/// One cached model.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ModelListItem {
    pub model_id: String,
    /// Estimated memory, bytes.
    pub bytes: usize,
    /// Preloaded at start-up: never evicted, cannot be deleted.
    pub pinned: bool,
    /// Training clips.
    pub motions: usize,
    /// Frames per normalised cycle.
    pub frames: usize,
    pub components: usize,
    /// Attributes with a feature axis.
    pub features: Vec<String>,
}

/// The cache's content and budgets.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ModelList {
    pub models: Vec<ModelListItem>,
    pub bytes: usize,
    pub max_models: usize,
    pub max_bytes: usize,
}

/// The answer of an import.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ImportResponse {
    pub model_id: String,
}

/// List the cached models (pinned first, then most recently used first).
#[utoipa::path(
    get,
    path = "/v1/models",
    tag = "models",
    responses((status = 200, description = "The cached models", body = ModelList), ModelProblems)
)]
async fn list_models(State(state): State<AppState>) -> Json<ModelList> {
    let models = state
        .models
        .list()
        .into_iter()
        .filter_map(|c| {
            let m = state.models.peek(&c.id)?;
            Some(ModelListItem {
                model_id: c.id,
                bytes: c.bytes,
                pinned: c.pinned,
                motions: m.clip_names.len(),
                frames: m.frames,
                components: m.pca.n_components(),
                features: m.features.iter().map(|f| f.attribute.clone()).collect(),
            })
        })
        .collect();
    let (_, bytes) = state.models.usage();
    Json(ModelList {
        models,
        bytes,
        max_models: state.models.max_models(),
        max_bytes: state.models.max_bytes(),
    })
}

/// A cached model's analysis (the answer `POST /v1/analyze` gave).
#[utoipa::path(
    get,
    path = "/v1/models/{id}",
    tag = "models",
    params(("id" = String, Path, description = "Model id")),
    responses((status = 200, description = "The model's analysis", body = AnalyzeResponse), ModelProblems)
)]
async fn get_model(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
) -> Result<Response, ApiError> {
    let model = state.models.get(&id).ok_or_else(|| unknown(&id))?;
    blocking(move || {
        Ok::<_, ApiError>(Json(AnalyzeResponse::from_model(&id, &model)).into_response())
    })
    .await
}

/// Remove a model from this replica's cache.
#[utoipa::path(
    delete,
    path = "/v1/models/{id}",
    tag = "models",
    params(("id" = String, Path, description = "Model id")),
    responses((status = 204, description = "Removed"), ModelProblems)
)]
async fn delete_model(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
) -> Result<StatusCode, ApiError> {
    if state.models.remove(&id)? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(unknown(&id))
    }
}

/// The full model as JSON, for `POST /v1/models/import` or an inline
/// `model` on another replica.
#[utoipa::path(
    get,
    path = "/v1/models/{id}/export",
    tag = "models",
    params(("id" = String, Path, description = "Model id")),
    responses((status = 200, description = "The exported model", body = Object), ModelProblems)
)]
async fn export_model(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
) -> Result<Response, ApiError> {
    let model = state.models.get(&id).ok_or_else(|| unknown(&id))?;
    blocking(move || export_bytes(&model).map(super::output::json_bytes)).await
}

/// Load an exported model into this replica's cache.
#[utoipa::path(
    post,
    path = "/v1/models/import",
    tag = "models",
    request_body(content = Object, description = "A model from `GET /v1/models/{id}/export`", content_type = "application/json"),
    responses((status = 200, description = "The model's id here", body = ImportResponse), ModelProblems)
)]
async fn import_model(
    State(state): State<AppState>,
    req: axum::extract::Request,
) -> Result<Json<ImportResponse>, ApiError> {
    if !matches!(
        super::input::BodyKind::of(req.headers()),
        Ok(super::input::BodyKind::Json)
    ) || !req.headers().contains_key(axum::http::header::CONTENT_TYPE)
    {
        return Err(ApiError::unsupported_media_type(
            "this endpoint takes application/json",
        ));
    }
    let bytes = body_bytes(req, &state).await?;
    let (id, model) = blocking(move || {
        let model: GaitModel = serde_json::from_slice(&bytes).map_err(|e| {
            ApiError::unprocessable(format!("not an exported model: {e}"))
                .with_type("models/invalid")
        })?;
        model.validate()?;
        let id = imported_id(&model)?;
        Ok::<_, ApiError>((id, model))
    })
    .await?;
    state.models.insert(&id, Arc::new(model))?;
    Ok(Json(ImportResponse { model_id: id }))
}
