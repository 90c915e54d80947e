//! The one failure type of the operations: a problem document (RFC 9457)
//! that the HTTP layer sends as `application/problem+json` and the CLI
//! prints. It knows no HTTP crate: the status is a plain `u16`.
//!
//! Each ops module maps its domain errors with a `From` impl in its own
//! file, using the constructors below:
//!
//! ```
//! use motionsmith::ops::problem::Problem;
//! let e = Problem::unprocessable("the clip has no periodic motion").with_type("cycle/no-periodicity");
//! assert_eq!(e.status, 422);
//! assert_eq!(e.type_, "/problems/cycle/no-periodicity");
//! ```

use std::fmt;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::domain::bvh::BvhError;
use crate::domain::interrupt::Interrupted;

/// Prefix of every problem `type` URI (a relative reference, resolved
/// against the service's own address).
pub const PROBLEM_TYPE_PREFIX: &str = "/problems/";

/// Seconds a client told to retry (overload, a stopped computation) is
/// asked to wait.
pub const RETRY_AFTER_SECS: u64 = 1;

/// A failed operation: what the service answers as a problem document
/// and the CLI prints. Boxed so that `Result<T, Problem>` stays small; its
/// members are those of [`ProblemDocument`], reached through `Deref`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Problem(Box<ProblemDocument>);

/// A problem document (RFC 9457) as sent to the client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(as = Problem)]
pub struct ProblemDocument {
    /// URI reference naming the problem class, e.g. `/problems/bvh/non-finite`.
    #[serde(rename = "type")]
    pub type_: String,
    /// Short summary of the problem class.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong with this request.
    pub detail: String,
    /// The request field at fault, when one is (`first`, `motions[2].bvh`,
    /// `labels`, `m`, ...): an extension member, so clients need not parse
    /// the `detail`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// 1-based line in the BVH text (BVH errors only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// 1-based column in characters (BVH errors only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
    /// Seconds to wait before retrying (the `Retry-After` of a 503); not a
    /// member of the document.
    #[serde(skip)]
    pub retry_after_secs: Option<u64>,
    /// The cause of an internal error: never sent to a client; the service
    /// logs it, the CLI prints it.
    #[serde(skip)]
    pub cause: Option<String>,
}

impl std::ops::Deref for Problem {
    type Target = ProblemDocument;

    fn deref(&self) -> &ProblemDocument {
        &self.0
    }
}

impl std::ops::DerefMut for Problem {
    fn deref_mut(&mut self) -> &mut ProblemDocument {
        &mut self.0
    }
}

impl Problem {
    /// A problem with this status; the type is the status's slug (e.g.
    /// `/problems/not-found`) until [`Problem::with_type`] names a finer
    /// one.
    pub fn new(status: u16, detail: impl Into<String>) -> Self {
        Problem(Box::new(ProblemDocument {
            type_: format!("{PROBLEM_TYPE_PREFIX}{}", status_slug(status)),
            title: reason_phrase(status).unwrap_or("Error").to_string(),
            status,
            detail: detail.into(),
            field: None,
            line: None,
            column: None,
            retry_after_secs: None,
            cause: None,
        }))
    }

    /// 400: the request is malformed.
    pub fn bad_request(detail: impl Into<String>) -> Self {
        Self::new(400, detail)
    }

    /// 401: missing or wrong bearer token.
    pub fn unauthorized(detail: impl Into<String>) -> Self {
        Self::new(401, detail)
    }

    /// 404: the named resource (route, model) does not exist.
    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(404, detail)
    }

    /// 413: the request or its content is over a configured limit.
    pub fn too_large(detail: impl Into<String>) -> Self {
        Self::new(413, detail)
    }

    /// 415: the body's media type is not one the endpoint takes.
    pub fn unsupported_media_type(detail: impl Into<String>) -> Self {
        Self::new(415, detail)
    }

    /// 422: well-formed input the operation cannot use.
    pub fn unprocessable(detail: impl Into<String>) -> Self {
        Self::new(422, detail)
    }

    /// 503 with a retry delay: the service is overloaded or out of time.
    pub fn unavailable(detail: impl Into<String>, retry_after_secs: u64) -> Self {
        let mut e = Self::new(503, detail);
        e.retry_after_secs = Some(retry_after_secs);
        e
    }

    /// An internal error (500): the cause is kept for the log (service) or
    /// stderr (CLI), never in the document.
    pub fn internal(cause: impl fmt::Display) -> Self {
        let mut e = Self::new(
            500,
            "the server failed to handle the request; the cause is in its log",
        );
        e.cause = Some(cause.to_string());
        e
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

    /// Names the request field at fault (`"second"` for the second clip of
    /// a connect) in [`ProblemDocument::field`], and prefixes the detail with it
    /// (`"second: ..."`) for readers of the text. A field named inside an
    /// outer one becomes a path: `motions[2]` then `bvh` is `motions[2].bvh`.
    pub fn in_field(mut self, field: &str) -> Self {
        self.detail = format!("{field}: {}", self.detail);
        self.field = Some(match self.field.take() {
            Some(inner) => format!("{field}.{inner}"),
            None => field.to_string(),
        });
        self
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match reason_phrase(self.status) {
            Some(reason) => write!(f, "{} {reason}: {}", self.status, self.detail),
            None => write!(f, "{}: {}", self.status, self.detail),
        }
    }
}

