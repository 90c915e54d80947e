//! Admission to `/v1/*`: the optional bearer token and the concurrency limit
//! with load shedding. Health, docs and the OpenAPI document stay outside
//! both, so probes answer under load and without a token.

use std::sync::Arc;

use std::time::Duration;

use axum::body::HttpBody;
use axum::extract::{Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tokio::sync::Semaphore;

use crate::ops::problem::Problem;

/// Seconds a shed client is told to wait.
pub use crate::ops::problem::RETRY_AFTER_SECS;

/// Refuses requests beyond `permits` in flight with 503 and `Retry-After`
/// instead of queueing them.
#[derive(Debug, Clone)]
pub struct ConcurrencyGuard {
    permits: Arc<Semaphore>,
}

impl ConcurrencyGuard {
    pub fn new(permits: usize) -> Self {
        ConcurrencyGuard {
            permits: Arc::new(Semaphore::new(permits)),
        }
    }
}

pub async fn limit_concurrency(
    State(guard): State<ConcurrencyGuard>,
    req: Request,
    next: Next,
) -> Response {
    // The permit lives until the response is produced; the body of a
    // buffered answer is already complete by then.
    match guard.permits.clone().try_acquire_owned() {
        Ok(_permit) => next.run(req).await,
        Err(_) => {
            drain(req).await;
            Problem::unavailable(
                "too many requests in flight; retry shortly",
                RETRY_AFTER_SECS,
            )
            .with_type("overloaded")
            .into_response()
        }
    }
}

/// Most body bytes a refused request is read for before its answer.
pub const DRAIN_BYTES: u64 = 512 * 1024 * 1024;
/// Longest a refused request is read for before its answer.
pub const DRAIN_TIME: Duration = Duration::from_secs(30);
/// Longest pause in a refused request's body before it is answered
/// anyway (a client that declared a body but waits before sending it).
pub const DRAIN_IDLE: Duration = Duration::from_secs(1);

/// Reads and discards the body of a request about to be refused (a 413 or
/// a 503), at most [`DRAIN_BYTES`] for at most [`DRAIN_TIME`] (and no
/// longer than [`DRAIN_IDLE`] without a byte), keeping
/// none of it in memory. Closing a socket with unread data makes the kernel
/// reset the connection, and a client still sending (Python's urllib,
/// `requests`) then sees a connection error instead of the answer. A client
/// that sent `Expect: 100-continue` is waiting to be told to send: it is
/// answered at once and its body never comes.
pub async fn drain(req: Request) {
    let expects_continue = req
        .headers()
        .get(header::EXPECT)
        .is_some_and(|v| v.as_bytes().eq_ignore_ascii_case(b"100-continue"));
    if expects_continue {
        return;
    }
    let mut body = req.into_body();
    let read = async {
        let mut seen: u64 = 0;
        while seen <= DRAIN_BYTES {
            let frame = std::future::poll_fn(|cx| std::pin::Pin::new(&mut body).poll_frame(cx));
            match tokio::time::timeout(DRAIN_IDLE, frame).await {
                Ok(Some(Ok(frame))) => {
                    seen += frame.data_ref().map_or(0, |d| d.len() as u64);
                }
                Ok(Some(Err(_)) | None) | Err(_) => break,
            }
        }
    };
    let _ = tokio::time::timeout(DRAIN_TIME, read).await;
}

/// The configured API token.
#[derive(Clone)]
pub struct BearerToken(pub Arc<str>);

impl std::fmt::Debug for BearerToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BearerToken(..)")
    }
}

pub async fn require_token(State(token): State<BearerToken>, req: Request, next: Next) -> Response {
    let presented = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| {
            let (scheme, rest) = v.split_once(' ')?;
            scheme.eq_ignore_ascii_case("bearer").then(|| rest.trim())
        });
    match presented {
        Some(p) if constant_time_eq(p.as_bytes(), token.0.as_bytes()) => next.run(req).await,
        other => {
            let detail = if other.is_some() {
                "the bearer token is wrong"
            } else {
                "this endpoint needs `Authorization: Bearer <token>`"
            };
            let mut response = Problem::unauthorized(detail).into_response();
            response
                .headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
            response
        }
    }
}

/// Compares without an early exit, so the time taken does not reveal how
/// much of a guess was right (only whether the lengths differ).
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::constant_time_eq;

    #[test]
    fn token_comparison_needs_every_byte_equal() {
        assert!(constant_time_eq(b"secret", b"secret"));
        assert!(!constant_time_eq(b"secret", b"secreT"));
        assert!(!constant_time_eq(b"secret", b"secret2"));
        assert!(!constant_time_eq(b"", b"x"));
    }
}
