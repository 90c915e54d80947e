//! The in-memory cache of trained gait models: bounded by a number of
//! models and a byte budget, strict least-recently-used eviction, and pinned
//! entries (models preloaded at start-up) that are never evicted.
//!
//! This is the one piece of shared mutable state of the service; it lives
//! outside `domain` because it holds a lock. The lock is never held across
//! an `.await` (every method is synchronous and short).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use lru::LruCache;

use crate::domain::gait::GaitModel;

/// A cached model and what it costs.
#[derive(Debug, Clone)]
struct Entry {
    model: Arc<GaitModel>,
    bytes: usize,
}

/// One line of the cache listing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CachedModel {
    pub id: String,
    /// Estimated memory of the model, bytes.
    pub bytes: usize,
    pub pinned: bool,
}

/// Why a model was not stored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CacheError {
    #[error("the model needs about {bytes} bytes; the cache holds at most {budget} bytes")]
    TooLarge { bytes: usize, budget: usize },
    #[error("the cache holds at most {max_models} models and cannot evict pinned ones")]
    Full { max_models: usize },
    #[error("model `{id}` is preloaded (pinned) and cannot be deleted")]
    Pinned { id: String },
}

struct Inner {
    /// Evictable models, most recently used first.
    lru: LruCache<String, Entry>,
    pinned: BTreeMap<String, Entry>,
    bytes: usize,
}

/// Lookup and eviction counts since the cache was built (for `/metrics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CacheStats {
    /// [`ModelCache::get`] calls that found the model.
    pub hits: u64,
    /// [`ModelCache::get`] calls that did not.
    pub misses: u64,
    /// Models dropped to make room for another.
    pub evictions: u64,
}

/// Thread-safe model cache (share it behind an `Arc`).
pub struct ModelCache {
    max_models: usize,
    max_bytes: usize,
    inner: Mutex<Inner>,
    // Outside the lock: read by the metrics endpoint without contention.
    hits: AtomicU64,
    misses: AtomicU64,
    evictions: AtomicU64,
}

