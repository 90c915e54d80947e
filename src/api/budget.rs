//! The memory budget of `/v1/*`: before its body is read, each request
//! reserves the memory its operation is estimated to need at its peak
//! ([`estimate`]: its body length times the operation's measured factor);
//! the reservations in flight plus what the model cache holds stay within
//! the budget (`--memory-budget`).
//!
//! A request that does not fit waits (at most `--memory-wait-secs`) for
//! other requests to finish, then gets 503 `/problems/overloaded` with
//! `Retry-After`; one whose estimate exceeds the whole budget gets 413
//! `/problems/memory-budget` at once. Both read and discard the body first
//! ([`super::guard::drain`]) so the client sees the answer.
//!
//! A [`Reservation`] is returned when dropped: when the answer's body has
//! been sent (or dropped: a disconnected client, an error, a panic). Once
//! the handler has produced the answer, the reservation shrinks to the
//! answer's size, which is all that stays allocated while it is sent.
//!
//! ```
//! use motionsmith::api::budget::{BASE_BYTES, estimate};
//! // A 30 MB clip to loop: about 10 bytes of memory per body byte at the peak.
//! let bytes = estimate("/v1/loop", 30_000_000);
//! assert_eq!(bytes, BASE_BYTES + 315_000_000);
//! assert_eq!(estimate("/v1/models", 0), BASE_BYTES);
//! ```

use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::task::{Context, Poll};
use std::time::Duration;

use axum::body::{Body, Bytes, HttpBody};
use axum::extract::{Request, State};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tokio::sync::Notify;

use super::guard::{self, RETRY_AFTER_SECS};
use super::layers::BodyLimit;
use crate::cache::ModelCache;
use crate::ops::problem::Problem;

/// Peak memory growth of each operation per request-body byte, measured
/// with `scripts/memory-factors.py` (peak RSS growth of a fresh release
/// server over one request, on the largest real walk and on the
/// 20,000-frame synthetic walk; BENCHMARKS.md "Memory budget" has the
/// table) and rounded up from the larger of the two. The body itself is
/// included (it is held while the operation runs). `loop` is measured
/// with `cycles=2`: its answer grows with `cycles`.
pub const FACTORS: [(&str, f64); 10] = [
    ("/v1/inspect", 2.0),
    ("/v1/evaluate", 2.0),
    ("/v1/extract-cycle", 3.5),
    ("/v1/loop", 10.5),
    ("/v1/connect", 6.0),
    ("/v1/blend", 5.0),
    ("/v1/analyze", 3.5),
    ("/v1/emphasize", 4.0),
    ("/v1/score", 4.0),
    ("/v1/models/import", 2.5),
];

/// Factor of a route missing from [`FACTORS`]: the largest measured.
pub const DEFAULT_FACTOR: f64 = 10.5;

/// What any request reserves besides its body's share, bytes: the growth
/// measured for the smallest requests (buffers, a blocking thread's stack).
pub const BASE_BYTES: u64 = 1 << 20;

/// The operation's factor ([`FACTORS`]) for a request path.
pub fn factor(path: &str) -> f64 {
    FACTORS
        .iter()
        .find(|(route, _)| *route == path)
        .map_or(DEFAULT_FACTOR, |(_, f)| *f)
}

/// Estimated peak memory of a request to `path` with a body of
/// `body_bytes` bytes, bytes: [`BASE_BYTES`] plus the body times the
/// route's [`factor`], rounded up.
pub fn estimate(path: &str, body_bytes: u64) -> u64 {
    let share = (body_bytes as f64 * factor(path)).ceil();
    // `as` saturates: an absurd Content-Length becomes u64::MAX, a 413.
    BASE_BYTES.saturating_add(share as u64)
}

/// The service's memory budget, shared by its requests (behind an `Arc`).
pub struct MemoryBudget {
    /// Bytes; 0 means no budget (every request is admitted).
    total: u64,
    /// Longest wait for room.
    wait: Duration,
    reserved: Mutex<u64>,
    /// Woken whenever a reservation shrinks or ends.
    freed: Notify,
    /// The model cache, whose bytes count against the budget.
    cache: Arc<ModelCache>,
    waits: AtomicU64,
    overloaded: AtomicU64,
    too_large: AtomicU64,
}

