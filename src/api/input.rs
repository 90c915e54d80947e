//! Request bodies: the one-clip extractor [`ClipInput`], the JSON extractor
//! [`JsonBody`] for multi-clip requests, and [`blocking`] for CPU work.
//!
//! A one-clip endpoint takes either
//! - JSON `{"bvh": "<BVH text>", ...options}` (`application/json`), or
//! - the raw BVH as the body (`text/plain`, `application/octet-stream`, no
//!   content type, or `application/x-www-form-urlencoded`, which is what
//!   `curl --data-binary @walk.bvh` sends), with the options in the query.
//!
//! Anything else is 415. The BVH is parsed with the configured limits on
//! the blocking pool; its errors carry line and column within the BVH text.
//!
//! A handler using it:
//!
//! ```ignore
//! async fn extract(format: OutputFormat, ClipInput { bvh, options }: ClipInput<CycleOptions>)
//!     -> Result<Response, ApiError>
//! {
//!     blocking(move || {
//!         let (clip, report) = domain::cycle::extract(&bvh, &options.into())?;
//!         render_clip(format, &clip, &report)
//!     })
//!     .await
//! }
//! ```

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, Query, Request};
use axum::http::{HeaderMap, StatusCode, header};
use serde::de::DeserializeOwned;

use super::AppState;
use super::error::ApiError;
use crate::domain::bvh::{self, Bvh, BvhLimits};

/// Media types accepted as a raw BVH body (besides a missing content type).
pub const RAW_BVH_TYPES: [&str; 3] = [
    "text/plain",
    "application/octet-stream",
    "application/x-www-form-urlencoded",
];

/// One parsed clip plus the endpoint's options `O` (from the JSON body next
/// to `bvh`, or from the query string for a raw body).
///
/// `O` must tolerate fields it does not know (serde's default): the query
/// string also holds `format`. Use `#[serde(default)]` for optional options.
#[derive(Debug, Clone)]
pub struct ClipInput<O> {
    pub bvh: Bvh,
    pub options: O,
}

/// How a request body is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    Json,
    RawBvh,
}

impl BodyKind {
    /// Classifies the body by its `Content-Type`; 415 for anything the
    /// clip endpoints do not take.
    pub fn of(headers: &HeaderMap) -> Result<BodyKind, ApiError> {
        let Some(value) = headers.get(header::CONTENT_TYPE) else {
            return Ok(BodyKind::RawBvh);
        };
        let text = value.to_str().unwrap_or("");
        let essence = text
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        if essence == "application/json" || essence.ends_with("+json") {
            Ok(BodyKind::Json)
        } else if RAW_BVH_TYPES.contains(&essence.as_str()) {
            Ok(BodyKind::RawBvh)
        } else {
            Err(unsupported(text))
        }
    }
}

fn unsupported(found: &str) -> ApiError {
    ApiError::unsupported_media_type(format!(
        "content type `{}` is not accepted: send application/json with a `bvh` field, \
         or the BVH itself as text/plain or application/octet-stream",
        found.chars().take(100).collect::<String>()
    ))
}

impl<O> FromRequest<AppState> for ClipInput<O>
where
    O: DeserializeOwned + Send + 'static,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, Self::Rejection> {
        let kind = BodyKind::of(req.headers())?;
        let limits = state.limits.clone();
        match kind {
            BodyKind::RawBvh => {
                let Query(options) = Query::<O>::try_from_uri(req.uri())?;
                let bytes = body_bytes(req, state).await?;
                let bvh = blocking(move || bvh::parse_bytes(&bytes, &limits)).await?;
                Ok(ClipInput { bvh, options })
            }
            BodyKind::Json => {
                let bytes = body_bytes(req, state).await?;
                blocking(move || {
                    let (text, options) = decode_envelope::<O>(&bytes)?;
                    let bvh = bvh::parse(&text, &limits)?;
                    Ok::<_, ApiError>(ClipInput { bvh, options })
                })
                .await
            }
        }
    }
}

/// Splits `{"bvh": "...", ...options}` into the BVH text and the options.
fn decode_envelope<O: DeserializeOwned>(bytes: &[u8]) -> Result<(String, O), ApiError> {
    let mut map: serde_json::Map<String, serde_json::Value> = serde_json::from_slice(bytes)?;
    let text = match map.remove("bvh") {
        Some(serde_json::Value::String(text)) => text,
        Some(_) => {
            return Err(
                ApiError::unprocessable("`bvh` must be a string holding the BVH text")
                    .with_type("json/data"),
            );
        }
        None => return Err(ApiError::unprocessable("missing field `bvh`").with_type("json/data")),
    };
    let options = serde_json::from_value(serde_json::Value::Object(map)).map_err(|e| {
        ApiError::unprocessable(format!("invalid options: {e}")).with_type("json/data")
    })?;
    Ok((text, options))
}

/// A JSON body of type `T`, decoded on the blocking pool (bodies can be tens
/// of megabytes). Wrong content type is 415, bad syntax 400 and a document of
/// the wrong shape 422, all as problem documents.
#[derive(Debug, Clone)]
pub struct JsonBody<T>(pub T);

