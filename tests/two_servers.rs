//! Two server processes of the built binary on loopback: a model trained on
//! one replica, exported and sent inline to the other, gives the same
//! emphasize answer byte for byte. This is what lets any replica serve any
//! request (README, "Scaling"): nothing but the request itself is needed.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use motionsmith::domain::bvh::{self, Axis};
use motionsmith::domain::synth::{self, StyleShift, WalkerParams};
use serde_json::{Value, json};

/// A running `motionsmith` process, killed when dropped.
struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A port that was free a moment ago (the binary binds it right after; a
/// lost race shows as the process exiting, and [`spawn`] tries again).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("an ephemeral port")
        .port()
}

fn spawn() -> Server {
    for _attempt in 0..5 {
        let addr = SocketAddr::from(([127, 0, 0, 1], free_port()));
        let mut command = Command::new(env!("CARGO_BIN_EXE_motionsmith"));
        // Only the flags below configure the replica, whatever the
        // environment of the test run holds.
        for (key, _) in std::env::vars_os() {
            if key.to_string_lossy().starts_with("MOTIONSMITH_") {
                command.env_remove(key);
            }
        }
        let child = command
            .args(["--addr", &addr.to_string(), "--cpu-budget-secs", "120"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("the binary starts");
        let mut server = Server { child, addr };
        let deadline = Instant::now() + Duration::from_secs(30);
        while Instant::now() < deadline {
            if server.child.try_wait().expect("process state").is_some() {
                break; // Exited: most likely the port was taken meanwhile.
            }
            if TcpStream::connect(addr).is_ok() && request(addr, "GET", "/healthz", None).0 == 200 {
                return server;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        drop(server);
    }
    panic!("no server came up on loopback in five attempts");
}

/// One HTTP/1.1 exchange (`Connection: close`): status and body bytes.
fn request(addr: SocketAddr, method: &str, path: &str, json: Option<&Value>) -> (u16, Vec<u8>) {
    let body = json
        .map(|v| serde_json::to_vec(v).expect("json"))
        .unwrap_or_default();
    let mut stream = TcpStream::connect(addr).expect("connect");
    stream
        .set_read_timeout(Some(Duration::from_secs(120)))
        .expect("timeout");
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes()).expect("send head");
    stream.write_all(&body).expect("send body");
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).expect("read the answer");
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a complete HTTP answer");
    let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
    assert!(
        !head.contains("transfer-encoding: chunked"),
        "answers carry a content length"
    );
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("status line");
    (status, raw[split + 4..].to_vec())
}

/// Walker `i`: female on even i (arm shift), with its own period and noise.
fn walker(i: usize) -> String {
    let mut styles = vec![StyleShift::new("Head", Axis::Y, (i % 5) as f64 * 0.5 - 1.0)];
    if i.is_multiple_of(2) {
        styles.push(StyleShift::new("UpperArm_L", Axis::Z, 8.0));
    }
    let params = WalkerParams {
        period_frames: 30.0 + (i % 4) as f64,
        frames: 100,
        noise_deg: 0.2,
        seed: 900 + i as u64,
        styles,
        ..WalkerParams::default()
    };
    bvh::write(&synth::walker(&params).expect("walker"))
}

#[test]
fn a_model_exported_from_one_replica_gives_the_same_emphasize_answer_on_another() {
    let (a, b) = (spawn(), spawn());
    let motions: Vec<Value> = (0..10)
        .map(|i| {
            let gender = if i % 2 == 0 { "female" } else { "male" };
            json!({"name": format!("w{i}.bvh"), "bvh": walker(i), "labels": {"gender": gender}})
        })
        .collect();
    let (status, body) = request(
        a.addr,
        "POST",
        "/v1/analyze",
        Some(&json!({ "motions": motions })),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    let analyzed: Value = serde_json::from_slice(&body).expect("json");
    let id = analyzed["model_id"].as_str().expect("model id").to_string();

    let (status, exported) = request(a.addr, "GET", &format!("/v1/models/{id}/export"), None);
    assert_eq!(status, 200);
    let model: Value = serde_json::from_slice(&exported).expect("an exported model");

    let emphasize = |model: (&str, Value)| {
        let mut body = json!({
            "bvh": walker(21),
            "features": [{"attribute": "gender", "toward": "female", "amount": 2.5}],
            "cycles": 2,
        });
        body[model.0] = model.1;
        body
    };
    // Replica B has never seen the model: by id it does not know it.
    let (status, _) = request(
        b.addr,
        "POST",
        "/v1/emphasize",
        Some(&emphasize(("model_id", Value::String(id.clone())))),
    );
    assert_eq!(status, 404);

    let (status, on_a) = request(
        a.addr,
        "POST",
        "/v1/emphasize",
        Some(&emphasize(("model_id", Value::String(id)))),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&on_a));
    let (status, on_b) = request(
        b.addr,
        "POST",
        "/v1/emphasize",
        Some(&emphasize(("model", model))),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&on_b));
    assert!(on_a == on_b, "the two replicas answer differently");
    // The answer is a real edit: the clip changed and the report says so.
    let answer: Value = serde_json::from_slice(&on_b).expect("json");
    let out = answer["bvh"].as_str().expect("bvh");
    assert!(out.starts_with("HIERARCHY"));
    assert_ne!(out, walker(21));
}
