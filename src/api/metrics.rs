//! `GET /metrics`: Prometheus text exposition of request counts, latency
//! histograms and in-flight requests per route, the model cache's
//! size, hits, misses and evictions, the memory budget's reserved and
//! available bytes, waits and refusals, and (with `--model-store`) the
//! shared store's hits, misses and errors.
//!
//! Each [`crate::api::router`] owns one [`HttpMetrics`] (a recorder of the
//! `metrics` crate used directly, never installed as the process-global
//! recorder), so routers built side by side in one test process count
//! only their own requests.
//!
//! Routes are labelled by their template (`/v1/models/{id}`), never by the
//! raw path, so ids cannot grow the label set; requests no route matched
//! share the label [`UNMATCHED`]. Methods outside the standard set share
//! `OTHER`. Like `/docs`, the endpoint is for operators rather than API
//! clients: it stays out of the OpenAPI document and outside the token.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use ::metrics::{Gauge, Key, Label, Level, Metadata, Recorder};
use axum::Router;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusRecorder};

use super::AppState;

/// Route label of requests that matched no route (the 404 fallback).
pub const UNMATCHED: &str = "unmatched";

/// Content type of the Prometheus text exposition format.
pub const CONTENT_TYPE: &str = "text/plain; version=0.0.4; charset=utf-8";

const REQUESTS: &str = "http_requests_total";
const DURATION: &str = "http_request_duration_seconds";
const IN_FLIGHT: &str = "http_requests_in_flight";

/// Latency bucket bounds, seconds: a tiny GET (well under a millisecond)
/// up to the longest request timeout worth distinguishing.
const BUCKETS: [f64; 16] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
    60.0,
];

/// Histogram samples wait in the recorder until drained; draining every so
/// many requests bounds that memory when nobody scrapes `/metrics`.
const UPKEEP_EVERY: u64 = 4096;

const METADATA: Metadata<'static> = Metadata::new(module_path!(), Level::INFO, None);

/// One router's metric registry. Cheap to share behind an `Arc`.
pub struct HttpMetrics {
    recorder: PrometheusRecorder,
    in_flight: Gauge,
    requests: AtomicU64,
}

impl std::fmt::Debug for HttpMetrics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HttpMetrics")
            .field("requests", &self.requests)
            .finish_non_exhaustive()
    }
}

impl Default for HttpMetrics {
    fn default() -> Self {
        Self::new()
    }
}

impl HttpMetrics {
    /// An empty registry with the latency buckets above.
    pub fn new() -> Self {
        let recorder = PrometheusBuilder::new()
            .set_buckets_for_metric(Matcher::Full(DURATION.into()), &BUCKETS)
            // The bucket list is a non-empty constant, the only error case.
            .unwrap_or_else(|_| PrometheusBuilder::new())
            .build_recorder();
        describe(&recorder);
        let in_flight = recorder.register_gauge(&Key::from_name(IN_FLIGHT), &METADATA);
        HttpMetrics {
            recorder,
            in_flight,
            requests: AtomicU64::new(0),
        }
    }

    /// Counts one finished request.
    fn observe(&self, method: &'static str, route: String, status: u16, seconds: f64) {
        let labels = vec![
            Label::new("method", method),
            Label::new("route", route),
            Label::new("status", status.to_string()),
        ];
        self.recorder
            .register_counter(&Key::from_parts(REQUESTS, labels.clone()), &METADATA)
            .increment(1);
        self.recorder
            .register_histogram(&Key::from_parts(DURATION, labels), &METADATA)
            .record(seconds);
        if self.requests.fetch_add(1, Ordering::Relaxed) % UPKEEP_EVERY == UPKEEP_EVERY - 1 {
            self.recorder.handle().run_upkeep();
        }
    }

