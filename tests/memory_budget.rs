//! The memory budget over real sockets: heavy bodies are admitted only as
//! far as the budget holds them (the rest wait, then get 503 with
//! Retry-After), the server's peak RSS stays near the budget, and refused
//! bodies (413 and 503) are read first so that ordinary clients (Python's
//! urllib) see the answer instead of a connection reset.

#[allow(dead_code)]
mod common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use motionsmith::api::AppState;
use motionsmith::config::Config;

use common::http::{Reply, inspect_request, problem, request, request_head};
use common::server::{Binary, InProcess};

/// A synthetic walk of `frames` frames as BVH text (30 MB at 20,000).
fn walk(frames: usize) -> String {
    let params = motionsmith::domain::synth::WalkerParams {
        frames,
        ..Default::default()
    };
    motionsmith::domain::bvh::write(&motionsmith::domain::synth::walker(&params).expect("walks"))
}

/// The server's peak resident memory (VmHWM), bytes.
fn peak_rss(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("proc status");
    let kib: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM");
    kib * 1024
}

/// Sends `bytes` and reads the answer; a connection error is an `Err`
/// (what a client that is cut off mid-body sees).
fn try_exchange(addr: SocketAddr, bytes: &[u8]) -> Result<Reply, String> {
    let mut stream = TcpStream::connect(addr).map_err(|e| format!("connect: {e}"))?;
    stream
        .set_read_timeout(Some(common::http::READ_TIMEOUT))
        .map_err(|e| e.to_string())?;
    stream.write_all(bytes).map_err(|e| format!("send: {e}"))?;
    let mut raw = Vec::new();
    stream
        .read_to_end(&mut raw)
        .map_err(|e| format!("read: {e}"))?;
    Reply::parse(&raw).ok_or_else(|| "no complete answer".to_string())
}

/// The answers to `clients` copies of `request`, sent at once from as many
/// threads; a connection error fails the test.
fn all_at_once(clients: usize, addr: SocketAddr, request: Arc<Vec<u8>>) -> Vec<Reply> {
    let threads: Vec<_> = (0..clients)
        .map(|_| {
            let request = request.clone();
            std::thread::spawn(move || try_exchange(addr, &request))
        })
        .collect();
    threads
        .into_iter()
        .map(|t| t.join().expect("client thread").expect("an answer"))
        .collect()
}

/// The value of a metric line `name value` in `/metrics`.
fn metric(addr: SocketAddr, name: &str) -> f64 {
    let reply =
        try_exchange(addr, request_head("GET", "/metrics", "").as_bytes()).expect("metrics");
    reply
        .text()
        .lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or_else(|| panic!("no metric {name}"))
}

#[test]
fn thirty_two_heavy_loops_on_a_one_gib_budget_get_200_or_503_and_stay_under_one_and_a_half_gib() {
    let server = Binary::start(&["--memory-budget", "1GiB", "--memory-wait-secs", "20"]);
    let started_rss = peak_rss(server.pid());
    let body = Arc::new(request(
        "POST",
        "/v1/loop?cycles=2",
        "text/plain",
        walk(20_000).as_bytes(),
    ));
    assert!(body.len() > 29_000_000, "{} bytes", body.len());
    let started = Instant::now();
    let (mut served, mut shed) = (0, 0);
    for reply in all_at_once(32, server.addr, body) {
        match reply.status {
            200 => {
                assert!(reply.body.len() > 50_000_000, "two cycles of the walk");
                served += 1;
            }
            503 => {
                assert_eq!(reply.header("retry-after"), Some("1"));
                assert_eq!(problem(&reply, 503)["type"], "/problems/overloaded");
                shed += 1;
            }
            other => panic!("status {other}: {}", reply.text()),
        }
    }
    let heavy_secs = started.elapsed().as_secs_f64();
    let peak = peak_rss(server.pid());
    eprintln!(
        "32 heavy loops: {served} x 200, {shed} x 503 in {heavy_secs:.1} s; \
         peak RSS {} MiB (at start {} MiB)",
        peak >> 20,
        started_rss >> 20
    );
    assert!(served >= 8, "{served} served");
    assert!(peak < 3 << 29, "peak RSS {} MiB", peak >> 20);
    assert_eq!(
        metric(server.addr, "motionsmith_memory_reserved_bytes"),
        0.0
    );
    assert_eq!(
        metric(server.addr, "motionsmith_memory_overloaded_total"),
        f64::from(shed)
    );

    // Small requests right after are all served.
    let small = Arc::new(inspect_request(&walk(300)));
    for reply in all_at_once(32, server.addr, small) {
        assert_eq!(reply.status, 200, "{}", reply.text());
        assert_eq!(reply.json()["frames"], 300);
    }
}

