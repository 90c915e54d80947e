//! The built-in preview page: `GET /` and its scripts and stylesheet under
//! `GET /assets/{file}`. The files live in `web/` and are compiled into the
//! binary, so the page works from a single executable with no network: the
//! Content-Security-Policy lets it load nothing but the service's own
//! assets and call nothing but the service's own API.
//!
//! Like the interactive docs at `/docs`, the page is a user interface rather
//! than part of the HTTP API, so its routes stay out of the OpenAPI document.

use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use super::AppState;
use crate::ops::problem::Problem;

/// The page's routes; merged beside the docs, outside `/v1` and its token.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/", get(index))
        .route("/assets/{file}", get(asset))
}

const INDEX_HTML: &str = include_str!("../../web/index.html");

/// The assets the page loads, by file name: (name, media type, contents).
const ASSETS: &[(&str, &str, &str)] = &[
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../../web/app.js"),
    ),
    (
        "bvh.js",
        "text/javascript; charset=utf-8",
        include_str!("../../web/bvh.js"),
    ),
    (
        "scene.js",
        "text/javascript; charset=utf-8",
        include_str!("../../web/scene.js"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../../web/style.css"),
    ),
];

/// Only same-origin scripts, styles and requests; the favicon is a data URL.
const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
                   img-src 'self' data: blob:; connect-src 'self'; \
                   base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

fn static_file(media_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, HeaderValue::from_static(media_type)),
            (
                header::CONTENT_SECURITY_POLICY,
                HeaderValue::from_static(CSP),
            ),
            // Assets change with the binary; revalidate rather than cache stale.
            (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
            (
                header::X_CONTENT_TYPE_OPTIONS,
                HeaderValue::from_static("nosniff"),
            ),
        ],
        body,
    )
        .into_response()
}

/// The preview page (HTML): upload or synthesise clips, edit them, train a
/// model, move feature sliders and watch the skeleton walk.
async fn index() -> Response {
    static_file("text/html; charset=utf-8", INDEX_HTML)
}

/// A script or stylesheet of the preview page.
async fn asset(Path(file): Path<String>) -> Result<Response, Problem> {
    ASSETS
        .iter()
        .find(|(name, _, _)| *name == file)
        .map(|&(_, media_type, body)| static_file(media_type, body))
        .ok_or_else(|| {
            Problem::not_found("the preview page has no such asset").with_type("page/no-asset")
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_asset_the_page_links_is_compiled_in() {
        for (name, _, body) in ASSETS {
            assert!(!body.is_empty(), "{name} is empty");
        }
        for linked in ["/assets/app.js", "/assets/style.css"] {
            assert!(
                INDEX_HTML.contains(linked),
                "index.html does not link {linked}"
            );
            let file = linked.trim_start_matches("/assets/");
            assert!(
                ASSETS.iter().any(|(n, _, _)| *n == file),
                "{file} is not served"
            );
        }
        // app.js imports bvh.js relative to itself.
        assert!(ASSETS[0].2.contains("from './bvh.js'"));
        assert!(ASSETS[0].2.contains("from './scene.js'"));
    }

    #[test]
    fn the_page_loads_nothing_from_other_origins() {
        for text in std::iter::once(INDEX_HTML).chain(ASSETS.iter().map(|a| a.2)) {
            assert!(!text.contains("http://") && !text.contains("https://"));
        }
    }

    async fn get(path: &str) -> Response {
        use tower::ServiceExt;
        let state = AppState::new(crate::config::Config::default());
        let request = axum::http::Request::get(path)
            .body(axum::body::Body::empty())
            .expect("a valid request");
        router()
            .with_state(state)
            .oneshot(request)
            .await
            .expect("infallible")
    }

    #[tokio::test]
    async fn the_page_and_its_assets_are_served_with_their_types_and_policy() {
        for (path, media_type) in [
            ("/", "text/html; charset=utf-8"),
            ("/assets/app.js", "text/javascript; charset=utf-8"),
            ("/assets/bvh.js", "text/javascript; charset=utf-8"),
            ("/assets/scene.js", "text/javascript; charset=utf-8"),
            ("/assets/style.css", "text/css; charset=utf-8"),
        ] {
            let response = get(path).await;
            assert_eq!(response.status(), 200, "{path}");
            assert_eq!(response.headers()[header::CONTENT_TYPE], media_type);
            assert_eq!(response.headers()[header::CONTENT_SECURITY_POLICY], CSP);
        }
    }

    #[tokio::test]
    async fn an_unknown_asset_is_a_problem_document_not_a_file() {
        let response = get("/assets/..%2FCargo.toml").await;
        assert_eq!(response.status(), 404);
        assert_eq!(
            response.headers()[header::CONTENT_TYPE],
            super::super::error::PROBLEM_JSON
        );
    }
}