impl std::fmt::Debug for MemoryBudget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MemoryBudget")
            .field("total", &self.total)
            .field("reserved", &self.reserved())
            .finish_non_exhaustive()
    }
}

/// Why a request was not admitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// The estimate exceeds the whole budget (413).
    TooLarge { estimate: u64, total: u64 },
    /// No room within the wait (503).
    Full { estimate: u64 },
}

/// Counts of the budget's decisions since start (for `/metrics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BudgetStats {
    /// Requests that did not fit at once and waited.
    pub waits: u64,
    /// Requests answered 503 after the wait.
    pub overloaded: u64,
    /// Requests answered 413: larger than the whole budget.
    pub too_large: u64,
}

impl MemoryBudget {
    /// A budget of `total` bytes (0: none) shared with what `cache` holds;
    /// a request waits at most `wait` for room.
    pub fn new(total: u64, wait: Duration, cache: Arc<ModelCache>) -> Self {
        MemoryBudget {
            total,
            wait,
            reserved: Mutex::new(0),
            freed: Notify::new(),
            cache,
            waits: AtomicU64::new(0),
            overloaded: AtomicU64::new(0),
            too_large: AtomicU64::new(0),
        }
    }

    fn lock(&self) -> MutexGuard<'_, u64> {
        // A plain counter: a panic elsewhere cannot leave it half-written.
        self.reserved.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The budget, bytes (0: none).
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Bytes reserved by requests in flight.
    pub fn reserved(&self) -> u64 {
        *self.lock()
    }

    /// Bytes the model cache holds (its own estimate).
    pub fn cached(&self) -> u64 {
        self.cache.usage().1 as u64
    }

    /// Bytes of the budget neither reserved nor held by the cache.
    pub fn available(&self) -> u64 {
        self.total
            .saturating_sub(self.reserved())
            .saturating_sub(self.cached())
    }

    /// Waits, 503s and 413s so far.
    pub fn stats(&self) -> BudgetStats {
        BudgetStats {
            waits: self.waits.load(Ordering::Relaxed),
            overloaded: self.overloaded.load(Ordering::Relaxed),
            too_large: self.too_large.load(Ordering::Relaxed),
        }
    }

    /// Reserves `bytes` if they fit now.
    pub fn try_reserve(self: &Arc<Self>, bytes: u64) -> Option<Reservation> {
        let cached = self.cached();
        let mut reserved = self.lock();
        let fits = self.total == 0
            || reserved
                .saturating_add(cached)
                .saturating_add(bytes)
                .le(&self.total);
        if !fits {
            return None;
        }
        *reserved += bytes;
        Some(Reservation {
            budget: self.clone(),
            bytes,
        })
    }

    /// Reserves `bytes`, waiting for room at most the configured wait.
    pub async fn reserve(self: &Arc<Self>, bytes: u64) -> Result<Reservation, Refusal> {
        if self.total != 0 && bytes > self.total {
            self.too_large.fetch_add(1, Ordering::Relaxed);
            return Err(Refusal::TooLarge {
                estimate: bytes,
                total: self.total,
            });
        }
        if let Some(r) = self.try_reserve(bytes) {
            return Ok(r);
        }
        self.waits.fetch_add(1, Ordering::Relaxed);
        let deadline = tokio::time::Instant::now() + self.wait;
        loop {
            // Registered before the check, so a release between the check
            // and the wait still wakes this request.
            let freed = self.freed.notified();
            let mut freed = std::pin::pin!(freed);
            freed.as_mut().enable();
            if let Some(r) = self.try_reserve(bytes) {
                return Ok(r);
            }
            if tokio::time::timeout_at(deadline, freed).await.is_err() {
                self.overloaded.fetch_add(1, Ordering::Relaxed);
                return Err(Refusal::Full { estimate: bytes });
            }
        }
    }
}

