//! Service configuration: the server's command-line flags, each also
//! settable through a `MOTIONSMITH_*` environment variable (the flag wins
//! when both are given). The whole command line, with the offline
//! subcommands, is `crate::cli::command::Cli`.
//!
//! ```
//! use motionsmith::config::Config;
//! let config = Config::default();
//! assert_eq!(config.addr.port(), 8080);
//! assert_eq!(config.bvh_limits().max_frames, config.parser.max_frames);
//! ```

use std::net::SocketAddr;
use std::time::Duration;

use clap::{Args, ValueEnum};

use crate::domain::bvh::BvhLimits;

/// Default listen address.
pub const DEFAULT_ADDR: &str = "0.0.0.0:8080";
/// Default request body limit of the endpoints that take many clips or a
/// model (analyze, models/import, emphasize, score): 64 MiB.
pub const DEFAULT_BODY_LIMIT: usize = 64 * 1024 * 1024;
/// Default request body limit of every other endpoint (one or two clips):
/// 32 MiB, some 50 times the largest clip of the Bandai Namco walks.
pub const DEFAULT_CLIP_BODY_LIMIT: usize = 32 * 1024 * 1024;
/// Default cap on the estimated memory of a model sent inline: 32 MiB.
pub const DEFAULT_MAX_MODEL_BYTES: usize = 32 * 1024 * 1024;

/// How log lines are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line, for log collectors.
    Json,
}

/// Parser limits, flags of `motionsmith serve` and of every offline
/// subcommand alike (input over a limit is refused: 413 from the service).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct ParserLimits {
    /// Most frames in one clip (and in an output clip).
    #[arg(long, env = "MOTIONSMITH_MAX_FRAMES", default_value_t = BvhLimits::default().max_frames)]
    pub max_frames: usize,
    /// Most joints in one skeleton, End Sites not counted.
    #[arg(long, env = "MOTIONSMITH_MAX_JOINTS", default_value_t = BvhLimits::default().max_joints)]
    pub max_joints: usize,
    /// Deepest joint nesting; the root has depth 1.
    #[arg(long, env = "MOTIONSMITH_MAX_DEPTH", default_value_t = BvhLimits::default().max_depth)]
    pub max_depth: usize,
    /// Longest token (name, keyword, number) in a BVH file, in bytes.
    #[arg(long, env = "MOTIONSMITH_MAX_TOKEN_BYTES", default_value_t = BvhLimits::default().max_token_len)]
    pub max_token_bytes: usize,
}

impl Default for ParserLimits {
    /// [`BvhLimits::default`]'s values.
    fn default() -> Self {
        let limits = BvhLimits::default();
        ParserLimits {
            max_frames: limits.max_frames,
            max_joints: limits.max_joints,
            max_depth: limits.max_depth,
            max_token_bytes: limits.max_token_len,
        }
    }
}

impl ParserLimits {
    /// The parser's limits.
    pub fn limits(&self) -> BvhLimits {
        BvhLimits {
            max_frames: self.max_frames,
            max_joints: self.max_joints,
            max_depth: self.max_depth,
            max_token_len: self.max_token_bytes,
        }
    }
}

