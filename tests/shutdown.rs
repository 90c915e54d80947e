//! The built binary under SIGTERM: an in-flight analyze finishes within the
//! grace period and the process exits 0; after the signal the listener is
//! closed; a grace period too short for the request makes the exit fail.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use motionsmith::domain::{bvh, synth};

struct Server {
    child: Child,
    addr: SocketAddr,
    /// The server's JSON log lines, as they come.
    log: Receiver<serde_json::Value>,
}

impl Server {
    fn start(grace_secs: u64) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_motionsmith"))
            .args(["serve", "--addr", "127.0.0.1:0", "--log-format", "json"])
            .args(["--shutdown-grace-secs", &grace_secs.to_string()])
            // No budget: the request must be stopped by nothing but the grace.
            .args(["--cpu-budget-secs", "0"])
            // The long analyze below is over the default 64 MiB.
            .args(["--body-limit", "268435456"])
            .env_clear()
            .env("RUST_LOG", "info")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary starts");
        let stderr = child.stderr.take().expect("piped stderr");
        let (tx, log) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line) {
                    let _ = tx.send(v);
                }
            }
        });
        let mut server = Server {
            child,
            addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            log,
        };
        let listening = server.wait_for_log("motionsmith listening");
        server.addr = listening["fields"]["addr"]
            .as_str()
            .and_then(|a| a.parse().ok())
            .expect("the log names the bound address");
        server
    }

    /// The first log line whose message is `message` (within 30 s).
    fn wait_for_log(&self, message: &str) -> serde_json::Value {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let line = self
                .log
                .recv_timeout(left)
                .unwrap_or_else(|_| panic!("no log line `{message}`"));
            if line["fields"]["message"] == message {
                return line;
            }
        }
    }

    fn sigterm(&self) {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(status.success());
    }

    fn wait(&mut self, limit: Duration) -> ExitStatus {
        let deadline = Instant::now() + limit;
        loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                return status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("the server did not exit within {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// An analyze of 48 synthetic walkers of 1,000 frames (about 50 MB of
/// JSON): parsing and training take a while even on an idle machine.
fn long_analyze() -> Vec<u8> {
    let motions: Vec<serde_json::Value> = (0..48)
        .map(|i| {
            let params = synth::WalkerParams {
                frames: 1000,
                period_frames: 30.0 + (i % 7) as f64,
                seed: 900 + i as u64,
                ..Default::default()
            };
            let clip = synth::walker(&params).expect("walker");
            serde_json::json!({ "name": format!("w{i}.bvh"), "bvh": bvh::write(&clip) })
        })
        .collect();
    let body = serde_json::json!({ "motions": motions }).to_string();
    format!(
        "POST /v1/analyze HTTP/1.1\r\nHost: test\r\nConnection: close\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

/// Status line and body of a complete answer.
fn read_answer(mut stream: TcpStream) -> (u16, String) {
    stream
        .set_read_timeout(Some(Duration::from_secs(120)))
        .unwrap();
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).expect("read the answer");
    let text = String::from_utf8_lossy(&raw).into_owned();
    let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, body.to_string())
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
    let mut server = Server::start(60);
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
    let mut server = Server::start(1);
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
    let server = Server::start(5);
    let mut stream = TcpStream::connect(server.addr).expect("connect");
    stream
        .write_all(
            b"GET /healthz HTTP/1.1\r\nHost: test\r\nConnection: close\r\nx-request-id: trace-me-42\r\n\r\n",
        )
        .unwrap();
    let mut raw = String::new();
    stream.read_to_string(&mut raw).unwrap();
    assert!(raw.starts_with("HTTP/1.1 200"), "{raw}");
    assert!(
        raw.to_ascii_lowercase()
            .contains("x-request-id: trace-me-42"),
        "{raw}"
    );
    let line = server.wait_for_log("finished processing request");
    assert_eq!(line["span"]["request_id"], "trace-me-42", "{line}");
    assert_eq!(line["span"]["path"], "/healthz", "{line}");
}
