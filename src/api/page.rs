//! The built-in preview page: `GET /` and its scripts and stylesheet under
//! `GET /assets/{file}`. The files live in `web/` and are compiled into the
//! binary, so the page works from a single executable with no network: the
//! Content-Security-Policy lets it load nothing but the service's own
//! assets and call nothing but the service's own API.

use axum::extract::Path;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::error::ApiError;
use super::problems::{NOT_FOUND, problem_responses};

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(index))
        .routes(routes!(asset))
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

/// Asset errors: only 404 for a file the page does not have.
pub struct AssetProblems;

impl utoipa::IntoResponses for AssetProblems {
    fn responses() -> std::collections::BTreeMap<
        String,
        utoipa::openapi::RefOr<utoipa::openapi::response::Response>,
    > {
        problem_responses(&[NOT_FOUND])
    }
}

/// The preview page (HTML): upload or synthesise clips, edit them, train a
/// model, move feature sliders and watch the skeleton walk.
#[utoipa::path(
    get,
    path = "/",
    tag = "page",
    responses((status = 200, description = "The preview page", content_type = "text/html", body = String))
)]
async fn index() -> Response {
    static_file("text/html; charset=utf-8", INDEX_HTML)
}

/// A script or stylesheet of the preview page.
#[utoipa::path(
    get,
    path = "/assets/{file}",
    tag = "page",
    params(("file" = String, Path, description = "File name: `app.js`, `bvh.js` or `style.css`")),
    responses(
        (status = 200, description = "The file (JavaScript or CSS)", content_type = "text/plain", body = String),
        AssetProblems,
    )
)]
async fn asset(Path(file): Path<String>) -> Result<Response, ApiError> {
    ASSETS
        .iter()
        .find(|(name, _, _)| *name == file)
        .map(|&(_, media_type, body)| static_file(media_type, body))
        .ok_or_else(|| {
            ApiError::not_found("the preview page has no such asset").with_type("page/no-asset")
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
    }

    #[test]
    fn the_page_loads_nothing_from_other_origins() {
        for text in std::iter::once(INDEX_HTML).chain(ASSETS.iter().map(|a| a.2)) {
            assert!(!text.contains("http://") && !text.contains("https://"));
        }
    }
}
