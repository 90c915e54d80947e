//! Gait models as files and cache entries: the domain-error mapping of
//! training and emphasis, validation of exported models, export and import,
//! resolving the model a request names, and training the `--preload`
//! model from a folder.

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use utoipa::ToSchema;

use super::labels;
use super::problem::Problem;
use crate::cache::{CacheError, ModelCache};
use crate::domain::bvh::{self, BvhLimits};
use crate::domain::gait::{
    self, EmphasisError, FeatureParams, GaitModel, TrainingClip, TrainingError, TrainingOptions,
};
use crate::domain::interrupt::Never;

/// How to give a model attributes, for the messages about a model that
/// lacks one.
pub const HOW_TO_LABEL: &str =
    "train it with labels (a labels.csv beside or above the clips, or `labels` on each motion)";

impl From<TrainingError> for Problem {
    fn from(e: TrainingError) -> Self {
        if let TrainingError::Interrupted(stopped) = e {
            return stopped.into();
        }
        let slug = match &e {
            TrainingError::Cycle { .. } => "analyze/no-cycle",
            TrainingError::BadModel { .. } => "models/invalid",
            _ => "analyze/unusable-input",
        };
        Problem::unprocessable(e.to_string()).with_type(slug)
    }
}

impl From<EmphasisError> for Problem {
    fn from(e: EmphasisError) -> Self {
        match e {
            EmphasisError::Training(t) => t.into(),
            EmphasisError::UnknownAttribute { attribute, known } => {
                Problem::unprocessable(unknown_attribute(&attribute, &known))
                    .with_type("emphasize/invalid")
            }
            other => Problem::unprocessable(other.to_string()).with_type("emphasize/invalid"),
        }
    }
}

impl From<CacheError> for Problem {
    fn from(e: CacheError) -> Self {
        match e {
            CacheError::Pinned { .. } => {
                Problem::unprocessable(e.to_string()).with_type("models/pinned")
            }
            other => Problem::too_large(other.to_string()).with_type("models/cache-budget"),
        }
    }
}

/// The message for an attribute the model lacks: the attributes it has
/// (`known`, comma separated, as the domain lists them) and how to add one.
fn unknown_attribute(attribute: &str, known: &str) -> String {
    if known.is_empty() {
        format!(
            "the model has no attribute `{attribute}`; it has no attributes at all: {HOW_TO_LABEL}"
        )
    } else {
        format!(
            "the model has no attribute `{attribute}`; it has: {known} (to add `{attribute}`, \
             {HOW_TO_LABEL} with an `{attribute}` column)"
        )
    }
}

