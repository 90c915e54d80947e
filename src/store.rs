//! The optional shared model store behind the in-memory cache
//! (`--model-store redis://host:port[/db]`): exported models (the JSON of
//! `GET /v1/models/{id}/export`) kept in Redis under
//! [`KEY_PREFIX`]`<model id>`, so that every replica, and a replica after a
//! restart, can serve a model trained anywhere.
//!
//! The store only ever makes answers better, never worse: every call is
//! bounded by one timeout, and a store that is down, slow or holding junk is
//! logged, counted ([`StoreStats`], shown on `/metrics`) and treated as a
//! miss, so the service keeps serving from its cache and inline models. It
//! holds bytes only; decoding and validating a model is the caller's
//! (`crate::ops::models::decode_exported`).

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use redis::aio::{ConnectionManager, ConnectionManagerConfig};

/// Prefix of every key the service writes: `motionsmith:model:<id>`.
pub const KEY_PREFIX: &str = "motionsmith:model:";

/// Default bound on one store call (connecting included), milliseconds.
pub const DEFAULT_TIMEOUT_MS: u64 = 500;

/// Calls since the store was opened (for `/metrics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StoreStats {
    /// Lookups that found the model.
    pub hits: u64,
    /// Lookups that answered "no such key".
    pub misses: u64,
    /// Calls that failed: unreachable, timed out, refused.
    pub errors: u64,
}

/// A Redis connection shared by the whole service (cheap to clone inside;
/// reconnects on its own after the server comes back).
pub struct ModelStore {
    connection: ConnectionManager,
    /// Where the store is, without credentials (for logs).
    address: String,
    timeout: Duration,
    /// Lifetime of written models; `None`: kept until deleted.
    ttl: Option<Duration>,
    hits: AtomicU64,
    misses: AtomicU64,
    errors: AtomicU64,
}

/// Checks a store URL as a command-line value: `redis://host:port[/db]`
/// (or `rediss://`, `redis+unix://`, as the `redis` crate reads them).
pub fn check_url(url: &str) -> Result<String, String> {
    redis::Client::open(url)
        .map(|_| url.to_string())
        .map_err(|e| format!("not a Redis URL ({e}); expected redis://host:port[/db]"))
}

impl ModelStore {
    /// A store at `url`, connected lazily (the first call connects, so a
    /// store that is down at start-up delays nothing). Every call is bounded
    /// by `timeout`; written models expire after `ttl` when one is given.
    /// Needs a tokio runtime (the connection's background task runs on it).
    pub fn open(url: &str, timeout: Duration, ttl: Option<Duration>) -> Result<Self, String> {
        let client = redis::Client::open(url).map_err(|e| e.to_string())?;
        let info = client.get_connection_info();
        let address = info.addr().to_string();
        let config = ConnectionManagerConfig::new()
            .set_connection_timeout(Some(timeout))
            .set_response_timeout(Some(timeout))
            // Reconnection is retried on the next call that fails; a long
            // retry loop inside one call would only outlast its timeout.
            .set_number_of_retries(1);
        let connection =
            ConnectionManager::new_lazy_with_config(client, config).map_err(|e| e.to_string())?;
        Ok(ModelStore {
            connection,
            address,
            timeout,
            ttl,
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
            errors: AtomicU64::new(0),
        })
    }

    /// Where the store is (host and port, or socket path), for logs.
    pub fn address(&self) -> &str {
        &self.address
    }

    /// The exported model stored under `id`; `None` when there is none or
    /// the store cannot answer in time (logged and counted).
    pub async fn get(&self, id: &str) -> Option<Vec<u8>> {
        let mut cmd = redis::cmd("GET");
        cmd.arg(key(id));
        match self.run::<Option<Vec<u8>>>("get", id, cmd).await {
            Some(Some(bytes)) => {
                self.hits.fetch_add(1, Ordering::Relaxed);
                Some(bytes)
            }
            Some(None) => {
                self.misses.fetch_add(1, Ordering::Relaxed);
                None
            }
            None => None,
        }
    }

    /// Stores an exported model under `id` (ids are content hashes, so a
    /// second write of an id writes the same bytes). Whether it was stored.
    pub async fn put(&self, id: &str, exported: &[u8]) -> bool {
        let mut cmd = redis::cmd("SET");
        cmd.arg(key(id)).arg(exported);
        if let Some(ttl) = self.ttl {
            cmd.arg("EX").arg(ttl.as_secs().max(1));
        }
        self.run::<()>("put", id, cmd).await.is_some()
    }

    /// Deletes the model stored under `id`: `Some(true)` when there was
    /// one, `Some(false)` when not, `None` when the store did not answer.
    pub async fn delete(&self, id: &str) -> Option<bool> {
        let mut cmd = redis::cmd("DEL");
        cmd.arg(key(id));
        self.run::<usize>("delete", id, cmd).await.map(|n| n > 0)
    }

    /// Lookups and failures so far.
    pub fn stats(&self) -> StoreStats {
        StoreStats {
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            errors: self.errors.load(Ordering::Relaxed),
        }
    }

    /// Runs one command within the timeout; a failure is logged, counted
    /// and `None`.
    async fn run<T: redis::FromRedisValue>(
        &self,
        what: &'static str,
        id: &str,
        cmd: redis::Cmd,
    ) -> Option<T> {
        let mut connection = self.connection.clone();
        let outcome =
            tokio::time::timeout(self.timeout, cmd.query_async::<T>(&mut connection)).await;
        let error = match outcome {
            Ok(Ok(value)) => return Some(value),
            Ok(Err(e)) => e.to_string(),
            Err(_) => format!("no answer within {} ms", self.timeout.as_millis()),
        };
        self.errors.fetch_add(1, Ordering::Relaxed);
        tracing::warn!(
            store = %self.address,
            operation = what,
            model_id = %id.chars().take(80).collect::<String>(),
            error = %error,
            "model store call failed; serving without it"
        );
        None
    }
}

fn key(id: &str) -> String {
    format!("{KEY_PREFIX}{id}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_are_checked_before_the_service_starts() {
        assert!(check_url("redis://127.0.0.1:6379/2").is_ok());
        assert!(check_url("http://127.0.0.1:6379").is_err());
        assert!(check_url("not a url").is_err());
    }

    #[tokio::test]
    async fn a_store_that_never_answers_is_a_counted_miss_after_the_timeout() {
        // Accepts connections (the kernel's backlog) and never says a word.
        let silent = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let url = format!("redis://{}", silent.local_addr().expect("addr"));
        let store = ModelStore::open(&url, Duration::from_millis(200), None).expect("url");
        let started = std::time::Instant::now();
        assert_eq!(store.get("abc").await, None);
        let waited = started.elapsed();
        assert!(waited >= Duration::from_millis(150), "{waited:?}");
        assert!(waited < Duration::from_secs(2), "{waited:?}");
        assert_eq!(store.stats().errors, 1);
    }

    #[tokio::test]
    async fn a_store_nobody_listens_on_is_a_counted_miss_within_the_timeout() {
        // Port 9 (discard) on loopback: nothing listens, the connect is refused.
        let store =
            ModelStore::open("redis://127.0.0.1:9", Duration::from_millis(300), None).expect("url");
        let started = std::time::Instant::now();
        assert_eq!(store.get("abc").await, None);
        assert!(!store.put("abc", b"{}").await);
        assert_eq!(store.delete("abc").await, None);
        assert!(started.elapsed() < Duration::from_secs(3));
        assert_eq!(
            store.stats(),
            StoreStats {
                hits: 0,
                misses: 0,
                errors: 3
            }
        );
    }
}