/// Bytes held in a [`MemoryBudget`] until dropped.
#[derive(Debug)]
pub struct Reservation {
    budget: Arc<MemoryBudget>,
    bytes: u64,
}

impl Reservation {
    /// Bytes held.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Gives back all but `bytes` (no change when it holds less).
    pub fn shrink_to(&mut self, bytes: u64) {
        if bytes >= self.bytes {
            return;
        }
        *self.budget.lock() -= self.bytes - bytes;
        self.bytes = bytes;
        self.budget.freed.notify_waiters();
    }
}

impl Drop for Reservation {
    fn drop(&mut self) {
        self.shrink_to(0);
    }
}

/// An answer body that holds its request's reservation until it is
/// dropped (sent, or abandoned by a disconnected client).
struct ReservedBody {
    inner: Body,
    _reservation: Reservation,
}

impl HttpBody for ReservedBody {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Bytes>, axum::Error>>> {
        Pin::new(&mut self.get_mut().inner).poll_frame(cx)
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner.size_hint()
    }
}

/// The body length a request reserves for, and whether it is declared:
/// its declared length; for a body of unknown length (chunked), the
/// route's body limit (the most the extractors read); 0 without a body.
fn body_length(req: &Request) -> (u64, bool) {
    let body = req.body();
    if let Some(exact) = body.size_hint().exact() {
        return (exact, true);
    }
    if body.is_end_stream() {
        return (0, true);
    }
    let limit = req
        .extensions()
        .get::<BodyLimit>()
        .map_or(u64::MAX, |l| l.0 as u64);
    (limit, false)
}

/// Middleware on `/v1/*`: reserves the request's [`estimate`] before the
/// handler reads the body, and refuses it when the budget cannot hold it.
pub async fn reserve_memory(
    State(budget): State<Arc<MemoryBudget>>,
    req: Request,
    next: Next,
) -> Response {
    let (length, declared) = body_length(&req);
    let mut needed = estimate(req.uri().path(), length);
    if !declared && budget.total != 0 {
        // A body of unknown length never makes the request a 413 by itself:
        // it waits for the room left beside the cache at most.
        needed = needed.min(budget.total.saturating_sub(budget.cached()));
    }
    match budget.reserve(needed).await {
        Ok(mut reservation) => {
            let response = next.run(req).await;
            if let Some(answer) = response.body().size_hint().exact() {
                reservation.shrink_to(answer.saturating_add(BASE_BYTES));
            }
            response.map(|inner| {
                Body::new(ReservedBody {
                    inner,
                    _reservation: reservation,
                })
            })
        }
        Err(refusal) => {
            let problem = refusal_problem(refusal);
            guard::drain(req).await;
            problem.into_response()
        }
    }
}

