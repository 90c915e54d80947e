//! The real server on a loopback socket: requests over TCP, the concurrency
//! limit, and graceful shutdown with its grace period.

#[allow(dead_code)]
mod common;

use std::net::SocketAddr;
use std::time::Duration;

use motionsmith::api::{AppState, server};
use motionsmith::config::Config;
use tokio::io::AsyncWriteExt;
use tokio::net::{TcpListener, TcpStream};

use common::http::{
    Reply, exchange_async as exchange, inspect_request, json_request, problem,
    read_reply_async as read_reply, request_head,
};
use common::server::InProcess;
use common::walkers::{analyze_body, unlabelled, walker_texts};

/// A request whose body is only partly sent: it is in flight until
/// [`finish`] sends the rest.
async fn begin(addr: SocketAddr, body: &str, sent: usize) -> TcpStream {
    let mut stream = TcpStream::connect(addr).await.expect("connect");
    let request = inspect_request(body);
    let unsent = body.len() - sent;
    stream
        .write_all(&request[..request.len() - unsent])
        .await
        .unwrap();
    stream.flush().await.unwrap();
    // Let the server read the head and enter the handler.
    tokio::time::sleep(Duration::from_millis(200)).await;
    stream
}

async fn finish(mut stream: TcpStream, body: &str, sent: usize) -> Reply {
    stream.write_all(&body.as_bytes()[sent..]).await.unwrap();
    read_reply(stream).await
}

fn clip() -> String {
    let params = motionsmith::domain::synth::WalkerParams {
        frames: 30,
        ..Default::default()
    };
    motionsmith::domain::bvh::write(&motionsmith::domain::synth::walker(&params).unwrap())
}

#[tokio::test]
async fn the_server_answers_health_and_inspect_over_a_socket() {
    let server = InProcess::start(Config::default()).await;
    let health = exchange(server.addr, request_head("GET", "/healthz", "").as_bytes()).await;
    assert_eq!(health.status, 200);
    assert!(health.text().contains("\"ok\""));
    assert!(health.header("x-request-id").is_some());

    let inspect = exchange(server.addr, &inspect_request(&clip())).await;
    assert_eq!(inspect.status, 200);
    let summary = inspect.json();
    assert_eq!(summary["frames"], 30);
}

#[tokio::test]
async fn a_declared_body_over_the_limit_is_refused_before_it_is_sent() {
    let config = Config {
        body_limit: 1000,
        ..Config::default()
    };
    let server = InProcess::start(config).await;
    let head = request_head(
        "POST",
        "/v1/inspect",
        "Content-Type: text/plain\r\nContent-Length: 5000000\r\n",
    );
    let reply = exchange(server.addr, head.as_bytes()).await;
    problem(&reply, 413);
}

#[tokio::test]
async fn requests_beyond_the_concurrency_limit_get_503_with_retry_after() {
    let config = Config {
        concurrency_limit: 1,
        ..Config::default()
    };
    let server = InProcess::start(config).await;
    let body = clip();
    let held = begin(server.addr, &body, 100).await;

    let request = inspect_request(&body);
    let shed = exchange(server.addr, &request).await;
    assert_shed(&shed);
    // Probes are outside the limit.
    let health = exchange(server.addr, request_head("GET", "/healthz", "").as_bytes()).await;
    assert_eq!(health.status, 200);

    assert_eq!(finish(held, &body, 100).await.status, 200);
    // The permit is back.
    let again = exchange(server.addr, &request).await;
    assert_eq!(again.status, 200);
}

#[tokio::test]
async fn shutdown_lets_an_in_flight_request_finish_and_then_stops() {
    let mut server = InProcess::start(Config::default()).await;
    let body = clip();
    let held = begin(server.addr, &body, 10).await;

    server.stop();
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert!(
        !server.task.is_finished(),
        "the server waits for the in-flight request"
    );
    let reply = finish(held, &body, 10).await;
    assert_eq!(reply.status, 200);

    let result = tokio::time::timeout(Duration::from_secs(10), server.task)
        .await
        .expect("the server stops once idle")
        .unwrap();
    assert!(result.is_ok(), "{result:?}");
    assert!(
        TcpStream::connect(server.addr).await.is_err(),
        "the listener is closed"
    );
}

#[tokio::test]
async fn shutdown_gives_up_on_a_stuck_request_after_the_grace_period() {
    let config = Config {
        shutdown_grace_secs: 1,
        ..Config::default()
    };
    let mut server = InProcess::start(config).await;
    let body = clip();
    let _stuck = begin(server.addr, &body, 10).await;

    server.stop();
    let result = tokio::time::timeout(Duration::from_secs(10), server.task)
        .await
        .expect("the grace period ends the wait")
        .unwrap();
    let err = result.expect_err("a stuck request makes shutdown time out");
    assert_eq!(err.kind(), std::io::ErrorKind::TimedOut);
}