    /// The exposition text, with the cache figures read now.
    pub fn render(&self, cache: &crate::cache::ModelCache) -> String {
        let (models, bytes) = cache.usage();
        let stats = cache.stats();
        let gauge = |name: &'static str, v: usize| self.gauge(name, v as f64);
        gauge("motionsmith_cache_models", models);
        gauge("motionsmith_cache_bytes", bytes);
        gauge("motionsmith_cache_max_models", cache.max_models());
        gauge("motionsmith_cache_max_bytes", cache.max_bytes());
        let counter = |name: &'static str, v: u64| self.counter(name, v);
        counter("motionsmith_cache_hits_total", stats.hits);
        counter("motionsmith_cache_misses_total", stats.misses);
        counter("motionsmith_cache_evictions_total", stats.evictions);
        self.recorder.handle().render()
    }
}

impl HttpMetrics {
    /// Sets the memory budget's figures, read now, for the next render.
    pub fn record_memory(&self, memory: &super::budget::MemoryBudget) {
        let gauge = |name: &'static str, v: u64| self.gauge(name, v as f64);
        gauge("motionsmith_memory_budget_bytes", memory.total());
        gauge("motionsmith_memory_reserved_bytes", memory.reserved());
        gauge("motionsmith_memory_available_bytes", memory.available());
        let stats = memory.stats();
        self.counter("motionsmith_memory_waits_total", stats.waits);
        self.counter("motionsmith_memory_overloaded_total", stats.overloaded);
        self.counter("motionsmith_memory_too_large_total", stats.too_large);
    }

    /// Sets gauge `name` to `v`.
    fn gauge(&self, name: &'static str, v: f64) {
        self.recorder
            .register_gauge(&Key::from_name(name), &METADATA)
            .set(v);
    }

    /// Sets counter `name` to the count `v` kept elsewhere.
    fn counter(&self, name: &'static str, v: u64) {
        self.recorder
            .register_counter(&Key::from_name(name), &METADATA)
            .absolute(v);
    }

    /// Sets the shared model store's counters (only a service with
    /// `--model-store` has them).
    pub fn record_store(&self, stats: crate::store::StoreStats) {
        self.counter("motionsmith_model_store_hits_total", stats.hits);
        self.counter("motionsmith_model_store_misses_total", stats.misses);
        self.counter("motionsmith_model_store_errors_total", stats.errors);
    }
}

fn describe_memory(d: impl Fn(&'static str, Option<::metrics::Unit>, &'static str)) {
    use ::metrics::Unit;
    d(
        "motionsmith_memory_budget_bytes",
        Some(Unit::Bytes),
        "Memory budget of requests in flight and the model cache (0: none).",
    );
    d(
        "motionsmith_memory_reserved_bytes",
        Some(Unit::Bytes),
        "Memory reserved by requests in flight.",
    );
    d(
        "motionsmith_memory_available_bytes",
        Some(Unit::Bytes),
        "Memory budget neither reserved nor held by the model cache.",
    );
    d(
        "motionsmith_memory_waits_total",
        None,
        "Requests that waited for room in the memory budget.",
    );
    d(
        "motionsmith_memory_overloaded_total",
        None,
        "Requests answered 503 after waiting for the memory budget.",
    );
    d(
        "motionsmith_memory_too_large_total",
        None,
        "Requests answered 413: estimated larger than the whole memory budget.",
    );
}

