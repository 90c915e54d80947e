//! Responses of clip-producing endpoints: JSON `{"bvh": "...", "report":
//! {...}}`, or the BVH text alone when the client asks with `?format=bvh` or
//! `Accept: text/plain`.

use axum::extract::{FromRequestParts, Query};
use axum::http::request::Parts;
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::IntoParams;

use super::input::blocking;
use crate::domain::bvh::{self, Bvh};
use crate::ops::answer::{ClipAnswer, ClipFormat, clip_json};
use crate::ops::problem::Problem;

/// Media type of BVH text answers.
pub const BVH_TEXT: &str = "text/plain; charset=utf-8";

/// The `format` query parameter of clip-producing endpoints.
#[derive(Debug, Clone, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FormatParam {
    /// `bvh` answers with the BVH text alone; `json` (the default, unless
    /// `Accept` prefers `text/plain`) with the JSON document.
    pub format: Option<ClipFormat>,
}

/// Extractor for the answer format: `?format=` wins, then `Accept`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputFormat(pub ClipFormat);

impl<S: Send + Sync> FromRequestParts<S> for OutputFormat {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        let Query(param) = Query::<FormatParam>::try_from_uri(&parts.uri).map_err(|_| {
            Problem::bad_request("`format` must be `json` or `bvh`").with_type("query")
        })?;
        let format = param
            .format
            .unwrap_or_else(|| preferred_by_accept(&parts.headers));
        Ok(OutputFormat(format))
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

/// Renders a clip and its report in the asked format. Writing a long clip is
/// CPU work: call this inside a [`blocking`] closure, or use
/// [`clip_response`].
pub fn render_clip<R: Serialize>(
    format: OutputFormat,
    clip: &Bvh,
    report: &R,
) -> Result<Response, Problem> {
    render_clip_with_plot(format, clip, report, None)
}

impl<R: Serialize> ClipAnswer<R> {
    /// The answer in the asked format (CPU work: call it in a blocking
    /// closure).
    pub fn render(self, format: OutputFormat) -> Result<Response, Problem> {
        render_clip_with_plot(format, &self.clip, &self.report, self.plot)
    }
}

/// [`render_clip`] with an optional SVG chart in the JSON answer's `plot`
/// field (the handler has refused `plot` with the BVH format already).
pub fn render_clip_with_plot<R: Serialize>(
    format: OutputFormat,
    clip: &Bvh,
    report: &R,
    plot: Option<String>,
) -> Result<Response, Problem> {
    let text = bvh::write(clip);
    match format.0 {
        ClipFormat::Bvh => Ok(bvh_text(text)),
        ClipFormat::Json => Ok(json_bytes(clip_json(text, report, plot)?)),
    }
}

/// [`render_clip`] on the blocking pool.
pub async fn clip_response<R>(
    format: OutputFormat,
    clip: Bvh,
    report: R,
) -> Result<Response, Problem>
where
    R: Serialize + Send + 'static,
{
    blocking(move || render_clip(format, &clip, &report)).await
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
