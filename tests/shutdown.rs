//! The built binary under SIGTERM: an in-flight analyze finishes within the
//! grace period and the process exits 0; after the signal the listener is
//! closed; a grace period too short for the request makes the exit fail.

#[allow(dead_code)]
mod common;

use std::io::Write;
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use common::http::{self, try_read_reply};
use common::server::Binary;
use common::walkers::{analyze_body, unlabelled, walker_texts};

/// The binary with a grace period of `grace_secs`, no CPU budget (a
/// request must be stopped by nothing but the grace) and a body limit over
/// the default 64 MiB for the long analyze below.
fn start(grace_secs: u64) -> Binary {
    Binary::start(&[
        "--shutdown-grace-secs",
        &grace_secs.to_string(),
        "--cpu-budget-secs",
        "0",
        "--body-limit",
        "268435456",
    ])
}

/// An analyze of 48 synthetic walkers of 1,000 frames (about 50 MB of
/// JSON): parsing and training take a while even on an idle machine.
fn long_analyze() -> Vec<u8> {
    let body = analyze_body(&walker_texts(48, &unlabelled(1000, 900)));
    http::json_request("/v1/analyze", &body)
}

/// Status and body of a complete answer; status 0 when the connection
/// closed without one.
fn read_answer(stream: TcpStream) -> (u16, String) {
    try_read_reply(stream).map_or((0, String::new()), |r| (r.status, r.text()))
}

/// Sends the request and returns once the server is computing it: the body
/// is all sent, and no answer has come yet.
fn start_analyze(addr: SocketAddr) -> TcpStream {
    let mut stream = TcpStream::connect(addr).expect("connect");
    stream.write_all(&long_analyze()).expect("send");
    // Long enough for the server to take the connection; the request is
    // in flight from then on, body still arriving or training.
    std::thread::sleep(Duration::from_millis(150));
    stream.set_nonblocking(true).unwrap();
    let mut probe = [0u8; 1];
    let pending =
        matches!(stream.peek(&mut probe), Err(e) if e.kind() == std::io::ErrorKind::WouldBlock);
    assert!(
        pending,
        "the analyze answered before SIGTERM; make it longer"
    );
    stream.set_nonblocking(false).unwrap();
    stream
}

#[test]
fn sigterm_lets_a_long_analyze_finish_refuses_new_connections_and_exits_0() {
    let mut server = start(60);
    let in_flight = start_analyze(server.addr);
    let sent = Instant::now();

    server.sigterm();
    server.wait_for_log("shutdown signal received; finishing in-flight requests");
    // The listener closes right after that line is logged.
    let refused = (0..250).any(|_| {
        let refused = TcpStream::connect_timeout(&server.addr, Duration::from_secs(1)).is_err();
        if !refused {
            std::thread::sleep(Duration::from_millis(20));
        }
        refused
    });
    assert!(refused, "new connections are refused after SIGTERM");

    let (status, body) = read_answer(in_flight);
    assert_eq!(status, 200, "{body}");
    let analysis: serde_json::Value = serde_json::from_str(&body).expect("JSON analysis");
    assert_eq!(analysis["motions"], 48);
    let status = server.wait(Duration::from_secs(60));
    assert!(status.success(), "exit status {status:?}");
    assert_eq!(status.code(), Some(0));
    println!("answered and exited {:?} after SIGTERM", sent.elapsed());
}

#[test]
fn a_grace_period_shorter_than_the_request_makes_the_exit_fail() {
    let mut server = start(1);
    // A request whose body is still arriving is in flight for as long as the
    // client takes, whatever the machine's speed: half the analyze, then
    // nothing (training itself can finish inside a second on a fast one).
    let request = long_analyze();
    let mut in_flight = TcpStream::connect(server.addr).expect("connect");
    in_flight
        .write_all(&request[..request.len() / 2])
        .expect("send half");
    std::thread::sleep(Duration::from_millis(300));
    let signalled = Instant::now();
    server.sigterm();
    let status = server.wait(Duration::from_secs(30));
    assert_eq!(status.code(), Some(1), "exit status {status:?}");
    assert!(
        signalled.elapsed() < Duration::from_secs(10),
        "exited after the 1 s grace, not after the request"
    );
    // The connection is closed without an answer.
    assert_eq!(read_answer(in_flight).0, 0);
}

#[test]
fn the_request_id_is_echoed_and_logged_with_the_request() {
    let server = start(5);
    let head = http::request_head("GET", "/healthz", "x-request-id: trace-me-42\r\n");
    let reply = http::exchange(server.addr, head.as_bytes());
    assert_eq!(reply.status, 200, "{}", reply.head);
    assert_eq!(
        reply.header("x-request-id"),
        Some("trace-me-42"),
        "{}",
        reply.head
    );
    let line = server.wait_for_log("finished processing request");
    assert_eq!(line["span"]["request_id"], "trace-me-42", "{line}");
    assert_eq!(line["span"]["path"], "/healthz", "{line}");
}
