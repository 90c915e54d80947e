//! The yardstick of the inspect throughput benchmark: a bare axum server
//! that reads a POST body whole and answers its length, with none of
//! motionsmith's layers or work. `motionsmith`'s inspect throughput is
//! quoted as a fraction of this server's on the same body (BENCHMARKS.md).
//!
//! `cargo run --release --example bare_ingest -- 127.0.0.1:8099`

use axum::Router;
use axum::body::Bytes;
use axum::routing::post;

#[tokio::main]
async fn main() -> std::io::Result<()> {
    let addr = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "127.0.0.1:8099".to_string());
    // Bodies as large as motionsmith's clip limit.
    let app = Router::new()
        .route(
            "/v1/inspect",
            post(|body: Bytes| async move { body.len().to_string() }),
        )
        .layer(axum::extract::DefaultBodyLimit::max(32 * 1024 * 1024));
    let listener = tokio::net::TcpListener::bind(&addr).await?;
    axum::serve(listener, app).await
}
