//! The one place where a failed operation leaves the service: a
//! [`Problem`] becomes an `application/problem+json` answer (RFC 9457),
//! with `Retry-After` when it asks for a retry, and the cause of an
//! internal error goes to the log. Also the problems of axum's own
//! rejections (JSON body, query string).
//!
//! ```
//! use axum::response::IntoResponse;
//! use motionsmith::ops::problem::Problem;
//! let response = Problem::unprocessable("the clip has no periodic motion").into_response();
//! assert_eq!(response.status(), 422);
//! ```

use axum::extract::rejection::{JsonRejection, QueryRejection};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

use crate::ops::problem::Problem;

/// Media type of problem documents.
pub const PROBLEM_JSON: &str = "application/problem+json";

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        if let Some(cause) = &self.cause {
            tracing::error!(cause = %cause, "internal error");
        }
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = match serde_json::to_vec(&self) {
            Ok(body) => body,
            // A struct of strings and integers always serialises.
            Err(_) => b"{}".to_vec(),
        };
        let mut response = (status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(secs) = self.retry_after_secs {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(secs));
        }
        response
    }
}

/// A problem of this HTTP status (for the answers made outside any
/// operation: unknown routes and methods, timeouts).
pub fn problem_of(status: StatusCode, detail: impl Into<String>) -> Problem {
    Problem::new(status.as_u16(), detail)
}

/// The problem of a JSON body axum refused: syntax, shape or content type.
impl From<JsonRejection> for Problem {
    fn from(rejection: JsonRejection) -> Self {
        let status = rejection.status();
        let slug = match &rejection {
            JsonRejection::JsonSyntaxError(_) => Some("json/syntax"),
            JsonRejection::JsonDataError(_) => Some("json/data"),
            JsonRejection::MissingJsonContentType(_) => Some("json/content-type"),
            _ => None,
        };
        let problem = problem_of(status, rejection.body_text());
        match slug {
            Some(slug) => problem.with_type(slug),
            None => problem,
        }
    }
}

/// The problem of a query string axum could not decode.
impl From<QueryRejection> for Problem {
    fn from(rejection: QueryRejection) -> Self {
        Problem::bad_request(rejection.body_text()).with_type("query")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_retry_is_asked_with_retry_after() {
        let response = Problem::unavailable("busy", 7).into_response();
        assert_eq!(response.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(response.headers()[header::RETRY_AFTER], "7");
        assert_eq!(response.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
    }
}