fn refusal_problem(refusal: Refusal) -> Problem {
    match refusal {
        Refusal::TooLarge { estimate, total } => Problem::too_large(format!(
            "this request is estimated to need {estimate} bytes of memory, more than the \
             whole memory budget of {total} bytes; send a smaller body"
        ))
        .with_type("memory-budget"),
        Refusal::Full { estimate } => Problem::unavailable(
            format!(
                "the memory budget has no room for the {estimate} bytes this request is \
                 estimated to need; retry shortly"
            ),
            RETRY_AFTER_SECS,
        )
        .with_type("overloaded"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn budget(total: u64, wait_ms: u64) -> Arc<MemoryBudget> {
        Arc::new(MemoryBudget::new(
            total,
            Duration::from_millis(wait_ms),
            Arc::new(ModelCache::new(4, 1 << 30)),
        ))
    }

    #[test]
    fn the_estimate_is_the_base_plus_the_body_times_the_routes_factor() {
        assert_eq!(estimate("/v1/inspect", 1000), BASE_BYTES + 2000);
        assert_eq!(estimate("/v1/extract-cycle", 3), BASE_BYTES + 11);
        assert_eq!(estimate("/v1/synth", 0), BASE_BYTES);
        assert_eq!(estimate("/v1/unknown", 10), BASE_BYTES + 105);
        assert_eq!(estimate("/v1/loop", u64::MAX), u64::MAX);
        for (route, f) in FACTORS {
            assert!((1.0..=DEFAULT_FACTOR).contains(&f), "{route}");
        }
    }

    #[test]
    fn a_dropped_reservation_gives_its_bytes_back() {
        let b = budget(1000, 0);
        let first = b.try_reserve(600).expect("fits");
        assert_eq!((b.reserved(), b.available()), (600, 400));
        assert!(b.try_reserve(401).is_none(), "over the budget");
        let second = b.try_reserve(400).expect("exactly fills it");
        assert_eq!(b.available(), 0);
        drop(first);
        assert_eq!((b.reserved(), b.available()), (400, 600));
        drop(second);
        assert_eq!(b.reserved(), 0);
    }

    #[test]
    fn a_shrunk_reservation_keeps_only_what_it_was_shrunk_to() {
        let b = budget(1000, 0);
        let mut r = b.try_reserve(900).expect("fits");
        r.shrink_to(100);
        assert_eq!((r.bytes(), b.reserved()), (100, 100));
        r.shrink_to(500);
        assert_eq!(b.reserved(), 100, "shrinking never grows");
        drop(r);
        assert_eq!(b.reserved(), 0);
    }

    #[test]
    fn a_budget_of_zero_admits_everything() {
        let b = budget(0, 0);
        let r = b.try_reserve(u64::MAX).expect("no budget");
        assert_eq!(r.bytes(), u64::MAX);
    }

    #[tokio::test]
    async fn a_request_over_the_whole_budget_is_too_large_at_once() {
        let b = budget(1000, 10_000);
        let refused = b.reserve(1001).await.expect_err("larger than the budget");
        assert_eq!(
            refused,
            Refusal::TooLarge {
                estimate: 1001,
                total: 1000
            }
        );
        assert_eq!(b.stats().too_large, 1);
        assert_eq!(b.stats().waits, 0);
    }

    #[tokio::test]
    async fn a_waiting_request_is_admitted_when_another_ends_and_refused_after_the_wait() {
        let b = budget(1000, 2_000);
        let held = b.try_reserve(800).expect("fits");
        let waiter = {
            let b = b.clone();
            tokio::spawn(async move { b.reserve(500).await.map(|r| r.bytes()) })
        };
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert!(!waiter.is_finished(), "it waits for room");
        drop(held);
        assert_eq!(waiter.await.expect("joins"), Ok(500));
        assert_eq!(b.reserved(), 0, "the waiter's reservation ended with it");

        let short = budget(1000, 50);
        let _held = short.try_reserve(800).expect("fits");
        let started = std::time::Instant::now();
        assert_eq!(
            short.reserve(500).await.map(|r| r.bytes()),
            Err(Refusal::Full { estimate: 500 })
        );
        assert!(started.elapsed() >= Duration::from_millis(50));
        assert_eq!(
            short.stats(),
            BudgetStats {
                waits: 1,
                overloaded: 1,
                too_large: 0
            }
        );
    }

    #[test]
    fn the_cache_counts_against_the_budget() {
        use crate::domain::gait::tests::synthetic_set;
        use crate::domain::gait::{FeatureParams, TrainingOptions, train};
        let cache = Arc::new(ModelCache::new(4, 1 << 30));
        let b = Arc::new(MemoryBudget::new(1 << 30, Duration::ZERO, cache.clone()));
        let clips = synthetic_set();
        let model = train(
            &clips[..8],
            &TrainingOptions::default(),
            &FeatureParams::default(),
            &crate::domain::interrupt::Never,
        )
        .expect("trains");
        cache.insert("m", Arc::new(model)).expect("cached");
        let held = cache.usage().1 as u64;
        assert!(held > 0);
        assert_eq!(b.available(), (1 << 30) - held);
        assert!(b.try_reserve((1 << 30) - held + 1).is_none());
        assert!(b.try_reserve((1 << 30) - held).is_some());
    }
}
