//! Servers on loopback: the built binary as a child process ([`Binary`]),
//! or the server function in this process ([`InProcess`]). Both bind port 0,
//! so tests never race for a port.

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use motionsmith::api::{AppState, server};
use motionsmith::config::Config;

/// Longest wait for a log line of the binary.
const START_TIMEOUT: Duration = Duration::from_secs(30);

/// `motionsmith serve` as a child process, killed when dropped.
pub struct Binary {
    child: Child,
    pub addr: SocketAddr,
    /// The server's JSON log lines, as they come.
    log: Receiver<serde_json::Value>,
}

impl Binary {
    /// Starts the binary on `127.0.0.1:0` with `flags` added to `serve`,
    /// in an empty environment but for `RUST_LOG=info` (so only the flags
    /// configure it), and returns once it logs the address it listens on
    /// (the socket is bound by then).
    pub fn start(flags: &[&str]) -> Binary {
        let mut child = Command::new(env!("CARGO_BIN_EXE_motionsmith"))
            .args(["serve", "--addr", "127.0.0.1:0", "--log-format", "json"])
            .args(flags)
            .env_clear()
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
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
        let mut server = Binary {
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

    /// The first log line from now on whose message is `message` (within
    /// 30 s).
    pub fn wait_for_log(&self, message: &str) -> serde_json::Value {
        let deadline = Instant::now() + START_TIMEOUT;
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

    /// The server's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn sigterm(&self) {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(status.success());
    }

    /// The exit status, waiting at most `limit` (then the process is killed
    /// and the test fails).
    pub fn wait(&mut self, limit: Duration) -> ExitStatus {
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

impl Drop for Binary {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The server function on a tokio task of the test's runtime, stopped by
/// [`InProcess::stop`].
pub struct InProcess {
    pub addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    pub task: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl InProcess {
    pub async fn start(config: Config) -> InProcess {
        InProcess::start_with(AppState::new(config)).await
    }

    pub async fn start_with(state: AppState) -> InProcess {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
            .await
            .expect("bind loopback");
        let addr = listener.local_addr().expect("bound address");
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let task = tokio::spawn(server::serve(listener, state, async move {
            let _ = stopped.await;
        }));
        InProcess {
            addr,
            stop: Some(stop),
            task,
        }
    }

    /// Starts the graceful shutdown (once).
    pub fn stop(&mut self) {
        if let Some(stop) = self.stop.take() {
            stop.send(()).expect("the server is still running");
        }
    }
}
