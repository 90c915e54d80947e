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

/// Default memory budget without a known memory limit: 1 GiB.
pub const DEFAULT_MEMORY_BUDGET: u64 = 1 << 30;
/// Share of the memory limit the default budget takes, percent: the rest is
/// the process's own (binary, runtime, allocator slack, answers being sent).
pub const MEMORY_BUDGET_PERCENT: u64 = 60;
/// Default longest wait for room in the memory budget, seconds.
pub const DEFAULT_MEMORY_WAIT_SECS: f64 = 5.0;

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

    /// Memory the `/v1/*` requests in flight and the model cache may use
    /// together, in bytes (`1073741824`, or with a binary suffix: `1GiB`,
    /// `512MiB`); 0 turns the budget off. Default: 60% of the memory limit
    /// (`--memory-limit`, else the cgroup's), else 1 GiB.
    #[arg(long, env = "MOTIONSMITH_MEMORY_BUDGET", value_parser = parse_bytes)]
    pub memory_budget: Option<u64>,

    /// The process's memory limit, in bytes (suffixes as for
    /// `--memory-budget`), from which the default budget is taken; default:
    /// the cgroup's `memory.max` (v2) or `memory.limit_in_bytes` (v1).
    #[arg(long, env = "MOTIONSMITH_MEMORY_LIMIT", value_parser = parse_bytes)]
    pub memory_limit: Option<u64>,

    /// Longest a request waits for room in the memory budget before it is
    /// answered 503 with Retry-After, in seconds (fractions allowed).
    #[arg(long, env = "MOTIONSMITH_MEMORY_WAIT_SECS", default_value_t = DEFAULT_MEMORY_WAIT_SECS)]
    pub memory_wait_secs: f64,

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
            memory_budget: None,
            memory_limit: None,
            memory_wait_secs: DEFAULT_MEMORY_WAIT_SECS,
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

    /// The longest wait for room in the memory budget (zero when the
    /// setting is negative or not a number).
    pub fn memory_wait(&self) -> Duration {
        Duration::try_from_secs_f64(self.memory_wait_secs).unwrap_or(Duration::ZERO)
    }

    /// The memory budget and where it came from, reading the cgroup's
    /// limit when neither `--memory-budget` nor `--memory-limit` is given.
    pub fn memory_budget(&self) -> MemoryBudgetSetting {
        let cgroup = if self.memory_budget.is_none() && self.memory_limit.is_none() {
            read_cgroup_memory_limit()
        } else {
            None
        };
        resolve_memory_budget(self.memory_budget, self.memory_limit, cgroup)
    }
}

/// The memory budget in bytes (0: none) and what it was taken from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryBudgetSetting {
    pub bytes: u64,
    pub origin: BudgetOrigin,
}

/// Where the memory budget came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BudgetOrigin {
    /// `--memory-budget`.
    Flag,
    /// [`MEMORY_BUDGET_PERCENT`] of `--memory-limit` (bytes).
    LimitFlag(u64),
    /// [`MEMORY_BUDGET_PERCENT`] of the cgroup's memory limit (bytes).
    Cgroup(u64),
    /// [`DEFAULT_MEMORY_BUDGET`]: no memory limit known.
    Default,
}

impl std::fmt::Display for BudgetOrigin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BudgetOrigin::Flag => f.write_str("--memory-budget"),
            BudgetOrigin::LimitFlag(l) => {
                write!(f, "{MEMORY_BUDGET_PERCENT}% of --memory-limit {l}")
            }
            BudgetOrigin::Cgroup(l) => {
                write!(f, "{MEMORY_BUDGET_PERCENT}% of the cgroup memory limit {l}")
            }
            BudgetOrigin::Default => f.write_str("default: no memory limit found"),
        }
    }
}

/// The budget from the explicit budget, else a share of the explicit
/// limit, else a share of the cgroup's limit, else the 1 GiB default.
pub fn resolve_memory_budget(
    budget: Option<u64>,
    limit: Option<u64>,
    cgroup_limit: Option<u64>,
) -> MemoryBudgetSetting {
    let share = |limit: u64| (u128::from(limit) * u128::from(MEMORY_BUDGET_PERCENT) / 100) as u64;
    let (bytes, origin) = match (budget, limit, cgroup_limit) {
        (Some(b), _, _) => (b, BudgetOrigin::Flag),
        (None, Some(l), _) => (share(l), BudgetOrigin::LimitFlag(l)),
        (None, None, Some(l)) => (share(l), BudgetOrigin::Cgroup(l)),
        (None, None, None) => (DEFAULT_MEMORY_BUDGET, BudgetOrigin::Default),
    };
    MemoryBudgetSetting { bytes, origin }
}

/// A byte count: plain digits, or digits with a binary suffix `KiB`, `MiB`,
/// `GiB` or `TiB` (case-insensitive, a space allowed before it).
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let text = text.trim();
    let digits_end = text
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(text.len());
    let (digits, suffix) = text.split_at(digits_end);
    let number: u64 = digits.parse().map_err(|_| {
        format!("`{text}` is not a byte count (digits, optionally KiB/MiB/GiB/TiB)")
    })?;
    let shift = match suffix.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "kib" => 10,
        "mib" => 20,
        "gib" => 30,
        "tib" => 40,
        other => {
            return Err(format!(
                "unknown byte suffix `{other}`: use KiB, MiB, GiB or TiB"
            ));
        }
    };
    number
        .checked_mul(1 << shift)
        .ok_or_else(|| format!("`{text}` is more bytes than fit in 64 bits"))
}

/// Limits at or above this are "no limit": cgroup v1 writes the largest
/// page-aligned i64 (9223372036854771712) when none is set.
const UNLIMITED_FROM: u64 = 1 << 62;

