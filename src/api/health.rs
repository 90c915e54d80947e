//! Liveness and readiness probes: `GET /healthz` answers whenever the process
//! serves at all; `GET /readyz` turns 503 once shutdown has begun, so a load
//! balancer stops sending new work while in-flight requests finish.

use std::sync::atomic::Ordering;

use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::problems::{ProblemStatus, problem_responses};
use crate::ops::problem::Problem;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(healthz))
        .routes(routes!(readyz))
}

/// A probe's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// `ok` (healthz) or `ready` (readyz).
    pub status: String,
    /// The service's version (the crate version).
    pub version: String,
}

/// Readiness errors: only 503 while shutting down.
pub struct ReadyProblems;

const SHUTTING_DOWN: ProblemStatus = (503, "Shutting down; in-flight requests are finishing");

impl utoipa::IntoResponses for ReadyProblems {
    fn responses() -> std::collections::BTreeMap<
        String,
        utoipa::openapi::RefOr<utoipa::openapi::response::Response>,
    > {
        problem_responses(&[SHUTTING_DOWN])
    }
}

/// Liveness probe.
#[utoipa::path(
    get,
    path = "/healthz",
    tag = "health",
    responses((status = 200, description = "The process is serving", body = Health))
)]
async fn healthz() -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        version: env!("CARGO_PKG_VERSION").into(),
    })
}

/// Readiness probe.
#[utoipa::path(
    get,
    path = "/readyz",
    tag = "health",
    responses(
        (status = 200, description = "Ready for requests", body = Health),
        ReadyProblems,
    )
)]
async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, Problem> {
    if state.shutting_down.load(Ordering::Relaxed) {
        return Err(
            Problem::unavailable("the service is shutting down", 1).with_type("shutting-down")
        );
    }
    Ok(Json(Health {
        status: "ready".into(),
        version: env!("CARGO_PKG_VERSION").into(),
    }))
}
