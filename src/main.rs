//! The `motionsmith` binary: parse the command line, set up logging, serve.

use clap::Parser;
use motionsmith::api::{self, AppState};
use motionsmith::config::{Cli, Command, Config, LogFormat};
use tracing_subscriber::EnvFilter;

#[tokio::main]
async fn main() -> std::process::ExitCode {
    match Cli::parse().into_command() {
        Command::Serve(config) => serve(config).await,
        Command::Healthcheck(args) => {
            let timeout = std::time::Duration::from_secs(args.timeout_secs);
            if api::server::probe(args.addr, timeout).await {
                std::process::ExitCode::SUCCESS
            } else {
                std::process::ExitCode::FAILURE
            }
        }
    }
}

async fn serve(config: Config) -> std::process::ExitCode {
    init_tracing(config.log_format);
    let listener = match tokio::net::TcpListener::bind(config.addr).await {
        Ok(l) => l,
        Err(e) => {
            tracing::error!(addr = %config.addr, error = %e, "cannot listen");
            return std::process::ExitCode::FAILURE;
        }
    };
    // The bound address: with port 0 the system picks one (tests read it).
    let addr = listener.local_addr().unwrap_or(config.addr);
    tracing::info!(addr = %addr, "motionsmith listening");
    let state = AppState::new(config);
    match api::server::serve(listener, state, api::server::shutdown_signal()).await {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(error = %e, "server stopped");
            std::process::ExitCode::FAILURE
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
