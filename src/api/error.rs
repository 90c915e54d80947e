//! The one error type of the HTTP layer. Every failure leaves the service as
//! an `application/problem+json` document (RFC 9457) built here.
//!
//! Other api modules map their domain errors with a `From` impl in their own
//! file, using the constructors below:
//!
//! ```
//! use motionsmith::api::error::ApiError;
//! use axum::http::StatusCode;
//! let e = ApiError::unprocessable("the clip has no periodic motion").with_type("cycle/no-periodicity");
//! assert_eq!(e.status(), StatusCode::UNPROCESSABLE_ENTITY);
//! ```

use std::fmt;

use axum::extract::rejection::{JsonRejection, QueryRejection};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::domain::bvh::BvhError;

/// Media type of problem documents.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Prefix of every problem `type` URI (a relative reference, resolved
/// against the service's own address).
pub const PROBLEM_TYPE_PREFIX: &str = "/problems/";

/// A problem document (RFC 9457) as sent to the client.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, ToSchema)]
pub struct Problem {
    /// URI reference naming the problem class, e.g. `/problems/bvh/non-finite`.
    #[serde(rename = "type")]
    pub type_: String,
    /// Short summary of the problem class.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong with this request.
    pub detail: String,
    /// 1-based line in the BVH text (BVH errors only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// 1-based column in characters (BVH errors only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
}

/// An error answer: status, problem class and a client-safe detail.
#[derive(Debug, Clone)]
pub struct ApiError {
    status: StatusCode,
    type_: String,
    detail: String,
    line: Option<usize>,
    column: Option<usize>,
    retry_after_secs: Option<u64>,
}

impl ApiError {
    /// An error with this status; the problem type is the status's slug
    /// (e.g. `/problems/not-found`) until [`ApiError::with_type`] names a
    /// finer one.
    pub fn new(status: StatusCode, detail: impl Into<String>) -> Self {
        ApiError {
            status,
            type_: format!("{PROBLEM_TYPE_PREFIX}{}", status_slug(status)),
            detail: detail.into(),
            line: None,
            column: None,
            retry_after_secs: None,
        }
    }

    /// 400: the request is malformed.
    pub fn bad_request(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, detail)
    }

    /// 401: missing or wrong bearer token.
    pub fn unauthorized(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::UNAUTHORIZED, detail)
    }

    /// 404: the named resource (route, model) does not exist.
    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, detail)
    }

    /// 413: the request or its content is over a configured limit.
    pub fn too_large(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::PAYLOAD_TOO_LARGE, detail)
    }

    /// 415: the body's media type is not one the endpoint takes.
    pub fn unsupported_media_type(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::UNSUPPORTED_MEDIA_TYPE, detail)
    }

    /// 422: well-formed input the operation cannot use.
    pub fn unprocessable(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, detail)
    }

    /// 503 with `Retry-After`: the service is overloaded or out of time.
    pub fn unavailable(detail: impl Into<String>, retry_after_secs: u64) -> Self {
        let mut e = Self::new(StatusCode::SERVICE_UNAVAILABLE, detail);
        e.retry_after_secs = Some(retry_after_secs);
        e
    }

    /// 500. The cause is logged here and never sent to the client.
    pub fn internal(cause: impl fmt::Display) -> Self {
        tracing::error!(cause = %cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the server failed to handle the request; the cause is in its log",
        )
    }

    /// Names the problem class, relative to [`PROBLEM_TYPE_PREFIX`]
    /// (`"cycle/no-periodicity"` becomes `/problems/cycle/no-periodicity`).
    pub fn with_type(mut self, slug: &str) -> Self {
        self.type_ = format!("{PROBLEM_TYPE_PREFIX}{slug}");
        self
    }

    /// Adds a 1-based line and column (in characters) to the problem.
    pub fn at(mut self, line: usize, column: usize) -> Self {
        self.line = Some(line);
        self.column = Some(column);
        self
    }

    /// Prefixes the detail with where the problem is, e.g. the request field
    /// (`"second: ..."` for the second clip of a connect).
    pub fn in_field(mut self, field: &str) -> Self {
        self.detail = format!("{field}: {}", self.detail);
        self
    }

    pub fn status(&self) -> StatusCode {
        self.status
    }

    /// The problem document this error renders.
    pub fn problem(&self) -> Problem {
        Problem {
            type_: self.type_.clone(),
            title: title_of(self.status).to_string(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            line: self.line,
            column: self.column,
        }
    }
}

impl fmt::Display for ApiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.status, self.detail)
    }
}

