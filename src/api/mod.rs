//! The HTTP layer: extraction, routing, layers and rendering around the
//! operations of [`crate::ops`]. [`router`] builds the whole service; tests
//! call it through `tower::ServiceExt::oneshot` without a socket.
//!
//! Adding an endpoint: write its operation in `src/ops/` (request and
//! answer types, one run function), then `src/api/<resource>.rs` with a
//! `#[utoipa::path]` handler and a `pub fn router() ->
//! OpenApiRouter<AppState>`, merged in `v1_routes` (one line). Take one
//! clip with [`input::ClipInput`], several with [`input::JsonBody`], run
//! the operation in [`input::blocking`] (or [`input::Budget::run`] for
//! heavy work, which hands it the interrupt), answer clips with
//! `ClipAnswer::render` ([`output`]), fail with a
//! [`crate::ops::problem::Problem`] (rendered in [`error`]), and document
//! errors with [`problems::ClipProblems`].

pub mod analyze;
pub mod budget;
pub mod cycle;
pub mod docs;
pub mod edit;
pub mod emphasize;
pub mod error;
pub mod guard;
pub mod health;
pub mod input;
pub mod inspect;
pub mod layers;
pub mod metrics;
pub mod mirror;
pub mod models;
pub mod output;
pub mod page;
pub mod plots;
pub mod problems;
pub mod retarget;
pub mod server;
pub mod synth;
pub mod variations;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use axum::Router;
use axum::http::{HeaderName, Request, StatusCode};
use axum::response::Response;
use tower::ServiceBuilder;
use tower_http::compression::CompressionLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;

use crate::config::Config;
use crate::domain::bvh::BvhLimits;
use crate::ops::problem::Problem;

/// Version of the HTTP API in the OpenAPI document; changes only with the
/// API, not with every crate release.
pub const API_VERSION: &str = "1.0.0";

/// Header carrying the request id, set when the client sends none.
pub const REQUEST_ID: &str = "x-request-id";

/// What every handler can reach. Cheap to clone.
#[derive(Clone)]
pub struct AppState {
    pub config: Arc<Config>,
    /// Parser limits derived from `config`.
    pub limits: Arc<BvhLimits>,
    /// Set once shutdown has begun; `/readyz` then answers 503.
    pub shutting_down: Arc<AtomicBool>,
    /// Trained gait models (sized by `config.cache_models` and
    /// `config.cache_bytes`, with the `--preload` model pinned).
    pub models: Arc<crate::cache::ModelCache>,
    /// Heavy computations running and stopped (see [`input::Budget`]).
    pub computations: Arc<input::Computations>,
    /// The memory budget of `/v1/*`, shared with the model cache.
    pub memory: Arc<budget::MemoryBudget>,
    /// Where the memory budget's size came from (logged at start).
    pub memory_origin: crate::config::BudgetOrigin,
    /// The shared model store of `config.model_store`, if any.
    pub store: Option<Arc<crate::store::ModelStore>>,
}

impl AppState {
    pub fn new(config: Config) -> Self {
        let models = Arc::new(models::cache_from_config(&config));
        let setting = config.memory_budget();
        AppState {
            limits: Arc::new(config.bvh_limits()),
            memory: Arc::new(budget::MemoryBudget::new(
                setting.bytes,
                config.memory_wait(),
                models.clone(),
            )),
            memory_origin: setting.origin,
            models,
            store: models::store_from_config(&config).map(Arc::new),
            config: Arc::new(config),
            shutting_down: Arc::new(AtomicBool::new(false)),
            computations: Arc::default(),
        }
    }
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "motionsmith",
        version = "1.0.0",
        description = "Analyse and edit human motion capture clips (BVH): inspect, cycle \
                       extraction, looping, connecting, blending, PCA gait features.",
        license(name = "MIT OR Apache-2.0")
    ),
    components(schemas(
        crate::ops::problem::ProblemDocument,
        crate::ops::answer::ClipFormat,
        crate::ops::synth::SynthSkeleton,
        crate::ops::synth::SynthAction,
        crate::ops::synth::SynthFeet
    )),
    tags(
        (name = "clips", description = "Operations on BVH clips"),
        (name = "health", description = "Probes for orchestrators"),
    )
)]
struct ApiDoc;