/// Trains a model from a folder of BVH files (the files directly in `dir`,
/// or in its `walk/` folder as in the Bandai Namco set), labelled by the
/// table [`labels::find_for_folder`] finds, and pins it. Returns its id, or
/// why it failed (for the log).
pub fn preload(cache: &ModelCache, dir: &Path, limits: &BvhLimits) -> Result<String, String> {
    let folder = if dir.join("walk").is_dir() {
        dir.join("walk")
    } else {
        dir.to_path_buf()
    };
    let table_file = labels::find_for_folder(&folder);
    let table = match &table_file {
        Some(path) => {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            labels::parse_table(&text).map_err(|e| format!("{}: {}", path.display(), e.detail))?
        }
        None => labels::LabelTable::new(),
    };
    let files =
        labels::clips_in_folder(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let mut clips = Vec::with_capacity(files.len());
    for path in &files {
        let name = labels::file_name(path);
        let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
        let bvh = bvh::parse(&text, limits).map_err(|e| format!("{name}: {e}"))?;
        let mut labels = table_file
            .as_deref()
            .and_then(|t| labels::row_for(&table, t, path))
            .cloned()
            .unwrap_or_default();
        // `content` names the action of the whole folder: no contrast to learn.
        labels.remove("content");
        clips.push(TrainingClip { name, bvh, labels });
    }
    let options = TrainingOptions::default();
    let id = gait::model_id(&clips, &options);
    let model = gait::train(&clips, &options, &FeatureParams::default(), &Never)
        .map_err(|e| e.to_string())?;
    cache.pin(&id, Arc::new(model)).map_err(|e| e.to_string())?;
    Ok(id)
}

/// An exported model from its JSON bytes (an import body, a model file),
/// checked for consistency.
pub fn decode_exported(bytes: &[u8]) -> Result<GaitModel, Problem> {
    let model: GaitModel = serde_json::from_slice(bytes).map_err(|e| {
        Problem::unprocessable(format!("not an exported model: {e}")).with_type("models/invalid")
    })?;
    model.validate()?;
    Ok(model)
}

/// The id of an imported model: a hash of its canonical JSON.
pub fn imported_id(model: &GaitModel) -> Result<String, Problem> {
    let canonical = serde_json::to_vec(model).map_err(Problem::internal)?;
    let digest = Sha256::digest(&canonical);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// The model a request names: a cached `model_id`, or an inline exported
/// `model` (checked for consistency) of at most `max_model_bytes` bytes of
/// estimated memory.
pub fn resolve(
    cache: &ModelCache,
    max_model_bytes: usize,
    model_id: Option<&str>,
    inline: Option<GaitModel>,
) -> Result<Arc<GaitModel>, Problem> {
    match (model_id, inline) {
        (_, Some(model)) => {
            let bytes = crate::cache::model_bytes(&model);
            if bytes > max_model_bytes {
                return Err(Problem::too_large(format!(
                    "the inline model needs about {bytes} bytes; at most {max_model_bytes} are accepted \
                     (train it here with analyze and name it by model_id instead)"
                ))
                .with_type("models/too-large")
                .in_field("model"));
            }
            validated(model)
        }
        (Some(id), None) => cache.get(id).ok_or_else(|| unknown(id)),
        (None, None) => {
            Err(Problem::bad_request("give `model_id` or an exported `model`").in_field("model_id"))
        }
    }
}

/// An exported model given inline, checked for consistency.
pub fn validated(model: GaitModel) -> Result<Arc<GaitModel>, Problem> {
    model.validate()?;
    Ok(Arc::new(model))
}

/// The bytes of `GET /v1/models/{id}/export` (and of `motionsmith analyze`).
pub fn export_bytes(model: &GaitModel) -> Result<Vec<u8>, Problem> {
    serde_json::to_vec(model).map_err(Problem::internal)
}

/// The 404 of a model id the cache does not hold.
pub fn unknown(id: &str) -> Problem {
    Problem::not_found(format!(
        "no model `{}` in this replica's cache: analyze again (same request, same id) or pass the exported `model` inline",
        id.chars().take(80).collect::<String>()
    ))
    .with_type("models/unknown")
}

/// What the cache holds, most useful first (pinned, then most recently
/// used).
pub fn list(cache: &ModelCache) -> ModelList {
    let models = cache
        .list()
        .into_iter()
        .filter_map(|c| {
            let m = cache.peek(&c.id)?;
            Some(ModelListItem {
                model_id: c.id,
                bytes: c.bytes,
                pinned: c.pinned,
                motions: m.clip_names.len(),
                frames: m.frames,
                components: m.pca.n_components(),
                features: m.features.iter().map(|f| f.attribute.clone()).collect(),
            })
        })
        .collect();
    let (_, bytes) = cache.usage();
    ModelList {
        models,
        bytes,
        max_models: cache.max_models(),
        max_bytes: cache.max_bytes(),
    }
}

/// One cached model.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ModelListItem {
    pub model_id: String,
    /// Estimated memory, bytes.
    pub bytes: usize,
    /// Preloaded at start-up: never evicted, cannot be deleted.
    pub pinned: bool,
    /// Training clips.
    pub motions: usize,
    /// Frames per normalised cycle.
    pub frames: usize,
    pub components: usize,
    /// Attributes with a feature axis.
    pub features: Vec<String>,
}

/// The cache's content and budgets.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ModelList {
    pub models: Vec<ModelListItem>,
    pub bytes: usize,
    pub max_models: usize,
    pub max_bytes: usize,
}

/// The answer of an import.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ImportResponse {
    pub model_id: String,
}
