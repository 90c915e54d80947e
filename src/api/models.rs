//! `/v1/models`: the cache of trained gait models. List, summary, delete,
//! export as JSON and import (any replica can then serve the model), plus
//! the model endpoints' shared pieces: their problem list, resolving the
//! model a request names in this replica's cache (or, with
//! `--model-store`, in the shared store), and the cache built at start-up
//! with the `--preload` model ([`crate::ops::models`] does the work).
//!
//! With a store, a model id this replica has not cached is looked up in the
//! store (and cached) before it is a 404; analyze and import write their
//! model to it. `DELETE` removes the model from this replica's cache and
//! from the store, so no replica finds it there again; other replicas keep
//! a copy they already cached until they evict it. The listing shows this
//! replica's cache only.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::Json;
use axum::extract::{Path as UrlPath, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use utoipa::IntoResponses;
use utoipa::openapi::{RefOr, Response as OaResponse};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::input::{blocking, body_bytes};
use super::problems::{
    BAD_REQUEST, NOT_FOUND, TOO_LARGE, UNAUTHORIZED, UNAVAILABLE, UNPROCESSABLE,
    UNSUPPORTED_MEDIA_TYPE, problem_responses,
};
use crate::cache::ModelCache;
use crate::config::Config;
use crate::domain::gait::GaitModel;
use crate::ops::analyze::AnalyzeResponse;
use crate::ops::models::{
    ImportResponse, ModelList, decode_exported, export_bytes, imported_id, list, preload, unknown,
};
use crate::ops::problem::Problem;
use crate::store::ModelStore;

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

/// The shared store `config.model_store` names, connected lazily; `None`
/// without one (or, logged, when it cannot be opened).
pub fn store_from_config(config: &Config) -> Option<ModelStore> {
    let url = config.model_store.as_deref()?;
    if tokio::runtime::Handle::try_current().is_err() {
        tracing::error!("the model store needs the tokio runtime; serving without it");
        return None;
    }
    match ModelStore::open(url, config.model_store_timeout(), config.model_store_ttl()) {
        Ok(store) => {
            tracing::info!(store = %store.address(), "shared model store");
            Some(store)
        }
        Err(e) => {
            tracing::error!(error = %e, "cannot open the model store; serving without it");
            None
        }
    }
}

/// The model cached under `id`, or else the one the shared store holds
/// (then cached here); `None` when neither has it or the store cannot
/// answer (a store's model that does not decode is logged and skipped).
pub async fn find(state: &AppState, id: &str) -> Option<Arc<GaitModel>> {
    if let Some(model) = state.models.get(id) {
        return Some(model);
    }
    let bytes = state.store.as_ref()?.get(id).await?;
    let model = match blocking(move || decode_exported(&bytes)).await {
        Ok(model) => Arc::new(model),
        Err(e) => {
            tracing::warn!(model_id = %id, error = %e.detail, "the store's model does not decode");
            return None;
        }
    };
    if let Err(e) = state.models.insert(id, model.clone()) {
        // Still answer with it: the cache's budget is about keeping models.
        tracing::warn!(model_id = %id, error = %e, "a model from the store is not cached");
    }
    Some(model)
}

/// Writes a model to the shared store (when there is one) under `id`;
/// failures are logged and counted by the store.
pub async fn share(state: &AppState, id: &str, model: &Arc<GaitModel>) {
    let Some(store) = state.store.as_ref() else {
        return;
    };
    let model = model.clone();
    match blocking(move || export_bytes(&model)).await {
        Ok(bytes) => {
            store.put(id, &bytes).await;
        }
        Err(e) => tracing::error!(model_id = %id, error = %e.detail, "cannot export a model"),
    }
}

/// The model a request names in this replica: a `model_id` cached here or
/// held by the shared store, or an inline exported `model` within
/// `--max-model-bytes`.
pub async fn resolve(
    state: &AppState,
    model_id: Option<&str>,
    inline: Option<GaitModel>,
) -> Result<Arc<GaitModel>, Problem> {
    if inline.is_none()
        && let Some(id) = model_id
        && state.store.is_some()
        && !state.models.contains(id)
    {
        // Fetched into the cache, where the lookup below finds it.
        find(state, id).await;
    }
    crate::ops::models::resolve(
        &state.models,
        state.config.max_model_bytes,
        model_id,
        inline,
    )
}

/// List the cached models (pinned first, then most recently used first).
#[utoipa::path(
    get,
    path = "/v1/models",
    tag = "models",
    responses((status = 200, description = "The cached models", body = ModelList), ModelProblems)
)]
async fn list_models(State(state): State<AppState>) -> Json<ModelList> {
    Json(list(&state.models))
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
) -> Result<Response, Problem> {
    let model = find(&state, &id).await.ok_or_else(|| unknown(&id))?;
    blocking(move || {
        Ok::<_, Problem>(Json(AnalyzeResponse::from_model(&id, &model)).into_response())
    })
    .await
}

/// Remove a model from this replica's cache and from the shared store.
///
/// With `--model-store`, 204 when either held it; other replicas keep a
/// copy they already cached until they evict it.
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
) -> Result<StatusCode, Problem> {
    let cached = state.models.remove(&id)?;
    let stored = match &state.store {
        Some(store) => store.delete(&id).await == Some(true),
        None => false,
    };
    if cached || stored {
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
) -> Result<Response, Problem> {
    let model = find(&state, &id).await.ok_or_else(|| unknown(&id))?;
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
) -> Result<Json<ImportResponse>, Problem> {
    if !matches!(
        super::input::BodyKind::of(req.headers()),
        Ok(super::input::BodyKind::Json)
    ) || !req.headers().contains_key(axum::http::header::CONTENT_TYPE)
    {
        return Err(Problem::unsupported_media_type(
            "this endpoint takes application/json",
        ));
    }
    let bytes = body_bytes(req, &state).await?;
    let (id, model) = blocking(move || {
        let model = decode_exported(&bytes)?;
        let id = imported_id(&model)?;
        Ok::<_, Problem>((id, model))
    })
    .await?;
    let model = Arc::new(model);
    state.models.insert(&id, model.clone())?;
    share(&state, &id, &model).await;
    Ok(Json(ImportResponse { model_id: id }))
}