/// Server settings.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct Config {
    /// Address to listen on.
    #[arg(long, env = "MOTIONSMITH_ADDR", default_value = DEFAULT_ADDR)]
    pub addr: SocketAddr,

    /// Largest accepted request body of analyze, models/import, emphasize
    /// and score, in bytes (413 above); also caps every other endpoint.
    #[arg(long, env = "MOTIONSMITH_BODY_LIMIT", default_value_t = DEFAULT_BODY_LIMIT)]
    pub body_limit: usize,

    /// Largest accepted request body of the one- and two-clip endpoints
    /// (inspect, extract-cycle, loop, connect, blend, evaluate), in bytes
    /// (413 above).
    #[arg(long, env = "MOTIONSMITH_CLIP_BODY_LIMIT", default_value_t = DEFAULT_CLIP_BODY_LIMIT)]
    pub clip_body_limit: usize,

    /// Largest estimated memory of a model sent inline to emphasize or
    /// score, in bytes (413 above).
    #[arg(long, env = "MOTIONSMITH_MAX_MODEL_BYTES", default_value_t = DEFAULT_MAX_MODEL_BYTES)]
    pub max_model_bytes: usize,

    #[command(flatten)]
    pub parser: ParserLimits,

    /// Time a request may take before it is answered with 503, in seconds.
    #[arg(long, env = "MOTIONSMITH_REQUEST_TIMEOUT_SECS", default_value_t = 60)]
    pub request_timeout_secs: u64,

    /// Time one heavy computation (analyze's training, a cycle extraction)
    /// may run before it is stopped and answered with 503, in seconds
    /// (fractions allowed); 0 means no budget (the request timeout still
    /// applies).
    #[arg(long, env = "MOTIONSMITH_CPU_BUDGET_SECS", default_value_t = 30.0)]
    pub cpu_budget_secs: f64,

    /// Most trained models kept in the in-memory cache.
    #[arg(long, env = "MOTIONSMITH_CACHE_MODELS", default_value_t = 64)]
    pub cache_models: usize,

    /// Byte budget of the in-memory model cache.
    #[arg(long, env = "MOTIONSMITH_CACHE_BYTES", default_value_t = 256 * 1024 * 1024)]
    pub cache_bytes: usize,

    /// Origins allowed by CORS, comma separated (`*` for any); none by default.
    #[arg(long, env = "MOTIONSMITH_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,

    /// When set, `/v1/*` needs `Authorization: Bearer <token>`.
    #[arg(long, env = "MOTIONSMITH_API_TOKEN", hide_env_values = true)]
    pub api_token: Option<String>,

    /// Most `/v1/*` requests handled at once; the excess gets 503 with
    /// Retry-After. 0 means no limit.
    #[arg(long, env = "MOTIONSMITH_CONCURRENCY_LIMIT", default_value_t = 256)]
    pub concurrency_limit: usize,

    /// Time in-flight requests get to finish after SIGTERM or SIGINT, in
    /// seconds.
    #[arg(long, env = "MOTIONSMITH_SHUTDOWN_GRACE_SECS", default_value_t = 30)]
    pub shutdown_grace_secs: u64,

    /// Folder of BVH files with a `labels.csv` (the layout of
    /// `bandai-namco-2/`): a gait model is trained from it at start-up and
    /// pinned in the cache (`GET /v1/models` lists it).
    #[arg(long, env = "MOTIONSMITH_PRELOAD")]
    pub preload: Option<std::path::PathBuf>,

    /// Log line format.
    #[arg(long, env = "MOTIONSMITH_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,

    /// Shared model store, `redis://host:port[/db]`: analyze and import
    /// write models there, and a model id this replica has not cached is
    /// looked up there before it is a 404. None by default (the in-memory
    /// cache alone).
    #[arg(long, env = "MOTIONSMITH_MODEL_STORE", value_parser = crate::store::check_url)]
    pub model_store: Option<String>,

    /// Bound on one call to the model store, in milliseconds; a store that
    /// does not answer in time is treated as a miss.
    #[arg(long, env = "MOTIONSMITH_MODEL_STORE_TIMEOUT_MS", default_value_t = crate::store::DEFAULT_TIMEOUT_MS)]
    pub model_store_timeout_ms: u64,

    /// Lifetime of models written to the model store, in seconds; 0 keeps
    /// them until deleted.
    #[arg(long, env = "MOTIONSMITH_MODEL_STORE_TTL_SECS", default_value_t = 0)]
    pub model_store_ttl_secs: u64,
}

impl Default for Config {
    /// The documented defaults, independent of the process environment.
    fn default() -> Self {
        Config {
            addr: SocketAddr::from(([0, 0, 0, 0], 8080)),
            body_limit: DEFAULT_BODY_LIMIT,
            clip_body_limit: DEFAULT_CLIP_BODY_LIMIT,
            max_model_bytes: DEFAULT_MAX_MODEL_BYTES,
            parser: ParserLimits::default(),
            request_timeout_secs: 60,
            cpu_budget_secs: 30.0,
            cache_models: 64,
            cache_bytes: 256 * 1024 * 1024,
            cors_origins: Vec::new(),
            api_token: None,
            concurrency_limit: 256,
            shutdown_grace_secs: 30,
            log_format: LogFormat::Text,
            preload: None,
            model_store: None,
            model_store_timeout_ms: crate::store::DEFAULT_TIMEOUT_MS,
            model_store_ttl_secs: 0,
        }
    }
}

impl Config {
    /// The parser limits these settings describe.
    pub fn bvh_limits(&self) -> BvhLimits {
        self.parser.limits()
    }

    /// The body limit of requests to `path`: [`Config::body_limit`] for the
    /// routes that take many clips or a model, the smaller
    /// [`Config::clip_body_limit`] for the others.
    pub fn body_limit_for(&self, path: &str) -> usize {
        const LARGE_BODIES: [&str; 4] = [
            "/v1/analyze",
            "/v1/models/import",
            "/v1/emphasize",
            "/v1/score",
        ];
        if LARGE_BODIES.contains(&path) {
            self.body_limit
        } else {
            self.clip_body_limit.min(self.body_limit)
        }
    }

    /// The request timeout as a [`Duration`].
    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs(self.request_timeout_secs)
    }

    /// The compute budget of one heavy computation; `None` when unlimited.
    pub fn cpu_budget(&self) -> Option<Duration> {
        Duration::try_from_secs_f64(self.cpu_budget_secs)
            .ok()
            .filter(|d| !d.is_zero())
    }

    /// The bound on one model store call.
    pub fn model_store_timeout(&self) -> Duration {
        Duration::from_millis(self.model_store_timeout_ms)
    }

    /// The lifetime of stored models; `None` when they do not expire.
    pub fn model_store_ttl(&self) -> Option<Duration> {
        Some(Duration::from_secs(self.model_store_ttl_secs)).filter(|d| !d.is_zero())
    }

    /// The shutdown grace period as a [`Duration`].
    pub fn shutdown_grace(&self) -> Duration {
        Duration::from_secs(self.shutdown_grace_secs)
    }
}
