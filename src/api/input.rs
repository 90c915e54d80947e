//! Request bodies: the one-clip extractor [`ClipInput`], the JSON extractor
//! [`JsonBody`] for multi-clip requests, [`blocking`] for CPU work, and
//! [`Budget`] for heavy CPU work that must stop when it runs over its time
//! budget or when nobody waits for its answer any more.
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
//! async fn extract(format: OutputFormat, ClipInput { bvh, options, .. }: ClipInput<CycleParams>)
//!     -> Result<Response, Problem>
//! {
//!     blocking(move || options.extract(&bvh, false, &Never)?.render(&format.from_query()))
//!     .await
//! }
//! ```

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, FromRequestParts, Query, Request};
use axum::http::request::Parts;
use axum::http::{HeaderMap, StatusCode, header};
use serde::Deserialize;
use serde::de::DeserializeOwned;

use super::AppState;
use super::guard::RETRY_AFTER_SECS;
use super::layers::{BodyLimit, body_too_large};
use crate::domain::bvh::{self, Bvh};
use crate::domain::interrupt::Interrupt;
use crate::ops::answer::OutputOptions;
use crate::ops::problem::Problem;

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
    /// The output options among a JSON body's fields (`format`,
    /// `bvh_form`, `unit_scale`); for a raw body they are in the query,
    /// which [`super::output::OutputFormat`] reads, and this is empty.
    pub output: OutputOptions,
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
    pub fn of(headers: &HeaderMap) -> Result<BodyKind, Problem> {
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

fn unsupported(found: &str) -> Problem {
    Problem::unsupported_media_type(format!(
        "content type `{}` is not accepted: send application/json with a `bvh` field, \
         or the BVH itself as text/plain or application/octet-stream",
        found.chars().take(100).collect::<String>()
    ))
}

impl<O> FromRequest<AppState> for ClipInput<O>
where
    O: DeserializeOwned + Send + 'static,
{
    type Rejection = Problem;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, Self::Rejection> {
        let kind = BodyKind::of(req.headers())?;
        let limits = state.limits.clone();
        match kind {
            BodyKind::RawBvh => {
                let Query(options) = Query::<O>::try_from_uri(req.uri())?;
                let bytes = body_bytes(req, state).await?;
                let bvh = blocking(move || bvh::parse_bytes(&bytes, &limits)).await?;
                Ok(ClipInput {
                    bvh,
                    options,
                    output: OutputOptions::default(),
                })
            }
            BodyKind::Json => {
                let bytes = body_bytes(req, state).await?;
                blocking(move || {
                    let (text, options, output) = decode_envelope::<O>(&bytes)?;
                    let bvh = bvh::parse(&text, &limits)?;
                    Ok::<_, Problem>(ClipInput {
                        bvh,
                        options,
                        output,
                    })
                })
                .await
            }
        }
    }
}

/// Splits `{"bvh": "...", ...options}` into the BVH text, the options and
/// the output options.
fn decode_envelope<O: DeserializeOwned>(
    bytes: &[u8],
) -> Result<(String, O, OutputOptions), Problem> {
    let mut map: serde_json::Map<String, serde_json::Value> = serde_json::from_slice(bytes)?;
    let text = match map.remove("bvh") {
        Some(serde_json::Value::String(text)) => text,
        Some(_) => {
            return Err(
                Problem::unprocessable("`bvh` must be a string holding the BVH text")
                    .with_type("json/data"),
            );
        }
        None => return Err(Problem::unprocessable("missing field `bvh`").with_type("json/data")),
    };
    let invalid = |e: serde_json::Error| {
        Problem::unprocessable(format!("invalid options: {e}")).with_type("json/data")
    };
    let output =
        OutputOptions::deserialize(serde_json::Value::Object(map.clone())).map_err(invalid)?;
    let options = serde_json::from_value(serde_json::Value::Object(map)).map_err(invalid)?;
    Ok((text, options, output))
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
    type Rejection = Problem;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, Self::Rejection> {
        let is_json = req.headers().contains_key(header::CONTENT_TYPE)
            && matches!(BodyKind::of(req.headers()), Ok(BodyKind::Json));
        if !is_json {
            return Err(Problem::unsupported_media_type(
                "this endpoint takes application/json",
            ));
        }
        let bytes = body_bytes(req, state).await?;
        let value = blocking(move || serde_json::from_slice::<T>(&bytes)).await?;
        Ok(JsonBody(value))
    }
}

/// Buffers the body, within the route's body limit (413 above).
pub async fn body_bytes(req: Request, state: &AppState) -> Result<Bytes, Problem> {
    let limit = req
        .extensions()
        .get::<BodyLimit>()
        .map_or(state.config.body_limit, |l| l.0);
    Bytes::from_request(req, state)
        .await
        .map_err(|r| body_rejection(r, limit))
}

fn body_rejection(rejection: BytesRejection, limit: usize) -> Problem {
    if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
        body_too_large(limit)
    } else {
        Problem::bad_request(rejection.body_text()).with_type("body")
    }
}