#[tokio::test]
async fn the_health_probe_succeeds_against_a_server_and_fails_without_one() {
    let server = InProcess::start(Config::default()).await;
    let timeout = Duration::from_secs(5);
    assert!(server::probe(server.addr, timeout).await);
    let unspecified = SocketAddr::from(([0, 0, 0, 0], server.addr.port()));
    assert!(server::probe(unspecified, timeout).await);

    // A port nobody listens on: bind one, then free it.
    let free = TcpListener::bind("127.0.0.1:0")
        .await
        .unwrap()
        .local_addr()
        .unwrap();
    assert!(!server::probe(free, timeout).await);
}

#[tokio::test]
async fn a_request_over_the_timeout_gets_a_503_problem_with_retry_after() {
    let config = Config {
        request_timeout_secs: 1,
        ..Config::default()
    };
    let server = InProcess::start(config).await;
    let body = clip();
    // The body never completes, so the handler waits until the timeout.
    let stalled = begin(server.addr, &body, 10).await;
    let reply = read_reply(stalled).await;
    assert_eq!(reply.header("retry-after"), Some("1"));
    assert_eq!(problem(&reply, 503)["type"], "/problems/timeout");
}

/// A request shed by the concurrency limit: a 503 `overloaded` problem
/// that asks to retry in a second.
fn assert_shed(reply: &Reply) {
    assert_eq!(reply.header("retry-after"), Some("1"));
    assert_eq!(problem(reply, 503)["type"], "/problems/overloaded");
}

#[tokio::test]
async fn with_a_limit_of_four_sixty_four_clients_get_four_admitted_and_sixty_shed() {
    let config = Config {
        concurrency_limit: 4,
        ..Config::default()
    };
    let server = InProcess::start(config).await;
    let body = clip();
    // Four clients admitted and kept in flight (half their body sent).
    let mut held = Vec::new();
    for _ in 0..4 {
        held.push(begin(server.addr, &body, 100).await);
    }
    // Sixty more at once: every one is shed, none waits.
    let request = inspect_request(&body);
    let shed: Vec<_> = (0..60)
        .map(|_| {
            let request = request.clone();
            tokio::spawn(async move { exchange(server.addr, &request).await })
        })
        .collect();
    for reply in shed {
        assert_shed(&reply.await.unwrap());
    }
    // The admitted four still get their full answers.
    for stream in held {
        let reply = finish(stream, &body, 100).await;
        assert_eq!(reply.status, 200, "{}", reply.text());
        let report = reply.json();
        assert_eq!(report["frames"], 30, "{}", reply.text());
    }
}

#[tokio::test]
async fn sixty_four_clients_at_once_on_a_limit_of_four_get_only_200_or_503() {
    let config = Config {
        concurrency_limit: 4,
        ..Config::default()
    };
    let server = InProcess::start(config).await;
    // About the size of a real walk (600 kB): more than a socket buffer, so a
    // shed request's body is still arriving when the 503 is sent.
    let params = motionsmith::domain::synth::WalkerParams {
        frames: 3000,
        ..Default::default()
    };
    let long =
        motionsmith::domain::bvh::write(&motionsmith::domain::synth::walker(&params).unwrap());
    let request = inspect_request(&long);
    let replies: Vec<_> = (0..64)
        .map(|_| {
            let request = request.clone();
            tokio::spawn(async move { exchange(server.addr, &request).await })
        })
        .collect();
    let mut admitted = 0;
    for reply in replies {
        let reply = reply.await.unwrap();
        if reply.status == 200 {
            let report = reply.json();
            assert_eq!(report["frames"], 3000, "{}", reply.text());
            admitted += 1;
        } else {
            assert_shed(&reply);
        }
    }
    // The first four to arrive find free permits.
    assert!(admitted >= 4, "{admitted} admitted");
}

/// An analyze request of `n` unlabelled synthetic walkers of `frames`
/// frames each.
fn analyze_request(n: usize, frames: usize) -> Vec<u8> {
    json_request(
        "/v1/analyze",
        &analyze_body(&walker_texts(n, &unlabelled(frames, 300))),
    )
}

/// Polls `condition` every 10 ms for at most `limit`.
async fn wait_for(limit: Duration, condition: impl Fn() -> bool) -> bool {
    let started = std::time::Instant::now();
    while started.elapsed() < limit {
        if condition() {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    condition()
}

#[tokio::test]
async fn a_client_that_disconnects_mid_training_stops_the_training() {
    let state = AppState::new(Config {
        cpu_budget_secs: 0.0,
        ..Config::default()
    });
    let computations = state.computations.clone();
    let server = InProcess::start_with(state).await;
    let mut stream = TcpStream::connect(server.addr).await.unwrap();
    stream.write_all(&analyze_request(64, 600)).await.unwrap();
    assert!(
        wait_for(Duration::from_secs(20), || computations.running() == 1).await,
        "the training starts"
    );
    drop(stream);
    assert!(
        wait_for(Duration::from_secs(20), || computations.running() == 0).await,
        "the training ends"
    );
    assert_eq!(computations.stopped(), 1, "it ended by being stopped");
}