/// The limit in a cgroup memory file's contents (v2 `memory.max`: bytes or
/// `max`; v1 `memory.limit_in_bytes`: bytes, a huge value for none).
/// `None` for no limit and for anything unreadable.
pub fn parse_cgroup_memory_limit(contents: &str) -> Option<u64> {
    let value = contents.trim();
    if value == "max" {
        return None;
    }
    value
        .parse::<u64>()
        .ok()
        .filter(|&v| v > 0 && v < UNLIMITED_FROM)
}

/// The process's cgroup paths in `/proc/self/cgroup`'s contents: the v2
/// path (the `0::` line) and the v1 memory controller's path.
pub fn cgroup_paths(proc_self_cgroup: &str) -> (Option<&str>, Option<&str>) {
    let mut v2 = None;
    let mut v1 = None;
    for line in proc_self_cgroup.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(_id), Some(controllers), Some(path)) = (parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        if controllers.is_empty() {
            v2 = Some(path);
        } else if controllers.split(',').any(|c| c == "memory") {
            v1 = Some(path);
        }
    }
    (v2, v1)
}

/// The memory limit of this process's cgroup (I/O: reads
/// `/proc/self/cgroup` and the cgroup files). The process's own cgroup is
/// tried first, then the mount's root (what a container with its own cgroup
/// namespace sees as its cgroup); v2 before v1.
pub fn read_cgroup_memory_limit() -> Option<u64> {
    let own = std::fs::read_to_string("/proc/self/cgroup").unwrap_or_default();
    let (v2, v1) = cgroup_paths(&own);
    let read = |file: String| std::fs::read_to_string(file).ok();
    let mut candidates = Vec::new();
    if let Some(path) = v2 {
        candidates.push(format!(
            "/sys/fs/cgroup{}/memory.max",
            path.trim_end_matches('/')
        ));
    }
    candidates.push("/sys/fs/cgroup/memory.max".to_string());
    if let Some(path) = v1 {
        candidates.push(format!(
            "/sys/fs/cgroup/memory{}/memory.limit_in_bytes",
            path.trim_end_matches('/')
        ));
    }
    candidates.push("/sys/fs/cgroup/memory/memory.limit_in_bytes".to_string());
    candidates
        .into_iter()
        .filter_map(read)
        .find_map(|contents| parse_cgroup_memory_limit(&contents))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cgroup_v2_files_give_their_limit_and_max_means_none() {
        assert_eq!(
            parse_cgroup_memory_limit("1610612736\n"),
            Some(1_610_612_736)
        );
        assert_eq!(parse_cgroup_memory_limit("max\n"), None);
    }

    #[test]
    fn cgroup_v1_files_give_their_limit_and_the_huge_default_means_none() {
        assert_eq!(parse_cgroup_memory_limit("536870912\n"), Some(536_870_912));
        assert_eq!(parse_cgroup_memory_limit("9223372036854771712\n"), None);
    }

    #[test]
    fn garbage_in_a_cgroup_file_is_no_limit() {
        for garbage in ["", "\n", "-1", "0", "12 MB", "unlimited", "1e9"] {
            assert_eq!(parse_cgroup_memory_limit(garbage), None, "{garbage:?}");
        }
    }

    #[test]
    fn proc_self_cgroup_names_the_v2_and_the_v1_memory_paths() {
        let hybrid = "12:cpu,cpuacct:/\n4:memory:/process_api/17a\n0::/user.slice/app\n";
        assert_eq!(
            cgroup_paths(hybrid),
            (Some("/user.slice/app"), Some("/process_api/17a"))
        );
        assert_eq!(cgroup_paths("0::/\n"), (Some("/"), None));
        assert_eq!(
            cgroup_paths("3:memory,hugetlb:/k8s/pod1\n"),
            (None, Some("/k8s/pod1"))
        );
        assert_eq!(cgroup_paths("garbage\n::\n"), (Some(""), None));
    }

    #[test]
    fn the_budget_is_the_flag_else_sixty_percent_of_a_limit_else_one_gib() {
        let gib = 1u64 << 30;
        assert_eq!(
            resolve_memory_budget(Some(5), Some(gib), Some(gib)),
            MemoryBudgetSetting {
                bytes: 5,
                origin: BudgetOrigin::Flag
            }
        );
        let from_flag = resolve_memory_budget(None, Some(1000), Some(gib));
        assert_eq!(
            from_flag,
            MemoryBudgetSetting {
                bytes: 600,
                origin: BudgetOrigin::LimitFlag(1000)
            }
        );
        let pod = 1536 * (1u64 << 20);
        let from_cgroup = resolve_memory_budget(None, None, Some(pod));
        assert_eq!(from_cgroup.bytes, 966_367_641);
        assert_eq!(from_cgroup.origin, BudgetOrigin::Cgroup(pod));
        assert_eq!(resolve_memory_budget(None, None, None).bytes, gib);
        assert_eq!(
            resolve_memory_budget(None, Some(u64::MAX), None).bytes,
            u64::MAX / 100 * 60 + 9
        );
    }

    #[test]
    fn byte_counts_take_plain_digits_and_binary_suffixes() {
        assert_eq!(parse_bytes("1073741824"), Ok(1 << 30));
        assert_eq!(parse_bytes("1GiB"), Ok(1 << 30));
        assert_eq!(parse_bytes("512 mib"), Ok(512 << 20));
        assert_eq!(parse_bytes("64KiB"), Ok(64 << 10));
        assert_eq!(parse_bytes("2TiB"), Ok(2 << 40));
        assert_eq!(parse_bytes("0"), Ok(0));
        for bad in ["", "GiB", "1.5GiB", "1GB", "-1", "1 G", "99999999999TiB"] {
            assert!(parse_bytes(bad).is_err(), "{bad:?}");
        }
    }
}