/// Runs CPU-bound work on tokio's blocking pool. A panic inside becomes a
/// logged 500, never a dropped connection.
pub async fn blocking<T, E, F>(work: F) -> Result<T, Problem>
where
    F: FnOnce() -> Result<T, E> + Send + 'static,
    T: Send + 'static,
    E: Into<Problem> + Send + 'static,
{
    match tokio::task::spawn_blocking(work).await {
        Ok(result) => result.map_err(Into::into),
        Err(join) => Err(Problem::internal(format_args!(
            "blocking task failed: {join}"
        ))),
    }
}

/// The compute budget of one request (`--cpu-budget-secs`), taken as an
/// extractor by the handlers of heavy endpoints:
///
/// ```ignore
/// async fn extract(budget: Budget, ClipInput { bvh, options }: ClipInput<CycleParams>)
///     -> Result<Response, Problem>
/// {
///     budget.run(move |stop| cycle::extract_cycle(&bvh, &options, stop)).await
/// }
/// ```
#[derive(Debug, Clone)]
pub struct Budget {
    limit: Option<Duration>,
    counts: Arc<Computations>,
}

/// Heavy computations of one service: how many run now, and how many were
/// stopped by their interrupt (budget, disconnect, timeout).
#[derive(Debug, Default)]
pub struct Computations {
    running: AtomicUsize,
    stopped: AtomicU64,
}

impl Computations {
    /// Computations running on the blocking pool now.
    pub fn running(&self) -> usize {
        self.running.load(Ordering::SeqCst)
    }

    /// Computations that ended because their interrupt fired.
    pub fn stopped(&self) -> u64 {
        self.stopped.load(Ordering::SeqCst)
    }
}

/// Counts a computation as running while alive.
struct Running<'a>(&'a Computations);

impl<'a> Running<'a> {
    fn start(counts: &'a Computations) -> Self {
        counts.running.fetch_add(1, Ordering::SeqCst);
        Running(counts)
    }
}

impl Drop for Running<'_> {
    fn drop(&mut self) {
        self.0.running.fetch_sub(1, Ordering::SeqCst);
    }
}

impl Budget {
    /// A budget of `limit` (`None`: only a dropped request stops the work),
    /// counted in `counts`.
    pub fn new(limit: Option<Duration>, counts: Arc<Computations>) -> Self {
        Budget { limit, counts }
    }

    /// Runs `work` on the blocking pool with an [`Interrupt`] that fires
    /// once the work has run for the budget (counted from when it starts on
    /// its thread, so time queued for a thread is not charged) or once this
    /// future is dropped: axum drops a request's future when its client
    /// disconnects, and the timeout layer drops it when the request timeout
    /// passes, so no thread keeps computing an answer nobody will read.
    ///
    /// Work that stops on the budget is answered 503 with `Retry-After`
    /// (type `/problems/cpu-budget`), whatever error it returned.
    pub async fn run<T, E, F>(self, work: F) -> Result<T, Problem>
    where
        F: FnOnce(&dyn Interrupt) -> Result<T, E> + Send + 'static,
        T: Send + 'static,
        E: Into<Problem> + Send + 'static,
    {
        let cancelled = Arc::new(AtomicBool::new(false));
        let _cancel_on_drop = CancelOnDrop(cancelled.clone());
        let Budget { limit, counts } = self;
        let outcome = blocking(move || {
            let _running = Running::start(&counts);
            let stop = Deadline {
                until: limit.and_then(|l| Instant::now().checked_add(l)),
                cancelled,
                expired: AtomicBool::new(false),
                fired: AtomicBool::new(false),
            };
            let result = work(&stop).map_err(Into::into);
            if result.is_err() && stop.fired.load(Ordering::Relaxed) {
                counts.stopped.fetch_add(1, Ordering::SeqCst);
            }
            Ok::<_, Problem>((result, stop.expired.load(Ordering::Relaxed)))
        })
        .await?;
        match outcome {
            (Err(_), true) => Err(over_budget(limit.unwrap_or_default())),
            (result, _) => result,
        }
    }
}

