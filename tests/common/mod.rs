//! Helpers shared by the integration-test binaries: the real clips under
//! `$MOTIONSMITH_DATA`, a raw HTTP/1.1 client over a socket, the server
//! harnesses (the built binary, or the server in this process) and
//! analyze bodies of labelled synthetic walkers.
//!
//! Each binary declares `#[allow(dead_code)] mod common;` (a binary uses
//! only some of the helpers); the `api` binary, whose root is
//! `tests/api/main.rs`, names the path.

pub mod data;
pub mod ground;
pub mod http;
pub mod server;
pub mod walkers;