impl ModelCache {
    /// A cache of at most `max_models` models and `max_bytes` bytes.
    pub fn new(max_models: usize, max_bytes: usize) -> Self {
        ModelCache {
            max_models,
            max_bytes,
            inner: Mutex::new(Inner {
                lru: LruCache::unbounded(),
                pinned: BTreeMap::new(),
                bytes: 0,
            }),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
            evictions: AtomicU64::new(0),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic while holding the lock cannot leave the maps half-updated
        // in a way that matters more than losing the cache; keep serving.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stores a model (or refreshes it), evicting least recently used
    /// models until both budgets hold. Returns the evicted ids.
    pub fn insert(&self, id: &str, model: Arc<GaitModel>) -> Result<Vec<String>, CacheError> {
        self.store(id, model, false)
    }

    /// Stores a model that is never evicted (a preloaded model).
    pub fn pin(&self, id: &str, model: Arc<GaitModel>) -> Result<Vec<String>, CacheError> {
        self.store(id, model, true)
    }

    fn store(
        &self,
        id: &str,
        model: Arc<GaitModel>,
        pinned: bool,
    ) -> Result<Vec<String>, CacheError> {
        let bytes = model_bytes(&model);
        let mut inner = self.lock();
        // Ids are content hashes: a cached id already holds this model.
        if inner.pinned.contains_key(id) {
            return Ok(Vec::new());
        }
        if !pinned && inner.lru.get(id).is_some() {
            return Ok(Vec::new());
        }
        if let Some(old) = inner.lru.pop(id) {
            inner.bytes -= old.bytes;
        }
        let pinned_bytes: usize = inner.pinned.values().map(|e| e.bytes).sum();
        if bytes + pinned_bytes > self.max_bytes {
            return Err(CacheError::TooLarge {
                bytes,
                budget: self.max_bytes.saturating_sub(pinned_bytes),
            });
        }
        if inner.pinned.len() + 1 > self.max_models {
            return Err(CacheError::Full {
                max_models: self.max_models,
            });
        }
        let mut evicted = Vec::new();
        while inner.bytes + bytes > self.max_bytes
            || inner.pinned.len() + inner.lru.len() + 1 > self.max_models
        {
            match inner.lru.pop_lru() {
                Some((old_id, old)) => {
                    inner.bytes -= old.bytes;
                    evicted.push(old_id);
                }
                None => break,
            }
        }
        inner.bytes += bytes;
        self.evictions
            .fetch_add(evicted.len() as u64, Ordering::Relaxed);
        let entry = Entry { model, bytes };
        if pinned {
            inner.pinned.insert(id.to_string(), entry);
        } else {
            inner.lru.put(id.to_string(), entry);
        }
        Ok(evicted)
    }

    /// The model with this id, marking it most recently used.
    pub fn get(&self, id: &str) -> Option<Arc<GaitModel>> {
        let found = {
            let mut inner = self.lock();
            match inner.pinned.get(id) {
                Some(e) => Some(e.model.clone()),
                None => inner.lru.get(id).map(|e| e.model.clone()),
            }
        };
        let counter = if found.is_some() {
            &self.hits
        } else {
            &self.misses
        };
        counter.fetch_add(1, Ordering::Relaxed);
        found
    }

    /// Hits, misses and evictions so far (listings via `peek`, `contains`
    /// and `list` are not lookups and are not counted).
    pub fn stats(&self) -> CacheStats {
        CacheStats {
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            evictions: self.evictions.load(Ordering::Relaxed),
        }
    }

    /// The model with this id, leaving the LRU order alone (for listings).
    pub fn peek(&self, id: &str) -> Option<Arc<GaitModel>> {
        let inner = self.lock();
        inner
            .pinned
            .get(id)
            .or_else(|| inner.lru.peek(id))
            .map(|e| e.model.clone())
    }

    /// Whether the id is cached (does not change the LRU order).
    pub fn contains(&self, id: &str) -> bool {
        let inner = self.lock();
        inner.pinned.contains_key(id) || inner.lru.contains(id)
    }

    /// Removes a model; `Ok(false)` when it was not cached.
    pub fn remove(&self, id: &str) -> Result<bool, CacheError> {
        let mut inner = self.lock();
        if inner.pinned.contains_key(id) {
            return Err(CacheError::Pinned { id: id.to_string() });
        }
        match inner.lru.pop(id) {
            Some(e) => {
                inner.bytes -= e.bytes;
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// Every cached model: pinned ones first (by id), then most recently
    /// used first.
    pub fn list(&self) -> Vec<CachedModel> {
        let inner = self.lock();
        let pinned = inner.pinned.iter().map(|(id, e)| CachedModel {
            id: id.clone(),
            bytes: e.bytes,
            pinned: true,
        });
        let rest = inner.lru.iter().map(|(id, e)| CachedModel {
            id: id.clone(),
            bytes: e.bytes,
            pinned: false,
        });
        pinned.chain(rest).collect()
    }

    /// Number of models and bytes in use.
    pub fn usage(&self) -> (usize, usize) {
        let inner = self.lock();
        (inner.pinned.len() + inner.lru.len(), inner.bytes)
    }

    pub fn max_bytes(&self) -> usize {
        self.max_bytes
    }

    pub fn max_models(&self) -> usize {
        self.max_models
    }
}

/// Estimated heap memory of a model, bytes: its numbers, texts and the
/// vectors holding them.
pub fn model_bytes(m: &GaitModel) -> usize {
    const F: usize = std::mem::size_of::<f64>();
    const VEC: usize = std::mem::size_of::<Vec<f64>>();
    let vecs = |v: &[Vec<f64>]| v.iter().map(|x| x.len() * F + VEC).sum::<usize>();
    let pca = &m.pca;
    let numbers = pca.mean.len()
        + pca.singular_values_squared.len() * 3
        + m.mean_vector.len()
        + m.speed.durations_s.len();
    let features: usize = m
        .features
        .iter()
        .map(|f| {
            let seps: usize = f
                .separation
                .iter()
                .map(|s| 64 + s.group_means.keys().map(|k| k.len() + 48).sum::<usize>())
                .sum();
            let axes: usize = f
                .axes
                .iter()
                .map(|a| {
                    a.direction.len() * F
                        + 128
                        + a.group_means.keys().map(|k| k.len() + 48).sum::<usize>()
                })
                .sum();
            seps + axes + f.attribute.len() + 128
        })
        .sum();
    let texts: usize = m.reference_bvh.len()
        + m.clip_names.iter().map(|n| n.len() + 24).sum::<usize>()
        + m.clip_labels
            .iter()
            .flat_map(|l| l.iter().map(|(k, v)| k.len() + v.len() + 64))
            .sum::<usize>()
        + m.variables
            .iter()
            .map(|v| v.joint.len() + v.axis.len() + 48)
            .sum::<usize>()
        + m.joints.iter().map(|j| j.joint.len() + 96).sum::<usize>();
    std::mem::size_of::<GaitModel>()
        + numbers * F
        + vecs(&pca.components)
        + vecs(&pca.scores)
        + features
        + texts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::gait::FeatureParams;
    use crate::domain::gait::tests::synthetic_set;
    use crate::domain::gait::{TrainingOptions, train};
    use crate::domain::interrupt::Never;

    fn models(n: usize) -> Vec<Arc<GaitModel>> {
        let clips = synthetic_set();
        (0..n)
            .map(|i| {
                let options = TrainingOptions {
                    components: Some(2 + i),
                    ..TrainingOptions::default()
                };
                Arc::new(
                    train(&clips[..8], &options, &FeatureParams::default(), &Never).expect("train"),
                )
            })
            .collect()
    }

    #[test]
    fn a_cache_over_its_byte_budget_evicts_the_least_recently_used_model() {
        let m = models(3);
        let sizes: Vec<usize> = m.iter().map(|x| model_bytes(x)).collect();
        // Room for the first two, not for all three.
        let cache = ModelCache::new(10, sizes[0] + sizes[1] + sizes[2] - 1);
        assert!(cache.insert("a", m[0].clone()).expect("a").is_empty());
        assert!(cache.insert("b", m[1].clone()).expect("b").is_empty());
        // Touch "a": "b" becomes the least recently used.
        assert!(cache.get("a").is_some());
        let evicted = cache.insert("c", m[2].clone()).expect("c");
        assert_eq!(evicted, vec!["b".to_string()]);
        assert!(cache.contains("a") && cache.contains("c") && !cache.contains("b"));
        assert!(cache.get("b").is_none());
        assert_eq!(
            cache.stats(),
            CacheStats {
                hits: 1,
                misses: 1,
                evictions: 1
            }
        );
        let (count, bytes) = cache.usage();
        assert_eq!(count, 2);
        assert_eq!(bytes, sizes[0] + sizes[2]);
        assert!(bytes <= cache.max_bytes());
    }

    #[test]
    fn the_model_count_bound_evicts_in_lru_order_and_pinned_models_stay() {
        let m = models(3);
        let cache = ModelCache::new(2, usize::MAX);
        cache.pin("pinned", m[0].clone()).expect("pin");
        cache.insert("x", m[1].clone()).expect("x");
        let evicted = cache.insert("y", m[2].clone()).expect("y");
        assert_eq!(evicted, vec!["x".to_string()]);
        assert!(cache.get("pinned").is_some());
        assert_eq!(
            cache.remove("pinned"),
            Err(CacheError::Pinned {
                id: "pinned".into()
            })
        );
        assert_eq!(cache.remove("y"), Ok(true));
        assert_eq!(cache.remove("y"), Ok(false));
        let listed = cache.list();
        assert_eq!(listed.len(), 1);
        assert!(listed[0].pinned);
    }

    #[test]
    fn a_model_larger_than_the_budget_is_refused_and_nothing_is_evicted() {
        let m = models(2);
        let small = model_bytes(&m[0]);
        let cache = ModelCache::new(10, small);
        cache.insert("a", m[0].clone()).expect("fits");
        let big = model_bytes(&m[1]);
        assert!(big > small);
        assert!(matches!(
            cache.insert("b", m[1].clone()),
            Err(CacheError::TooLarge { .. })
        ));
        assert!(cache.contains("a"));
        assert_eq!(cache.usage().1, small);
    }
}
