//! Cross-cutting layers of the router: CORS from the configuration, the
//! body limit of each route, and problem documents for error answers
//! produced outside the handlers.

use std::sync::Arc;
use std::time::Duration;

use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderName, HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tower::{Layer, ServiceExt};
use tower_http::cors::{AllowOrigin, Any, CorsLayer};

use crate::config::Config;

use super::REQUEST_ID;
use super::error::{PROBLEM_JSON, problem_of};
use super::guard;
use crate::ops::problem::Problem;

/// CORS for the configured origins; `None` (no CORS headers at all) when
/// none are configured.
pub fn cors_layer(origins: &[String]) -> Option<CorsLayer> {
    let origins: Vec<&str> = origins
        .iter()
        .map(|o| o.trim())
        .filter(|o| !o.is_empty())
        .collect();
    if origins.is_empty() {
        return None;
    }
    let allow = if origins.contains(&"*") {
        AllowOrigin::any()
    } else {
        let values: Vec<HeaderValue> = origins
            .iter()
            .filter_map(|o| HeaderValue::from_str(o).ok())
            .collect();
        AllowOrigin::list(values)
    };
    Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods(Any)
            .allow_headers(Any)
            .expose_headers([HeaderName::from_static(REQUEST_ID)]),
    )
}

/// The body limit that applies to a request, in bytes (an extension set by
/// [`limit_body`], read when the body is refused).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BodyLimit(pub usize);

/// The 413 answer for a body over `limit` bytes.
pub fn body_too_large(limit: usize) -> Problem {
    Problem::too_large(format!(
        "the request body is larger than the limit of {limit} bytes for this endpoint"
    ))
    .with_type("body-too-large")
}

/// Applies [`Config::body_limit_for`] to the request's route: a declared
/// `Content-Length` over it is refused without buffering the body (it is
/// read and discarded first, see [`guard::drain`]), and the
/// body extractors stop reading at it (they answer 413).
pub async fn limit_body(State(config): State<Arc<Config>>, req: Request, next: Next) -> Response {
    let limit = config.body_limit_for(req.uri().path());
    let declared = req
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        // Read first, so that a client still sending sees the 413.
        guard::drain(req).await;
        return body_too_large(limit).into_response();
    }
    let mut req = req;
    req.extensions_mut().insert(BodyLimit(limit));
    // The extractors' own limit (one `Limited` around the body, whose error
    // axum recognises as 413), set for this route instead of the global one.
    match DefaultBodyLimit::max(limit).layer(next).oneshot(req).await {
        Ok(response) => response,
        Err(never) => match never {},
    }
}

/// Error answers produced outside the handlers (unknown method, timeout,
/// body limit on `Content-Length`) come without a body or as plain text;
/// they are given a problem document here so that every error has one shape.
pub async fn problem_for_bare_errors(response: Response, timeout: Duration) -> Response {
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if is_problem {
        return response;
    }
    let error = match status {
        StatusCode::SERVICE_UNAVAILABLE => Problem::unavailable(
            format!(
                "the request took longer than the limit of {} s",
                timeout.as_secs()
            ),
            guard::RETRY_AFTER_SECS,
        )
        .with_type("timeout"),
        StatusCode::PAYLOAD_TOO_LARGE => {
            Problem::too_large("the request body is larger than the configured limit")
                .with_type("body-too-large")
        }
        StatusCode::METHOD_NOT_ALLOWED => {
            problem_of(status, "this route does not take that method")
        }
        s if s.is_server_error() => problem_of(s, "the server failed to handle the request"),
        s => problem_of(s, s.canonical_reason().unwrap_or("request refused")),
    };
    let (mut parts, _) = response.into_parts();
    let mut rendered = error.into_response();
    parts.headers.remove(header::CONTENT_LENGTH);
    for (name, value) in rendered.headers_mut().drain() {
        if let Some(name) = name {
            parts.headers.insert(name, value);
        }
    }
    Response::from_parts(parts, rendered.into_body())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::problem::Problem;
    use http_body_util::BodyExt;

    async fn problem_of(response: Response) -> (Response, Problem) {
        let converted = problem_for_bare_errors(response, Duration::from_secs(7)).await;
        let (parts, body) = converted.into_parts();
        let bytes = body.collect().await.unwrap().to_bytes();
        let problem = serde_json::from_slice(&bytes).expect("a problem document");
        (
            Response::from_parts(parts, axum::body::Body::empty()),
            problem,
        )
    }

    #[tokio::test]
    async fn a_bare_timeout_becomes_a_503_problem_naming_the_limit() {
        let (response, p) = problem_of(StatusCode::SERVICE_UNAVAILABLE.into_response()).await;
        assert_eq!(response.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
        assert_eq!(response.headers()[header::RETRY_AFTER], "1");
        assert_eq!(p.status, 503);
        assert_eq!(p.type_, "/problems/timeout");
        assert!(p.detail.contains("7 s"));
    }

    #[tokio::test]
    async fn a_plain_text_error_keeps_its_status_and_other_headers() {
        let mut bare = (StatusCode::METHOD_NOT_ALLOWED, "nope").into_response();
        bare.headers_mut()
            .insert(header::ALLOW, HeaderValue::from_static("POST"));
        let (response, p) = problem_of(bare).await;
        assert_eq!(response.status(), StatusCode::METHOD_NOT_ALLOWED);
        assert_eq!(response.headers()[header::ALLOW], "POST");
        assert_eq!(p.status, 405);
    }

    #[tokio::test]
    async fn successes_and_problem_documents_pass_unchanged() {
        let ok = problem_for_bare_errors("fine".into_response(), Duration::from_secs(1)).await;
        assert_eq!(ok.status(), StatusCode::OK);
        let already = Problem::unprocessable("kept").into_response();
        let (_, p) = problem_of(already).await;
        assert_eq!(p.detail, "kept");
    }

    #[test]
    fn cors_is_off_without_origins() {
        assert!(cors_layer(&[]).is_none());
        assert!(cors_layer(&[" ".into()]).is_none());
        assert!(cors_layer(&["http://a.test".into()]).is_some());
    }
}
