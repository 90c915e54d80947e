//! A minimal HTTP/1.1 client over a socket: one request a connection
//! (`Connection: close`), the answer read to the end. Blocking over
//! `std::net`, or async over tokio for tests that hold many requests open.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// Longest wait for an answer: a guard against a hung test, not a limit
/// any test measures.
pub const READ_TIMEOUT: Duration = Duration::from_secs(120);

/// A complete answer.
pub struct Reply {
    pub status: u16,
    /// The status line and the headers, without the blank line.
    pub head: String,
    pub body: Vec<u8>,
}

impl Reply {
    /// Splits raw answer bytes; `None` when they hold no complete head (the
    /// connection closed without an answer).
    pub fn parse(raw: &[u8]) -> Option<Reply> {
        let split = raw.windows(4).position(|w| w == b"\r\n\r\n")?;
        let head = String::from_utf8_lossy(&raw[..split]).into_owned();
        let status = head.split(' ').nth(1)?.parse().ok()?;
        Some(Reply {
            status,
            head,
            body: raw[split + 4..].to_vec(),
        })
    }

    /// The value of header `name` (any case).
    pub fn header(&self, name: &str) -> Option<&str> {
        self.head.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.eq_ignore_ascii_case(name).then(|| v.trim())
        })
    }

    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }
}

/// A request head with `extra` header lines (each ending in `\r\n`).
pub fn request_head(method: &str, path: &str, extra: &str) -> String {
    format!("{method} {path} HTTP/1.1\r\nHost: test\r\nConnection: close\r\n{extra}\r\n")
}

/// A complete request with a body of `content_type`.
pub fn request(method: &str, path: &str, content_type: &str, body: &[u8]) -> Vec<u8> {
    let extra = format!(
        "Content-Type: {content_type}\r\nContent-Length: {}\r\n",
        body.len()
    );
    let mut bytes = request_head(method, path, &extra).into_bytes();
    bytes.extend_from_slice(body);
    bytes
}

/// One exchange with an optional JSON body: the status and the body.
pub fn json_exchange(
    addr: SocketAddr,
    method: &str,
    path: &str,
    json: Option<&serde_json::Value>,
) -> Reply {
    let body = json
        .map(|v| serde_json::to_vec(v).expect("json"))
        .unwrap_or_default();
    exchange(addr, &request(method, path, "application/json", &body))
}

/// The `model_id` of a `POST /v1/analyze` of `body` (which must succeed).
pub fn trained_model_id(addr: SocketAddr, body: &serde_json::Value) -> String {
    let reply = json_exchange(addr, "POST", "/v1/analyze", Some(body));
    assert_eq!(reply.status, 200, "{}", reply.text());
    let analyzed = reply.json();
    analyzed["model_id"].as_str().expect("model id").to_string()
}

/// A `POST /v1/inspect` of BVH text.
pub fn inspect_request(bvh: &str) -> Vec<u8> {
    request("POST", "/v1/inspect", "text/plain", bvh.as_bytes())
}

/// A `POST` of a JSON body.
pub fn json_request(path: &str, body: &serde_json::Value) -> Vec<u8> {
    let body = serde_json::to_vec(body).expect("JSON");
    request("POST", path, "application/json", &body)
}

/// Everything the server sends until it closes the connection, or `None`
/// when that is no complete answer.
pub fn try_read_reply(mut stream: TcpStream) -> Option<Reply> {
    stream
        .set_read_timeout(Some(READ_TIMEOUT))
        .expect("read timeout");
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).expect("read the answer");
    Reply::parse(&raw)
}

pub fn read_reply(stream: TcpStream) -> Reply {
    try_read_reply(stream).expect("a complete HTTP answer")
}

/// Sends `bytes` on a new connection and reads the answer.
pub fn exchange(addr: SocketAddr, bytes: &[u8]) -> Reply {
    let mut stream = TcpStream::connect(addr).expect("connect");
    stream.write_all(bytes).expect("send the request");
    read_reply(stream)
}

/// [`read_reply`] over a tokio stream.
pub async fn read_reply_async(mut stream: tokio::net::TcpStream) -> Reply {
    use tokio::io::AsyncReadExt;
    let mut raw = Vec::new();
    tokio::time::timeout(READ_TIMEOUT, stream.read_to_end(&mut raw))
        .await
        .expect("the server answers")
        .expect("read");
    Reply::parse(&raw).expect("a complete HTTP answer")
}

/// [`exchange`] over a tokio stream.
pub async fn exchange_async(addr: SocketAddr, bytes: &[u8]) -> Reply {
    use tokio::io::AsyncWriteExt;
    let mut stream = tokio::net::TcpStream::connect(addr).await.expect("connect");
    stream.write_all(bytes).await.expect("send the request");
    read_reply_async(stream).await
}

/// The problem document of `reply`, checked for its status (in the
/// answer and in the document) and its media type.
pub fn problem(reply: &Reply, status: u16) -> serde_json::Value {
    assert_eq!(reply.status, status, "{}", reply.text());
    assert_eq!(
        reply.header("content-type"),
        Some("application/problem+json")
    );
    let problem = reply.json();
    assert_eq!(problem["status"], status);
    problem
}
