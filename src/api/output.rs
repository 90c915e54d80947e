//! Responses of clip-producing endpoints: JSON `{"bvh": "...", "report":
//! {...}}`, the BVH text alone when the client asks with `?format=bvh` or
//! `Accept: text/plain`, or glTF (`?format=gltf`, `?format=glb`); the BVH
//! in the lossless or the portable form (`bvh_form`).

use axum::extract::{FromRequestParts, Query};
use axum::http::request::Parts;
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use crate::ops::answer::{ClipAnswer, ClipFormat, Encoded, Output, OutputOptions};
use crate::ops::problem::Problem;

/// Media type of BVH text answers.
pub const BVH_TEXT: &str = ClipFormat::Bvh.media_type();

/// The output options of clip-producing endpoints in the query string
/// (`format`, `bvh_form`, `unit_scale`), documented as query parameters.
pub type FormatParam = OutputOptions;

/// Extractor for the answer's output: the query's options, and the format
/// `Accept` prefers for when neither the query nor the body names one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputFormat {
    query: OutputOptions,
    accepted: ClipFormat,
}

impl OutputFormat {
    /// The query's options, `accepted` the default format.
    pub fn new(query: OutputOptions, accepted: ClipFormat) -> Self {
        OutputFormat { query, accepted }
    }

    /// The same query options with `format` as the default format,
    /// whatever `Accept` prefers.
    pub fn defaulting_to(self, format: ClipFormat) -> Self {
        OutputFormat {
            accepted: format,
            ..self
        }
    }

    /// The output: each option from the query, else from the JSON body's
    /// fields, else its default (the format `Accept` prefers).
    pub fn with_body(&self, body: &OutputOptions) -> Output {
        self.query.or(body).resolve(self.accepted)
    }

    /// The output of a request whose options are all in the query.
    pub fn from_query(&self) -> Output {
        self.with_body(&OutputOptions::default())
    }
}

impl<S: Send + Sync> FromRequestParts<S> for OutputFormat {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        let Query(query) = Query::<OutputOptions>::try_from_uri(&parts.uri).map_err(|_| {
            Problem::bad_request(
                "`format` must be `json`, `bvh`, `gltf` or `glb`, `bvh_form` `lossless` or \
                 `portable`, and `unit_scale` a number",
            )
            .with_type("query")
        })?;
        Ok(OutputFormat::new(
            query,
            preferred_by_accept(&parts.headers),
        ))
    }
}

/// Chooses between JSON and BVH text by the `Accept` header's quality
/// values; a tie (including `*/*` or no header) goes to JSON.
fn preferred_by_accept(headers: &HeaderMap) -> ClipFormat {
    let mut json_q: Option<(u8, f32)> = None;
    let mut text_q: Option<(u8, f32)> = None;
    for value in headers.get_all(header::ACCEPT) {
        let Ok(value) = value.to_str() else { continue };
        for range in value.split(',') {
            let mut parts = range.split(';');
            let media = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            let q = parts
                .filter_map(|p| p.trim().strip_prefix("q="))
                .find_map(|q| q.trim().parse::<f32>().ok())
                .unwrap_or(1.0);
            // Specificity: exact type 2, `type/*` 1, `*/*` 0; the most
            // specific matching range decides a type's quality.
            let offer = |slot: &mut Option<(u8, f32)>, exact: &str, family: &str| {
                let spec = if media == exact {
                    2
                } else if media == family {
                    1
                } else if media == "*/*" {
                    0
                } else {
                    return;
                };
                if slot.is_none_or(|(s, _)| spec > s) {
                    *slot = Some((spec, q));
                }
            };
            offer(&mut json_q, "application/json", "application/*");
            offer(&mut text_q, "text/plain", "text/*");
        }
    }
    let json = json_q.map_or(0.0, |(_, q)| q);
    let text = text_q.map_or(0.0, |(_, q)| q);
    if text > json {
        ClipFormat::Bvh
    } else {
        ClipFormat::Json
    }
}

impl<R: Serialize> ClipAnswer<R> {
    /// The answer in the asked output (CPU work: call it in a blocking
    /// closure).
    pub fn render(self, output: &Output) -> Result<Response, Problem> {
        self.encode(output).map(encoded)
    }
}

/// An encoded answer with its media type.
pub fn encoded(answer: Encoded) -> Response {
    let mut response = answer.bytes.into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(answer.media_type),
    );
    response
}

/// A BVH text answer.
pub fn bvh_text(text: String) -> Response {
    let mut response = text.into_response();
    response
        .headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(BVH_TEXT));
    response
}

/// An `application/json` answer from already serialised bytes.
pub fn json_bytes(body: Vec<u8>) -> Response {
    let mut response = body.into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accept(value: &str) -> ClipFormat {
        let mut headers = HeaderMap::new();
        headers.insert(header::ACCEPT, HeaderValue::from_str(value).unwrap());
        preferred_by_accept(&headers)
    }

    #[test]
    fn accept_header_picks_bvh_only_when_text_is_preferred() {
        assert_eq!(preferred_by_accept(&HeaderMap::new()), ClipFormat::Json);
        assert_eq!(accept("*/*"), ClipFormat::Json);
        assert_eq!(accept("text/plain"), ClipFormat::Bvh);
        assert_eq!(
            accept("application/json, text/plain;q=0.5"),
            ClipFormat::Json
        );
        assert_eq!(
            accept("application/json;q=0.2, text/plain"),
            ClipFormat::Bvh
        );
        assert_eq!(accept("text/*, application/json;q=0.9"), ClipFormat::Bvh);
        assert_eq!(
            accept("text/html,application/xhtml+xml,*/*;q=0.8"),
            ClipFormat::Json
        );
    }
}