impl FromRequestParts<AppState> for Budget {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(_: &mut Parts, state: &AppState) -> Result<Self, Self::Rejection> {
        Ok(Budget::new(
            state.config.cpu_budget(),
            state.computations.clone(),
        ))
    }
}

/// The answer to work stopped by its budget. 503 rather than 504: this
/// service is the origin, not a gateway waiting on one, and it chose to stop;
/// the same budget is a wall-clock time, so a retry on a less busy replica
/// can succeed (hence `Retry-After`, as for load shedding).
fn over_budget(limit: Duration) -> Problem {
    Problem::unavailable(
        format!(
            "the computation ran over its time budget of {} s and was stopped",
            limit.as_secs_f64()
        ),
        RETRY_AFTER_SECS,
    )
    .with_type("cpu-budget")
}

/// What [`Budget::run`] hands the work: stop once past `until` or once the
/// request's future is gone.
struct Deadline {
    until: Option<Instant>,
    cancelled: Arc<AtomicBool>,
    /// Set the first time the deadline is seen passed.
    expired: AtomicBool,
    /// Set the first time any answer is "stop".
    fired: AtomicBool,
}

impl Interrupt for Deadline {
    fn interrupted(&self) -> bool {
        let late = self.until.is_some_and(|u| Instant::now() >= u);
        if late {
            self.expired.store(true, Ordering::Relaxed);
        }
        let stop = late || self.cancelled.load(Ordering::Relaxed);
        if stop {
            self.fired.store(true, Ordering::Relaxed);
        }
        stop
    }
}

/// Sets the flag when dropped: with the request's future, on disconnect or
/// timeout (and harmlessly after the work is done).
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::domain::interrupt::Interrupted;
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

    async fn echo(ClipInput { bvh, options, .. }: ClipInput<Opts>) -> String {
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

    /// Work that spins until it is interrupted (at most 20 s, so a broken
    /// interrupt fails the test instead of hanging it), reporting whether it
    /// was stopped.
    fn spin(stop: &dyn Interrupt) -> Result<Duration, Interrupted> {
        let started = Instant::now();
        while started.elapsed() < Duration::from_secs(20) {
            crate::domain::interrupt::check(stop)?;
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(started.elapsed())
    }

    #[tokio::test]
    async fn work_over_its_budget_is_stopped_and_answered_503() {
        let err = Budget::new(Some(Duration::from_millis(50)), Default::default())
            .run(spin)
            .await
            .expect_err("the budget stops the work");
        let p = err.clone();
        assert_eq!(p.status, 503);
        assert_eq!(p.type_, "/problems/cpu-budget");
        assert!(p.detail.contains("0.05 s"), "{}", p.detail);
        let response = axum::response::IntoResponse::into_response(err);
        assert_eq!(response.headers()[header::RETRY_AFTER], "1");
    }

    #[tokio::test]
    async fn work_within_its_budget_keeps_its_answer_and_its_own_errors() {
        let ok = Budget::new(Some(Duration::from_secs(20)), Default::default())
            .run(|_| Ok::<_, Problem>(42))
            .await;
        assert_eq!(ok.expect("within budget"), 42);
        let own = Budget::new(None, Default::default())
            .run(|_| Err::<(), _>(Problem::unprocessable("not periodic")))
            .await
            .expect_err("the work's own error");
        assert_eq!(own.status, 422);
    }

    #[tokio::test]
    async fn dropping_the_request_future_stops_the_work_at_its_next_check() {
        let (started_tx, started_rx) = tokio::sync::oneshot::channel();
        let (ended_tx, ended_rx) = std::sync::mpsc::channel();
        // No budget: only the drop can stop it.
        let counts = Arc::new(Computations::default());
        let request = tokio::spawn(Budget::new(None, counts.clone()).run(move |stop| {
            let _ = started_tx.send(());
            let outcome = spin(stop);
            let _ = ended_tx.send(outcome);
            outcome
        }));
        started_rx.await.expect("the work starts");
        // What axum does when the client disconnects, or the timeout layer
        // when the request timeout passes: drop the handler's future.
        request.abort();
        let outcome =
            tokio::task::spawn_blocking(move || ended_rx.recv_timeout(Duration::from_secs(10)))
                .await
                .unwrap()
                .expect("the work ends soon after the drop");
        assert_eq!(outcome, Err(Interrupted));
        // The counts are updated once the closure has returned.
        let started = Instant::now();
        while counts.running() > 0 && started.elapsed() < Duration::from_secs(10) {
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        assert_eq!((counts.running(), counts.stopped()), (0, 1));
    }
}