impl std::error::Error for ApiError {}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = match serde_json::to_vec(&self.problem()) {
            Ok(body) => body,
            // A struct of strings and integers always serialises.
            Err(_) => b"{}".to_vec(),
        };
        let mut response = (self.status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(secs) = self.retry_after_secs {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(secs));
        }
        response
    }
}

/// Limit errors are 413, everything else the parser rejects is 400; both
/// carry the line and column.
impl From<BvhError> for ApiError {
    fn from(e: BvhError) -> Self {
        let status = if e.kind.is_limit() {
            StatusCode::PAYLOAD_TOO_LARGE
        } else {
            StatusCode::BAD_REQUEST
        };
        ApiError::new(status, e.to_string())
            .with_type(&format!("bvh/{}", e.kind.code()))
            .at(e.line, e.column)
    }
}

impl From<JsonRejection> for ApiError {
    fn from(rejection: JsonRejection) -> Self {
        let status = rejection.status();
        let slug = match &rejection {
            JsonRejection::JsonSyntaxError(_) => "json/syntax",
            JsonRejection::JsonDataError(_) => "json/data",
            JsonRejection::MissingJsonContentType(_) => "json/content-type",
            _ => status_slug(status),
        };
        ApiError::new(status, rejection.body_text()).with_type(slug)
    }
}

impl From<QueryRejection> for ApiError {
    fn from(rejection: QueryRejection) -> Self {
        ApiError::bad_request(rejection.body_text()).with_type("query")
    }
}

/// Errors from decoding a JSON request body: syntax errors are 400, a
/// document of the wrong shape 422; both with the JSON's line and column.
impl From<serde_json::Error> for ApiError {
    fn from(e: serde_json::Error) -> Self {
        use serde_json::error::Category;
        let (status, slug) = match e.classify() {
            Category::Data => (StatusCode::UNPROCESSABLE_ENTITY, "json/data"),
            Category::Syntax | Category::Eof | Category::Io => {
                (StatusCode::BAD_REQUEST, "json/syntax")
            }
        };
        let err = ApiError::new(status, format!("invalid JSON body: {e}")).with_type(slug);
        if e.line() > 0 {
            err.at(e.line(), e.column())
        } else {
            err
        }
    }
}

fn title_of(status: StatusCode) -> &'static str {
    status.canonical_reason().unwrap_or("Error")
}

/// Lower-case, hyphenated reason phrase: `payload-too-large`.
fn status_slug(status: StatusCode) -> &'static str {
    match status {
        StatusCode::BAD_REQUEST => "bad-request",
        StatusCode::UNAUTHORIZED => "unauthorized",
        StatusCode::NOT_FOUND => "not-found",
        StatusCode::METHOD_NOT_ALLOWED => "method-not-allowed",
        StatusCode::NOT_ACCEPTABLE => "not-acceptable",
        StatusCode::REQUEST_TIMEOUT => "request-timeout",
        StatusCode::PAYLOAD_TOO_LARGE => "too-large",
        StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported-media-type",
        StatusCode::UNPROCESSABLE_ENTITY => "unprocessable",
        StatusCode::TOO_MANY_REQUESTS => "too-many-requests",
        StatusCode::INTERNAL_SERVER_ERROR => "internal",
        StatusCode::SERVICE_UNAVAILABLE => "unavailable",
        StatusCode::GATEWAY_TIMEOUT => "timeout",
        s if s.is_client_error() => "client-error",
        _ => "server-error",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::bvh::{BvhLimits, parse};

    #[test]
    fn limit_errors_are_413_and_syntax_errors_400_with_position() {
        let limits = BvhLimits {
            max_joints: 1,
            ..BvhLimits::default()
        };
        let two_joints = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 0\nJOINT b\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\n}\n";
        let e = ApiError::from(parse(two_joints, &limits).unwrap_err());
        assert_eq!(e.status(), StatusCode::PAYLOAD_TOO_LARGE);
        assert!(e.problem().line.is_some());

        let e = ApiError::from(parse("HIERARCHY\nBONE x\n", &BvhLimits::default()).unwrap_err());
        let p = e.problem();
        assert_eq!(p.status, 400);
        assert_eq!((p.line, p.column), (Some(2), Some(1)));
        assert_eq!(p.type_, "/problems/bvh/unexpected-token");
    }

    #[test]
    fn internal_errors_do_not_echo_their_cause() {
        let p = ApiError::internal("secret path /etc/shadow").problem();
        assert_eq!(p.status, 500);
        assert!(!p.detail.contains("shadow"));
    }
}