/// The `/v1/*` operations. Each resource module contributes its router here.
fn v1_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .merge(inspect::router())
        .merge(cycle::router())
        .merge(synth::router())
        .merge(analyze::router())
        .merge(models::router())
        .merge(plots::router())
        .merge(emphasize::router())
        .merge(edit::router())
        .merge(mirror::router())
        .merge(retarget::router())
        .merge(variations::router())
}

/// Every documented route, with the OpenAPI document they describe.
fn documented_routes() -> (OpenApiRouter<AppState>, OpenApiRouter<AppState>) {
    (v1_routes(), health::router())
}

/// The OpenAPI document of the service (what `/openapi.json` serves).
pub fn openapi() -> utoipa::openapi::OpenApi {
    let (v1, health) = documented_routes();
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(v1)
        .merge(health)
        .into_openapi()
}

/// The whole service: routes, docs, limits, timeout, tracing, request ids.
pub fn router(state: AppState) -> Router {
    let config = state.config.clone();
    let http_metrics = Arc::new(metrics::HttpMetrics::new());
    let (mut v1, health) = documented_routes();
    // Innermost: only admitted, authorised requests reserve memory.
    v1 = v1.layer(axum::middleware::from_fn_with_state(
        state.memory.clone(),
        budget::reserve_memory,
    ));
    if let Some(token) = config.api_token.as_deref().filter(|t| !t.is_empty()) {
        v1 = v1.layer(axum::middleware::from_fn_with_state(
            guard::BearerToken(token.into()),
            guard::require_token,
        ));
    }
    if config.concurrency_limit > 0 {
        v1 = v1.layer(axum::middleware::from_fn_with_state(
            guard::ConcurrencyGuard::new(config.concurrency_limit),
            guard::limit_concurrency,
        ));
    }
    let (routes, api) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(v1)
        .merge(health)
        .split_for_parts();

    let timeout = config.request_timeout();
    let request_id = HeaderName::from_static(REQUEST_ID);
    let app = routes
        .merge(docs::router(api))
        .merge(page::router())
        .merge(metrics::router(http_metrics.clone()))
        .fallback(|| async { Problem::not_found("no such route") })
        .with_state(state)
        // The extractors' limit per route (it sets `DefaultBodyLimit`);
        // the outer layer caps any body at the largest limit.
        .layer(RequestBodyLimitLayer::new(config.body_limit))
        .layer(axum::middleware::from_fn_with_state(
            config.clone(),
            layers::limit_body,
        ))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            timeout,
        ))
        .layer(axum::middleware::map_response(move |r: Response| {
            layers::problem_for_bare_errors(r, timeout)
        }))
        .layer(CompressionLayer::new());
    let app = match layers::cors_layer(&config.cors_origins) {
        Some(cors) => app.layer(cors),
        None => app,
    };
    let app = app.layer(axum::middleware::from_fn_with_state(
        http_metrics,
        metrics::track,
    ));
    app.layer(
        ServiceBuilder::new()
            .layer(SetRequestIdLayer::new(request_id.clone(), MakeRequestUuid))
            .layer(
                TraceLayer::new_for_http()
                    .make_span_with(|req: &Request<_>| {
                        let id = req
                            .headers()
                            .get(REQUEST_ID)
                            .and_then(|v| v.to_str().ok())
                            .unwrap_or("-");
                        tracing::info_span!(
                            "request",
                            method = %req.method(),
                            path = %req.uri().path(),
                            request_id = %id,
                        )
                    })
                    .on_response(DefaultOnResponse::new().level(tracing::Level::INFO)),
            )
            .layer(PropagateRequestIdLayer::new(request_id)),
    )
}