fn describe(r: &PrometheusRecorder) {
    use ::metrics::Unit;
    let d = |name: &'static str, unit: Option<Unit>, text: &'static str| {
        // Every kind shares one description table; the kind is not printed.
        r.describe_counter(name.into(), unit, text.into());
    };
    d(
        REQUESTS,
        None,
        "Finished HTTP requests by method, route template and status.",
    );
    d(
        DURATION,
        Some(Unit::Seconds),
        "Time from request to response head, seconds.",
    );
    d(IN_FLIGHT, None, "HTTP requests being handled now.");
    d("motionsmith_cache_models", None, "Models in the cache.");
    d(
        "motionsmith_cache_bytes",
        Some(Unit::Bytes),
        "Estimated bytes of cached models.",
    );
    d(
        "motionsmith_cache_max_models",
        None,
        "Model count budget of the cache.",
    );
    d(
        "motionsmith_cache_max_bytes",
        Some(Unit::Bytes),
        "Byte budget of the cache.",
    );
    d(
        "motionsmith_cache_hits_total",
        None,
        "Model lookups that found the model.",
    );
    d(
        "motionsmith_cache_misses_total",
        None,
        "Model lookups that did not.",
    );
    d(
        "motionsmith_cache_evictions_total",
        None,
        "Models evicted to make room.",
    );
    describe_memory(d);
    d(
        "motionsmith_model_store_hits_total",
        None,
        "Model store lookups that found the model.",
    );
    d(
        "motionsmith_model_store_misses_total",
        None,
        "Model store lookups that did not.",
    );
    d(
        "motionsmith_model_store_errors_total",
        None,
        "Model store calls that failed or timed out (served without the store).",
    );
}

fn method_label(m: &Method) -> &'static str {
    match *m {
        Method::GET => "GET",
        Method::POST => "POST",
        Method::PUT => "PUT",
        Method::DELETE => "DELETE",
        Method::PATCH => "PATCH",
        Method::HEAD => "HEAD",
        Method::OPTIONS => "OPTIONS",
        _ => "OTHER",
    }
}

/// Lowers the in-flight gauge however the request ends, including when a
/// timeout or a disconnecting client drops the handler's future.
struct InFlight<'a>(&'a Gauge);

impl Drop for InFlight<'_> {
    fn drop(&mut self) {
        self.0.decrement(1.0);
    }
}

/// Middleware: counts and times every request under its route template.
/// Layer it with `Router::layer` so the matched path is known.
pub async fn track(State(metrics): State<Arc<HttpMetrics>>, req: Request, next: Next) -> Response {
    let method = method_label(req.method());
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| UNMATCHED.to_string(), |p| p.as_str().to_string());
    metrics.in_flight.increment(1.0);
    let _guard = InFlight(&metrics.in_flight);
    let started = Instant::now();
    let response = next.run(req).await;
    let seconds = started.elapsed().as_secs_f64();
    metrics.observe(method, route, response.status().as_u16(), seconds);
    response
}

/// The `/metrics` route, reading this router's registry and the cache.
pub fn router(metrics: Arc<HttpMetrics>) -> Router<AppState> {
    Router::new().route(
        "/metrics",
        get(move |State(state): State<AppState>| {
            let metrics = metrics.clone();
            async move {
                metrics.record_memory(&state.memory);
                if let Some(store) = &state.store {
                    metrics.record_store(store.stats());
                }
                (
                    [(header::CONTENT_TYPE, CONTENT_TYPE)],
                    metrics.render(&state.models),
                )
                    .into_response()
            }
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_methods_share_one_label() {
        assert_eq!(method_label(&Method::DELETE), "DELETE");
        let odd = Method::from_bytes(b"BREW").expect("a valid token");
        assert_eq!(method_label(&odd), "OTHER");
    }

    #[test]
    fn two_registries_count_independently() {
        let a = HttpMetrics::new();
        let b = HttpMetrics::new();
        a.observe("GET", "/healthz".into(), 200, 0.002);
        let cache = crate::cache::ModelCache::new(1, 1);
        let line = "http_requests_total{method=\"GET\",route=\"/healthz\",status=\"200\"} 1";
        assert!(a.render(&cache).contains(line), "{}", a.render(&cache));
        assert!(!b.render(&cache).contains("route=\"/healthz\""));
        // The 2 ms sample lands in the 2.5 ms bucket and above, not below.
        let text = a.render(&cache);
        assert!(text.contains("le=\"0.0025\"} 1"), "{text}");
        assert!(text.contains("le=\"0.001\"} 0"), "{text}");
    }
}