impl std::error::Error for Problem {}

/// Limit errors are 413, everything else the parser rejects is 400; both
/// carry the line and column.
impl From<BvhError> for Problem {
    fn from(e: BvhError) -> Self {
        let status = if e.kind.is_limit() { 413 } else { 400 };
        Problem::new(status, e.to_string())
            .with_type(&format!("bvh/{}", e.kind.code()))
            .at(e.line, e.column)
    }
}

/// Errors from decoding a JSON document: syntax errors are 400, a
/// document of the wrong shape 422; both with the JSON's line and column.
impl From<serde_json::Error> for Problem {
    fn from(e: serde_json::Error) -> Self {
        use serde_json::error::Category;
        let (status, slug) = match e.classify() {
            Category::Data => (422, "json/data"),
            Category::Syntax | Category::Eof | Category::Io => (400, "json/syntax"),
        };
        let err = Problem::new(status, format!("invalid JSON body: {e}")).with_type(slug);
        if e.line() > 0 {
            err.at(e.line(), e.column())
        } else {
            err
        }
    }
}

/// A domain computation stopped by its interrupt: the service's time
/// budget or a gone client (the service replaces this answer with its
/// own when the budget ran out).
impl From<Interrupted> for Problem {
    fn from(_: Interrupted) -> Self {
        Problem::unavailable("the computation was stopped", RETRY_AFTER_SECS)
            .with_type("cpu-budget")
    }
}

/// The standard reason phrase of a status (RFC 9110), as the problem's
/// `title`: the `http` crate's table of them.
pub fn reason_phrase(status: u16) -> Option<&'static str> {
    http::StatusCode::from_u16(status)
        .ok()
        .and_then(|s| s.canonical_reason())
}

/// Lower-case, hyphenated name of a status for the default problem type:
/// `too-large`.
fn status_slug(status: u16) -> &'static str {
    match status {
        400 => "bad-request",
        401 => "unauthorized",
        404 => "not-found",
        405 => "method-not-allowed",
        406 => "not-acceptable",
        408 => "request-timeout",
        413 => "too-large",
        415 => "unsupported-media-type",
        422 => "unprocessable",
        429 => "too-many-requests",
        500 => "internal",
        503 => "unavailable",
        504 => "timeout",
        s if (400..500).contains(&s) => "client-error",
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
        let e = Problem::from(parse(two_joints, &limits).unwrap_err());
        assert_eq!(e.status, 413);
        assert!(e.line.is_some());

        let p = Problem::from(parse("HIERARCHY\nBONE x\n", &BvhLimits::default()).unwrap_err());
        assert_eq!(p.status, 400);
        assert_eq!((p.line, p.column), (Some(2), Some(1)));
        assert_eq!(p.type_, "/problems/bvh/unexpected-token");
    }

    #[test]
    fn internal_errors_keep_their_cause_out_of_the_document() {
        let p = Problem::internal("secret path /etc/shadow");
        assert_eq!(p.status, 500);
        assert!(!p.detail.contains("shadow"));
        let json = serde_json::to_string(&p).expect("serialises");
        assert!(!json.contains("shadow"), "{json}");
        assert_eq!(p.cause.as_deref(), Some("secret path /etc/shadow"));
    }

    #[test]
    fn a_field_is_named_in_the_document_and_the_detail() {
        let p = Problem::bad_request("bad")
            .in_field("bvh")
            .in_field("motions[2]");
        assert_eq!(p.field.as_deref(), Some("motions[2].bvh"));
        assert_eq!(p.detail, "motions[2]: bvh: bad");
        let json = serde_json::to_value(&p).expect("serialises");
        assert_eq!(json["field"], "motions[2].bvh");
    }

    #[test]
    fn titles_are_the_standard_reason_phrases() {
        for status in [400u16, 401, 404, 405, 413, 415, 422, 500, 503] {
            let ours = Problem::new(status, "x").title.clone();
            assert!(!ours.is_empty() && ours != "Error", "{status}");
        }
        assert_eq!(
            Problem::new(422, "x").title.as_str(),
            "Unprocessable Entity"
        );
        assert_eq!(Problem::new(599, "x").title.as_str(), "Error");
    }
}
