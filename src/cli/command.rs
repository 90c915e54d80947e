//! The binary's command line: `motionsmith` alone or `motionsmith serve
//! [FLAGS]` runs the server with [`Config`]; `motionsmith healthcheck`
//! probes one; `motionsmith loop ...` and the other offline operations
//! ([`Operation`]) run one endpoint's work on files.

use std::net::SocketAddr;

use clap::{Args, Parser, Subcommand};

use super::args::Operation;
use crate::config::{Config, DEFAULT_ADDR};

/// The `motionsmith` command line.
#[derive(Debug, Parser)]
#[command(
    name = "motionsmith",
    version,
    about = "Analyse and edit motion capture clips (BVH): an HTTP service, or one operation offline",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Server settings when no subcommand is given.
    #[command(flatten)]
    pub serve: Config,
}

/// What the binary should do.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the HTTP server (the default when no subcommand is given).
    Serve(Config),
    /// Exit 0 when the server at `--addr` answers `GET /healthz` with 200
    /// (for container health checks; images need no curl).
    Healthcheck(HealthcheckArgs),
    /// The offline operations: `inspect`, `extract-cycle`, `loop`, ...
    #[command(flatten)]
    Offline(Operation),
}

/// Arguments of `motionsmith healthcheck`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct HealthcheckArgs {
    /// The server's listen address; an unspecified IP (0.0.0.0) means this
    /// host.
    #[arg(long, env = "MOTIONSMITH_ADDR", default_value = DEFAULT_ADDR)]
    pub addr: SocketAddr,
    /// Seconds to wait for the answer.
    #[arg(long, default_value_t = 3)]
    pub timeout_secs: u64,
}

impl Cli {
    /// The command to run; no subcommand means `serve` with the top-level
    /// flags.
    pub fn into_command(self) -> Command {
        self.command.unwrap_or(Command::Serve(self.serve))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LogFormat;

    fn has_motionsmith_env() -> bool {
        std::env::vars().any(|(k, _)| k.starts_with("MOTIONSMITH_") && k != "MOTIONSMITH_DATA")
    }

    #[test]
    fn default_config_matches_the_command_line_defaults() {
        if has_motionsmith_env() {
            println!("skipped: MOTIONSMITH_* settings are present in the environment");
            return;
        }
        let cli = Cli::try_parse_from(["motionsmith"]).expect("no arguments parse");
        let Command::Serve(config) = cli.into_command() else {
            panic!("no subcommand means serve");
        };
        assert_eq!(config, Config::default());
    }

    #[test]
    fn serve_subcommand_takes_the_same_flags() {
        let cli = Cli::try_parse_from([
            "motionsmith",
            "serve",
            "--addr",
            "127.0.0.1:9000",
            "--max-frames",
            "10",
            "--cors-origins",
            "http://a.test,http://b.test",
            "--log-format",
            "json",
        ])
        .expect("serve flags parse");
        let Command::Serve(config) = cli.into_command() else {
            panic!("serve parses as serve");
        };
        assert_eq!(config.addr, "127.0.0.1:9000".parse().unwrap());
        assert_eq!(config.bvh_limits().max_frames, 10);
        assert_eq!(config.cors_origins, ["http://a.test", "http://b.test"]);
        assert_eq!(config.log_format, LogFormat::Json);
    }

    #[test]
    fn flags_without_a_subcommand_configure_serve() {
        let cli = Cli::try_parse_from(["motionsmith", "--body-limit", "1024"]).expect("parses");
        let Command::Serve(config) = cli.into_command() else {
            panic!("no subcommand means serve");
        };
        assert_eq!(config.body_limit, 1024);
    }

    #[test]
    fn healthcheck_takes_an_address() {
        let cli = Cli::try_parse_from(["motionsmith", "healthcheck", "--addr", "127.0.0.1:9"])
            .expect("parses");
        let Command::Healthcheck(args) = cli.into_command() else {
            panic!("healthcheck parses as healthcheck");
        };
        assert_eq!(args.addr.port(), 9);
    }
}
