//! The shared model store with a real `redis-server` (started here on a free
//! loopback port, no persistence) and two server processes of the built
//! binary: a model trained on one replica is used by id on the other, after
//! restarting both, and with Redis stopped the replica still answers from
//! inline models and its own cache, never with a 5xx, counting the store's
//! errors on `/metrics`.
//!
//! Without `redis-server` on PATH the test says so and passes, unless
//! `MOTIONSMITH_REQUIRE_REDIS` is set (CI sets it).

#[allow(dead_code)]
mod common;

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use common::http::{self, Reply};
use common::server::Binary;
use common::walkers::{analyze_body, emphasize_female, gender_walkers};

/// A `redis-server` on a free loopback port in a temporary folder, killed
/// (and its folder removed) when dropped.
struct Redis {
    child: Child,
    port: u16,
    dir: std::path::PathBuf,
}

impl Redis {
    /// `None` when `redis-server` is not installed.
    fn start() -> Option<Redis> {
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let dir =
            std::env::temp_dir().join(format!("motionsmith-redis-{}-{port}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let child = Command::new("redis-server")
            .args(["--port", &port.to_string(), "--bind", "127.0.0.1"])
            .args(["--save", "", "--appendonly", "no"])
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let redis = Redis { child, port, dir };
        let deadline = Instant::now() + Duration::from_secs(10);
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(Instant::now() < deadline, "redis-server does not listen");
            std::thread::sleep(Duration::from_millis(20));
        }
        Some(redis)
    }

    fn url(&self) -> String {
        format!("redis://127.0.0.1:{}/0", self.port)
    }
}

impl Drop for Redis {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn replica(store: &str) -> Binary {
    Binary::start(&["--cpu-budget-secs", "120", "--model-store", store])
}

fn request(addr: SocketAddr, method: &str, path: &str, json: Option<&Value>) -> (u16, Vec<u8>) {
    let Reply { status, body, .. } = http::json_exchange(addr, method, path, json);
    (status, body)
}

/// A counter of `/metrics` (0 when absent).
fn counter(addr: SocketAddr, name: &str) -> u64 {
    let (status, text) = request(addr, "GET", "/metrics", None);
    assert_eq!(status, 200);
    String::from_utf8_lossy(&text)
        .lines()
        .find_map(|l| l.strip_prefix(name)?.trim().parse::<f64>().ok())
        .map_or(0, |v| v as u64)
}

#[test]
fn a_model_trained_on_one_replica_is_served_by_id_on_another_across_restarts_and_outages() {
    let Some(redis) = Redis::start() else {
        let required = std::env::var_os("MOTIONSMITH_REQUIRE_REDIS").is_some();
        eprintln!("skipped: redis-server is not on PATH (install the Debian package redis-server)");
        assert!(
            !required,
            "MOTIONSMITH_REQUIRE_REDIS is set but redis-server is missing"
        );
        return;
    };
    let url = redis.url();
    let set = gender_walkers(11);
    let emphasize = |model: (&str, Value)| emphasize_female(&set[10].0, model);

    // Trained on A, used by id on B, which has never seen it.
    let (a, b) = (replica(&url), replica(&url));
    let id = http::trained_model_id(a.addr, &analyze_body(&set[..10]));
    let by_id = emphasize(("model_id", Value::String(id.clone())));
    let (status, on_a) = request(a.addr, "POST", "/v1/emphasize", Some(&by_id));
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&on_a));
    let (status, on_b) = request(b.addr, "POST", "/v1/emphasize", Some(&by_id));
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&on_b));
    assert!(on_a == on_b, "the replicas answer differently");
    assert_eq!(counter(b.addr, "motionsmith_model_store_hits_total"), 1);
    // B cached what it fetched: a second use needs no store lookup.
    let (status, _) = request(b.addr, "POST", "/v1/emphasize", Some(&by_id));
    assert_eq!(status, 200);
    assert_eq!(counter(b.addr, "motionsmith_model_store_hits_total"), 1);

    // Both restarted: empty caches, the store still has the model.
    drop((a, b));
    let (a, b) = (replica(&url), replica(&url));
    let (status, again) = request(b.addr, "POST", "/v1/emphasize", Some(&by_id));
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&again));
    assert!(again == on_a, "the answer after restarts differs");
    let (status, summary) = request(a.addr, "GET", &format!("/v1/models/{id}"), None);
    assert_eq!(status, 200);
    let summary: Value = serde_json::from_slice(&summary).expect("json");
    assert_eq!(summary["model_id"], id.as_str());
    let (status, exported) = request(b.addr, "GET", &format!("/v1/models/{id}/export"), None);
    assert_eq!(status, 200);
    let model: Value = serde_json::from_slice(&exported).expect("an exported model");

    // DELETE removes it from A's cache and from the store: a fresh replica
    // no longer finds it; B keeps its cached copy.
    let (status, _) = request(a.addr, "DELETE", &format!("/v1/models/{id}"), None);
    assert_eq!(status, 204);
    let fresh = replica(&url);
    let (status, _) = request(fresh.addr, "GET", &format!("/v1/models/{id}"), None);
    assert_eq!(status, 404);
    assert_eq!(
        counter(fresh.addr, "motionsmith_model_store_misses_total"),
        1
    );
    drop(fresh);

    // Redis stopped: B answers from its cache and from inline models, an
    // unknown id is a 404, nothing is a 5xx, and the errors are counted.
    drop(redis);
    assert_eq!(counter(b.addr, "motionsmith_model_store_errors_total"), 0);
    let started = Instant::now();
    let (status, cached) = request(b.addr, "POST", "/v1/emphasize", Some(&by_id));
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&cached));
    assert!(cached == on_a);
    let (status, inline) = request(
        b.addr,
        "POST",
        "/v1/emphasize",
        Some(&emphasize(("model", model))),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&inline));
    assert!(inline == on_a, "the inline model answers differently");
    let unknown = emphasize(("model_id", Value::String("f".repeat(64))));
    let (status, body) = request(b.addr, "POST", "/v1/emphasize", Some(&unknown));
    assert_eq!(status, 404, "{}", String::from_utf8_lossy(&body));
    let (status, _) = request(
        b.addr,
        "GET",
        &format!("/v1/models/{}", "e".repeat(64)),
        None,
    );
    assert_eq!(status, 404);
    let (status, body) = request(
        a.addr,
        "POST",
        "/v1/analyze",
        Some(&analyze_body(&set[1..10])),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    assert!(counter(b.addr, "motionsmith_model_store_errors_total") >= 2);
    assert!(counter(a.addr, "motionsmith_model_store_errors_total") >= 1);
    // Bounded: the store's timeout, not a hang (generous for a debug build).
    assert!(started.elapsed() < Duration::from_secs(60));
}