/// Runs Python's `urllib.request` POSTing `size` bytes (made on the fly,
/// never written to a file) to `url`; prints the status, the content type
/// and the body of the answer. A connection error fails the script.
fn python_post(url: &str, size: u64) -> (u16, String, String) {
    const SCRIPT: &str = r#"
import sys, urllib.request, urllib.error
url, size = sys.argv[1], int(sys.argv[2])
chunk = b"1 " * (1 << 19)
def body():
    sent = 0
    while sent < size:
        n = min(len(chunk), size - sent)
        yield chunk[:n]
        sent += n
request = urllib.request.Request(url, data=body(), method="POST",
    headers={"Content-Type": "text/plain", "Content-Length": str(size)})
try:
    with urllib.request.urlopen(request, timeout=120) as answer:
        status, kind, text = answer.status, answer.headers.get("Content-Type"), answer.read()
except urllib.error.HTTPError as e:
    status, kind, text = e.code, e.headers.get("Content-Type"), e.read()
print(status)
print(kind)
print(text.decode())
"#;
    let output = Command::new("python3")
        .args(["-c", SCRIPT, url, &size.to_string()])
        .output()
        .expect("python3 runs");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "urllib failed: {}\n{stdout}",
        String::from_utf8_lossy(&output.stderr)
    );
    let mut lines = stdout.splitn(3, '\n');
    let status = lines.next().and_then(|s| s.parse().ok()).expect("a status");
    let kind = lines.next().unwrap_or("").to_string();
    (status, kind, lines.next().unwrap_or("").to_string())
}

#[test]
fn a_300_mb_body_sent_by_python_urllib_gets_the_413_problem_document() {
    let server = Binary::start(&[]);
    let started = Instant::now();
    let url = format!("http://{}/v1/inspect", server.addr);
    let (status, kind, body) = python_post(&url, 300_000_000);
    eprintln!(
        "300 MB to inspect: {status} in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    assert_eq!(status, 413, "{body}");
    assert_eq!(kind, "application/problem+json");
    let problem: serde_json::Value = serde_json::from_str(&body).expect("a problem document");
    assert_eq!(problem["status"], 413);
    assert_eq!(problem["type"], "/problems/body-too-large");
    assert!(
        peak_rss(server.pid()) < 200 << 20,
        "the body was not buffered"
    );
}

#[test]
fn a_body_estimated_over_the_whole_budget_is_a_413_that_urllib_reads() {
    let server = Binary::start(&["--memory-budget", "20MiB"]);
    let url = format!("http://{}/v1/loop?cycles=2", server.addr);
    // 3 MB to loop is estimated at about 31 MB, over the 20 MiB budget.
    let (status, kind, body) = python_post(&url, 3_000_000);
    assert_eq!(status, 413, "{body}");
    assert_eq!(kind, "application/problem+json");
    let problem: serde_json::Value = serde_json::from_str(&body).expect("a problem document");
    assert_eq!(problem["type"], "/problems/memory-budget");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap_or("")
            .contains("20971520 bytes"),
        "{problem}"
    );
    assert_eq!(
        metric(server.addr, "motionsmith_memory_too_large_total"),
        1.0
    );
    assert_eq!(
        metric(server.addr, "motionsmith_memory_budget_bytes"),
        20_971_520.0
    );
}

#[tokio::test]
async fn a_request_that_finds_the_budget_full_waits_then_gets_503_and_the_holder_is_served() {
    let state = AppState::new(Config {
        memory_budget: Some(40 << 20),
        memory_wait_secs: 0.3,
        ..Config::default()
    });
    let memory = state.memory.clone();
    let server = InProcess::start_with(state).await;
    let addr = server.addr;
    // 3 MB to loop reserves about 31 MB of the 40 MiB: a second one does
    // not fit while the first is in flight (its body half sent).
    let clip = walk(2000);
    let whole = request("POST", "/v1/loop?cycles=2", "text/plain", clip.as_bytes());
    let held_until = whole.len() - clip.len() / 2;
    let mut held = tokio::net::TcpStream::connect(addr).await.expect("connect");
    tokio::io::AsyncWriteExt::write_all(&mut held, &whole[..held_until])
        .await
        .expect("send half");
    let reserved = motionsmith::api::budget::estimate("/v1/loop", clip.len() as u64);
    wait_until(|| memory.reserved() == reserved).await;
    assert_eq!(
        memory.reserved(),
        reserved,
        "the first request holds its estimate"
    );

    let started = Instant::now();
    let second = {
        let whole = whole.clone();
        tokio::task::spawn_blocking(move || try_exchange(addr, &whole))
    };
    let refused = second.await.expect("joins").expect("an answer");
    assert!(started.elapsed() >= Duration::from_millis(300), "it waited");
    assert_eq!(refused.header("retry-after"), Some("1"));
    assert_eq!(problem(&refused, 503)["type"], "/problems/overloaded");

    tokio::io::AsyncWriteExt::write_all(&mut held, &whole[held_until..])
        .await
        .expect("send the rest");
    let served = common::http::read_reply_async(held).await;
    assert_eq!(served.status, 200, "{}", served.text());
    wait_until(|| memory.reserved() == 0).await;
    assert_eq!(memory.reserved(), 0, "both reservations are back");
    let stats = memory.stats();
    assert_eq!((stats.waits, stats.overloaded, stats.too_large), (1, 1, 0));
}

/// Polls `condition` every 10 ms for at most 10 s.
async fn wait_until(condition: impl Fn() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while !condition() && Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}
