//! OpenAPI descriptions of the problem+json error answers, shared by every
//! operation: `responses((status = 200, ...), ClipProblems)`.
//!
//! An endpoint with another set writes its own type in three lines:
//!
//! ```ignore
//! pub struct ModelProblems;
//! impl utoipa::IntoResponses for ModelProblems {
//!     fn responses() -> BTreeMap<String, RefOr<Response>> {
//!         problem_responses(&[BAD_REQUEST, UNAUTHORIZED, NOT_FOUND, UNAVAILABLE])
//!     }
//! }
//! ```

use std::collections::BTreeMap;

use utoipa::IntoResponses;
use utoipa::openapi::{ContentBuilder, Ref, RefOr, Response, ResponseBuilder};

use super::error::PROBLEM_JSON;

/// A documented error status and what it means for the operation.
pub type ProblemStatus = (u16, &'static str);

pub const BAD_REQUEST: ProblemStatus = (
    400,
    "Malformed request: bad JSON, query or BVH (BVH errors carry line and column)",
);
pub const UNAUTHORIZED: ProblemStatus = (
    401,
    "Missing or wrong bearer token (only when the service has a token set)",
);
pub const NOT_FOUND: ProblemStatus = (404, "No such resource");
pub const TOO_LARGE: ProblemStatus = (
    413,
    "Body, frames, joints or nesting over a configured limit",
);
pub const UNSUPPORTED_MEDIA_TYPE: ProblemStatus = (415, "Content type not accepted");
pub const UNPROCESSABLE: ProblemStatus = (422, "Well-formed input the operation cannot use");
pub const UNAVAILABLE: ProblemStatus = (
    503,
    "Overloaded or out of time; retry after the Retry-After seconds",
);

/// One problem+json response per status, referring to the `Problem` schema.
pub fn problem_responses(statuses: &[ProblemStatus]) -> BTreeMap<String, RefOr<Response>> {
    statuses
        .iter()
        .map(|&(status, description)| {
            let content = ContentBuilder::new()
                .schema(Some(Ref::from_schema_name("Problem")))
                .build();
            let response = ResponseBuilder::new()
                .description(description)
                .content(PROBLEM_JSON, content)
                .build();
            (status.to_string(), RefOr::T(response))
        })
        .collect()
}

/// Errors of endpoints that take a clip in the body.
pub struct ClipProblems;

impl IntoResponses for ClipProblems {
    fn responses() -> BTreeMap<String, RefOr<Response>> {
        problem_responses(&[
            BAD_REQUEST,
            UNAUTHORIZED,
            TOO_LARGE,
            UNSUPPORTED_MEDIA_TYPE,
            UNPROCESSABLE,
            UNAVAILABLE,
        ])
    }
}

/// Errors of `GET /v1/*` endpoints driven by the query string.
pub struct QueryProblems;

impl IntoResponses for QueryProblems {
    fn responses() -> BTreeMap<String, RefOr<Response>> {
        problem_responses(&[
            BAD_REQUEST,
            UNAUTHORIZED,
            TOO_LARGE,
            UNPROCESSABLE,
            UNAVAILABLE,
        ])
    }
}
