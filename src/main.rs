//! The `motionsmith` binary: parse the command line, then serve, probe, or
//! run one operation offline.

use clap::Parser;
use motionsmith::api::{self, AppState};
use motionsmith::cli::command::{Cli, Command};
use motionsmith::config::{Config, LogFormat};
use std::process::ExitCode;
use tracing_subscriber::EnvFilter;

fn main() -> ExitCode {
    match Cli::parse().into_command() {
        Command::Serve(config) => on_runtime(serve(config)),
        Command::Healthcheck(args) => {
            let timeout = std::time::Duration::from_secs(args.timeout_secs);
            if on_runtime(api::server::probe(args.addr, timeout)) {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        // Offline work is synchronous: no runtime needed.
        Command::Offline(operation) => motionsmith::cli::run(operation),
    }
}

/// Runs `work` on a multi-threaded tokio runtime (what `#[tokio::main]`
/// would build).
fn on_runtime<T>(work: impl Future<Output = T>) -> T {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("the tokio runtime starts")
        .block_on(work)
}

async fn serve(config: Config) -> ExitCode {
    init_tracing(config.log_format);
    let listener = match tokio::net::TcpListener::bind(config.addr).await {
        Ok(l) => l,
        Err(e) => {
            tracing::error!(addr = %config.addr, error = %e, "cannot listen");
            return ExitCode::FAILURE;
        }
    };
    // The bound address: with port 0 the system picks one (tests read it).
    let addr = listener.local_addr().unwrap_or(config.addr);
    tracing::info!(addr = %addr, "motionsmith listening");
    let state = AppState::new(config);
    tracing::info!(
        bytes = state.memory.total(),
        origin = %state.memory_origin,
        "memory budget"
    );
    match api::server::serve(listener, state, api::server::shutdown_signal()).await {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(error = %e, "server stopped");
            ExitCode::FAILURE
        }
    }
}

/// Logs to stderr; `RUST_LOG` overrides the default `info` level.
fn init_tracing(format: LogFormat) {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr);
    match format {
        LogFormat::Text => builder.init(),
        LogFormat::Json => builder.json().init(),
    }
}
