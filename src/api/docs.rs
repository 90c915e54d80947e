//! `GET /openapi.json` and the interactive docs at `/docs`. The Swagger UI
//! files are compiled into the binary (`vendored`), so the page loads
//! nothing from the internet.

use axum::Router;
use utoipa_swagger_ui::SwaggerUi;

/// Routes serving `api` at `/openapi.json` and the docs page at `/docs/`.
pub fn router<S>(api: utoipa::openapi::OpenApi) -> Router<S>
where
    S: Clone + Send + Sync + 'static,
{
    Router::from(SwaggerUi::new("/docs").url("/openapi.json", api))
}