impl<T> FromRequest<AppState> for JsonBody<T>
where
    T: DeserializeOwned + Send + 'static,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, Self::Rejection> {
        let is_json = req.headers().contains_key(header::CONTENT_TYPE)
            && matches!(BodyKind::of(req.headers()), Ok(BodyKind::Json));
        if !is_json {
            return Err(ApiError::unsupported_media_type(
                "this endpoint takes application/json",
            ));
        }
        let bytes = body_bytes(req, state).await?;
        let value = blocking(move || serde_json::from_slice::<T>(&bytes)).await?;
        Ok(JsonBody(value))
    }
}

/// Buffers the body, within the configured body limit (413 above).
pub async fn body_bytes(req: Request, state: &AppState) -> Result<Bytes, ApiError> {
    Bytes::from_request(req, state)
        .await
        .map_err(|r| body_rejection(r, state.config.body_limit))
}

fn body_rejection(rejection: BytesRejection, limit: usize) -> ApiError {
    if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::too_large(format!(
            "the request body is larger than the limit of {limit} bytes"
        ))
        .with_type("body-too-large")
    } else {
        ApiError::bad_request(rejection.body_text()).with_type("body")
    }
}

/// Parses one BVH text with the service's limits. For use inside a
/// [`blocking`] closure; name the field with [`ApiError::in_field`] when a
/// request holds several clips.
pub fn parse_clip(text: &str, limits: &BvhLimits) -> Result<Bvh, ApiError> {
    bvh::parse(text, limits).map_err(ApiError::from)
}

/// Runs CPU-bound work on tokio's blocking pool. A panic inside becomes a
/// logged 500, never a dropped connection.
pub async fn blocking<T, E, F>(work: F) -> Result<T, ApiError>
where
    F: FnOnce() -> Result<T, E> + Send + 'static,
    T: Send + 'static,
    E: Into<ApiError> + Send + 'static,
{
    match tokio::task::spawn_blocking(work).await {
        Ok(result) => result.map_err(Into::into),
        Err(join) => Err(ApiError::internal(format_args!(
            "blocking task failed: {join}"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use axum::Router;
    use axum::body::Body;
    use axum::routing::post;
    use http_body_util::BodyExt;
    use serde::Deserialize;
    use tower::ServiceExt;

    const CLIP: &str = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n1\n2\n";

    #[derive(Debug, Default, Deserialize)]
    #[serde(default)]
    struct Opts {
        epsilon: Option<f64>,
        cycles: u32,
    }

    async fn echo(ClipInput { bvh, options }: ClipInput<Opts>) -> String {
        format!("{} {:?} {}", bvh.frames, options.epsilon, options.cycles)
    }

    #[derive(Debug, Deserialize)]
    struct Pair {
        first: String,
        second: String,
    }

    async fn pair(JsonBody(p): JsonBody<Pair>) -> String {
        format!("{}+{}", p.first.len(), p.second.len())
    }

    fn app() -> Router {
        Router::new()
            .route("/clip", post(echo))
            .route("/pair", post(pair))
            .with_state(AppState::new(Config::default()))
    }

    async fn call(uri: &str, content_type: &str, body: String) -> (u16, String) {
        let request = axum::http::Request::post(uri)
            .header(header::CONTENT_TYPE, content_type)
            .body(Body::from(body))
            .unwrap();
        let response = app().oneshot(request).await.unwrap();
        let status = response.status().as_u16();
        let bytes = response.into_body().collect().await.unwrap().to_bytes();
        (status, String::from_utf8(bytes.to_vec()).unwrap())
    }

    #[tokio::test]
    async fn options_come_from_the_json_body_beside_bvh() {
        let body = serde_json::json!({ "bvh": CLIP, "epsilon": 0.25, "cycles": 3 }).to_string();
        assert_eq!(
            call("/clip", "application/json", body).await,
            (200, "2 Some(0.25) 3".into())
        );
    }

    #[tokio::test]
    async fn options_come_from_the_query_for_a_raw_body() {
        let got = call(
            "/clip?epsilon=0.5&cycles=2&format=bvh",
            "text/plain",
            CLIP.into(),
        )
        .await;
        assert_eq!(got, (200, "2 Some(0.5) 2".into()));
        let defaults = call("/clip", "application/octet-stream", CLIP.into()).await;
        assert_eq!(defaults, (200, "2 None 0".into()));
    }

    #[tokio::test]
    async fn bad_options_are_400_in_the_query_and_422_in_json() {
        let (status, body) = call("/clip?cycles=many", "text/plain", CLIP.into()).await;
        assert_eq!(status, 400, "{body}");
        let json = serde_json::json!({ "bvh": CLIP, "cycles": "many" }).to_string();
        let (status, body) = call("/clip", "application/json", json).await;
        assert_eq!(status, 422, "{body}");
        assert!(body.contains("invalid options"), "{body}");
    }

    #[tokio::test]
    async fn json_body_decodes_and_refuses_other_content_types() {
        let json = serde_json::json!({ "first": "abc", "second": "de" }).to_string();
        assert_eq!(
            call("/pair", "application/json", json.clone()).await,
            (200, "3+2".into())
        );
        assert_eq!(call("/pair", "text/plain", json).await.0, 415);
        let (status, body) = call("/pair", "application/json", "{\"first\": 1}".into()).await;
        assert_eq!(status, 422, "{body}");
        assert_eq!(call("/pair", "application/json", "{".into()).await.0, 400);
    }
}
