//! `POST /v1/analyze`: train a gait model (PCA features) from labelled
//! clips, cache it under a content-hash id and report the analysis.
//!
//! JSON: `{"motions": [{"name", "bvh", "labels": {attribute: group}}],
//! ...options}`. Multipart: one part per BVH file (named by its file name),
//! a `labels` part (CSV like `bandai-namco-2/labels.csv`, or JSON
//! `{file: {attribute: group}}`) and the options in the query string.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::Json;
use axum::extract::{FromRequest, Multipart, Query, Request, State};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::error::ApiError;
use super::input::{BodyKind, Budget, blocking, body_bytes, parse_clip};
use super::models::ModelProblems;
use crate::cache::ModelCache;
use crate::domain::bvh::BvhLimits;
use crate::domain::gait::FeatureParams;
use crate::domain::gait::{
    self, CycleMode, GaitModel, Representation, TrainingClip, TrainingOptions,
};
use crate::domain::interrupt::Interrupt;
use crate::domain::pca::Centering;

/// Most clips in one training request.
pub const MAX_MOTIONS: usize = 10_000;
/// Most components kept.
pub const MAX_COMPONENTS: usize = 200;
/// Most joint-axes listed per component.
const TOP_CHANNELS: usize = 8;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(analyze))
}

/// One training clip.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct MotionInput {
    /// A name for the clip (reported back with its scores).
    pub name: String,
    /// The clip as BVH text.
    pub bvh: String,
    /// Free-form attributes, e.g. `{"gender": "female", "age": "old"}`.
    #[serde(default)]
    pub labels: BTreeMap<String, String>,
}

// The domain's option enums cannot derive `ToSchema` (the domain knows no
// utoipa); these mirror their serde names so the OpenAPI document lists the
// accepted values instead of a free string. Never constructed.

/// How a training or scored clip is cut: `auto` extracts one cycle,
/// `whole` takes the clip as one cycle.
#[allow(dead_code)]
#[derive(ToSchema)]
#[schema(as = CycleMode, rename_all = "lowercase")]
pub enum CycleModeDoc {
    Auto,
    Whole,
}

/// PCA centring: `mean` (standard) or `none` (the paper's formulation).
#[allow(dead_code)]
#[derive(ToSchema)]
#[schema(as = Centering, rename_all = "lowercase")]
pub enum CenteringDoc {
    Mean,
    None,
}

/// Rotation coordinates of a training vector.
#[allow(dead_code)]
#[derive(ToSchema)]
#[schema(as = Representation, rename_all = "lowercase")]
pub enum RepresentationDoc {
    Euler,
    Rotvec,
}

/// Training options (JSON fields, or the query string of a multipart request).
#[derive(Debug, Clone, Default, Deserialize, IntoParams, ToSchema)]
#[into_params(parameter_in = Query)]
pub struct AnalyzeOptions {
    /// Frames per normalised cycle (default: the set's mean cycle length),
    /// 4 to 1000 (`training::MIN_FRAMES..=MAX_FRAMES`).
    #[param(minimum = 4, maximum = 1000)]
    #[schema(minimum = 4, maximum = 1000)]
    pub frames: Option<usize>,
    /// `mean` (default) or `none` (the paper's formulation).
    #[param(value_type = Option<CenteringDoc>)]
    #[schema(value_type = Option<CenteringDoc>)]
    pub centering: Option<Centering>,
    /// Components kept (default 16, at most 200: `MAX_COMPONENTS`).
    #[param(minimum = 1, maximum = 200)]
    #[schema(minimum = 1, maximum = 200)]
    pub components: Option<usize>,
    /// Joints to use, by name (default: all but the roots, toes and fingers).
    /// In the query string: comma separated.
    #[serde(default, deserialize_with = "comma_list")]
    pub joints: Option<Vec<String>>,
    /// `auto` (default: extract one cycle per clip) or `whole`.
    #[param(value_type = Option<CycleModeDoc>)]
    #[schema(value_type = Option<CycleModeDoc>)]
    pub cycle: Option<CycleMode>,
    /// `rotvec` (default: rotation vectors relative to each joint's mean
    /// rotation) or `euler` (branch-aligned Euler angles).
    #[param(value_type = Option<RepresentationDoc>)]
    #[schema(value_type = Option<RepresentationDoc>)]
    pub representation: Option<Representation>,
}

/// Accepts a JSON list or a comma separated string.
fn comma_list<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        List(Vec<String>),
        Text(String),
    }
    Ok(match Option::<Either>::deserialize(d)? {
        None => None,
        Some(Either::List(v)) => Some(v),
        Some(Either::Text(t)) => Some(
            t.split(',')
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .collect(),
        ),
    })
}

impl AnalyzeOptions {
    /// These options, each unset one taken from `fallback`.
    fn or(self, fallback: AnalyzeOptions) -> AnalyzeOptions {
        AnalyzeOptions {
            frames: self.frames.or(fallback.frames),
            centering: self.centering.or(fallback.centering),
            components: self.components.or(fallback.components),
            joints: self.joints.or(fallback.joints),
            cycle: self.cycle.or(fallback.cycle),
            representation: self.representation.or(fallback.representation),
        }
    }

    /// The domain's training options; 422 for an out-of-range `components`.
    pub fn training(&self) -> Result<TrainingOptions, ApiError> {
        if let Some(c) = self.components
            && (c == 0 || c > MAX_COMPONENTS)
        {
            return Err(ApiError::unprocessable(format!(
                "components must be in 1..={MAX_COMPONENTS}"
            ))
            .in_field("components"));
        }
        Ok(TrainingOptions {
            frames: self.frames,
            centering: self.centering.unwrap_or_default(),
            components: self.components,
            joints: self.joints.clone(),
            cycle: self.cycle.unwrap_or_default(),
            representation: self.representation.unwrap_or_default(),
        })
    }
}

/// The JSON request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct AnalyzeRequest {
    /// The training clips (fewer than 3 is a 422).
    #[schema(min_items = 3)]
    pub motions: Vec<MotionInput>,
    #[serde(flatten)]
    pub options: AnalyzeOptions,
}

/// How one component separates one attribute's groups.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SeparationOut {
    /// Two groups: AUC toward the attribute's `positive` group.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auc: Option<f64>,
    pub eta2: f64,
    pub group_means: BTreeMap<String, f64>,
}

/// A joint-axis and its share of a component (shares sum to 1).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ChannelShare {
    pub channel: String,
    pub share: f64,
}

/// One principal component (numbered from 1).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ComponentOut {
    pub index: usize,
    pub explained_variance_ratio: f64,
    /// The attribute this component separates best, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feature: Option<String>,
    pub separation: BTreeMap<String, SeparationOut>,
    /// The joint-axes that carry the component most (paper fig. 4).
    pub top_channels: Vec<ChannelShare>,
}

/// An attribute's feature.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FeatureOut {
    /// The component (from 1) that separates the groups best.
    pub component: usize,
    /// The group on the positive side of that component.
    pub positive: String,
    /// That component's AUC toward `positive` (two groups) or eta^2.
    pub auc: f64,
    /// Cross-validated AUC of the fitted attribute axis (held-out clips).
    pub axis_auc: Option<f64>,
    /// The group the fitted axis points to.
    pub toward: String,
    /// Clips per group.
    pub groups: BTreeMap<String, usize>,
}

/// One clip's scores.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ClipScores {
    pub name: String,
    pub scores: Vec<f64>,
}

/// The speed feature: cycle durations of the training clips.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SpeedOut {
    pub mean_s: f64,
    pub sd_s: f64,
}

/// The analysis.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct AnalyzeResponse {
    /// Content hash of the inputs and options: the same request gives the
    /// same id on any replica.
    pub model_id: String,
    pub motions: usize,
    /// Frames per normalised cycle.
    pub frames: usize,
    /// Length of each clip's vector (joint-axes x frames).
    pub variables: usize,
    pub representation: String,
    pub centering: String,
    /// Share of the total variance of each kept component.
    pub explained_variance_ratio: Vec<f64>,
    pub components: Vec<ComponentOut>,
    pub features: BTreeMap<String, FeatureOut>,
    pub scores: Vec<ClipScores>,
    pub speed: SpeedOut,
}

impl AnalyzeResponse {
    pub fn from_model(id: &str, m: &GaitModel) -> AnalyzeResponse {
        let labels = m.variable_labels();
        let components = (0..m.pca.n_components())
            .map(|c| {
                let mut shares: Vec<(usize, f64)> = m
                    .joint_axis_importance(c)
                    .unwrap_or_default()
                    .into_iter()
                    .enumerate()
                    .collect();
                shares.sort_by(|a, b| b.1.total_cmp(&a.1));
                ComponentOut {
                    index: c + 1,
                    explained_variance_ratio: m.pca.explained_variance_ratio[c],
                    feature: m
                        .features
                        .iter()
                        .find(|f| f.component == c)
                        .map(|f| f.attribute.clone()),
                    separation: m
                        .features
                        .iter()
                        .map(|f| {
                            let s = &f.separation[c];
                            (
                                f.attribute.clone(),
                                SeparationOut {
                                    auc: s.auc,
                                    eta2: s.eta2,
                                    group_means: s.group_means.clone(),
                                },
                            )
                        })
                        .collect(),
                    top_channels: shares
                        .into_iter()
                        .take(TOP_CHANNELS)
                        .map(|(i, share)| ChannelShare {
                            channel: labels.get(i).cloned().unwrap_or_default(),
                            share,
                        })
                        .collect(),
                }
            })
            .collect();
        let features = m
            .features
            .iter()
            .map(|f| {
                let axis = f
                    .axes
                    .iter()
                    .find(|a| a.toward == f.positive)
                    .or(f.axes.first());
                (
                    f.attribute.clone(),
                    FeatureOut {
                        component: f.component + 1,
                        positive: f.positive.clone(),
                        auc: f.separation[f.component]
                            .auc
                            .unwrap_or(f.separation[f.component].eta2),
                        axis_auc: axis.and_then(|a| a.axis_auc),
                        toward: axis.map(|a| a.toward.clone()).unwrap_or_default(),
                        groups: f.groups.clone(),
                    },
                )
            })
            .collect();
        AnalyzeResponse {
            model_id: id.to_string(),
            motions: m.clip_names.len(),
            frames: m.frames,
            variables: m.pca.variables(),
            representation: format!("{:?}", m.options.representation).to_lowercase(),
            centering: format!("{:?}", m.options.centering).to_lowercase(),
            explained_variance_ratio: m.pca.explained_variance_ratio.clone(),
            components,
            features,
            scores: m
                .clip_names
                .iter()
                .zip(&m.pca.scores)
                .map(|(name, s)| ClipScores {
                    name: name.clone(),
                    scores: s.clone(),
                })
                .collect(),
            speed: SpeedOut {
                mean_s: m.speed.mean_s,
                sd_s: m.speed.sd_s,
            },
        }
    }
}

/// The operation behind `POST /v1/analyze` (and `motionsmith analyze`):
/// parses the clips, then answers the model cached under their content id
/// in `cache`, or trains it (checking `stop` between clips and stages) and
/// caches it when a cache is given.
pub fn train_model(
    motions: Vec<MotionInput>,
    options: &TrainingOptions,
    limits: &BvhLimits,
    cache: Option<&ModelCache>,
    stop: &dyn Interrupt,
) -> Result<(String, Arc<GaitModel>), ApiError> {
    let clips = parse_motions(motions, limits)?;
    let id = gait::model_id(&clips, options);
    if let Some(model) = cache.and_then(|c| c.get(&id)) {
        return Ok((id, model));
    }
    let model = Arc::new(gait::train(
        &clips,
        options,
        &FeatureParams::default(),
        stop,
    )?);
    if let Some(cache) = cache {
        cache.insert(&id, model.clone())?;
    }
    Ok((id, model))
}

/// Parses the clips of a request (on the blocking pool).
pub fn parse_motions(
    motions: Vec<MotionInput>,
    limits: &BvhLimits,
) -> Result<Vec<TrainingClip>, ApiError> {
    if motions.len() > MAX_MOTIONS {
        return Err(
            ApiError::too_large(format!("at most {MAX_MOTIONS} motions per request"))
                .in_field("motions"),
        );
    }
    motions
        .into_iter()
        .enumerate()
        .map(|(i, m)| {
            let bvh =
                parse_clip(&m.bvh, limits).map_err(|e| e.in_field(&format!("motions[{i}].bvh")))?;
            Ok(TrainingClip {
                name: m.name,
                bvh,
                labels: m.labels,
            })
        })
        .collect()
}

/// Reads a multipart request: BVH parts and an optional `labels` part.
async fn read_multipart(req: Request, state: &AppState) -> Result<Vec<MotionInput>, ApiError> {
    let mut multipart = Multipart::from_request(req, state)
        .await
        .map_err(|e| ApiError::bad_request(e.body_text()).with_type("multipart"))?;
    let mut motions = Vec::new();
    let mut labels_text: Option<String> = None;
    while let Some(field) = multipart
        .next_field()
        .await
        .map_err(|e| ApiError::bad_request(e.body_text()).with_type("multipart"))?
    {
        let field_name = field.name().unwrap_or("").to_string();
        let file_name = field.file_name().map(str::to_string);
        let text = field
            .text()
            .await
            .map_err(|e| ApiError::bad_request(e.body_text()).with_type("multipart"))?;
        if field_name == "labels" {
            labels_text = Some(text);
        } else {
            if motions.len() >= MAX_MOTIONS {
                return Err(ApiError::too_large(format!(
                    "at most {MAX_MOTIONS} motions per request"
                )));
            }
            motions.push(MotionInput {
                name: file_name.unwrap_or(field_name),
                bvh: text,
                labels: BTreeMap::new(),
            });
        }
    }
    if let Some(text) = labels_text {
        apply_labels(&mut motions, &text)?;
    }
    Ok(motions)
}

/// Gives each motion its row of a labels table: CSV like
/// `bandai-namco-2/labels.csv` (rows matched by file name, with or without
/// folders) or JSON `{file: {attribute: group}}`. Motions without a row keep
/// their labels.
pub fn apply_labels(motions: &mut [MotionInput], text: &str) -> Result<(), ApiError> {
    let table: BTreeMap<String, BTreeMap<String, String>> = if text.trim_start().starts_with('{') {
        serde_json::from_str(text)
            .map_err(|e| ApiError::bad_request(format!("labels JSON: {e}")).in_field("labels"))?
    } else {
        gait::parse_labels_csv(text)
            .map_err(|e| ApiError::bad_request(format!("labels CSV: {e}")).in_field("labels"))?
    };
    for m in motions {
        if let Some(l) = gait::labels_for(&table, &m.name) {
            m.labels = l.clone();
        }
    }
    Ok(())
}

/// Train a gait model from labelled clips and report its features.
///
/// The model is cached under `model_id` (a hash of the clips, labels and
/// options): `emphasize` and `score` can then name it. The same request
/// gives the same id on any replica; a cached id is answered without
/// training again.
#[utoipa::path(
    post,
    path = "/v1/analyze",
    tag = "models",
    params(AnalyzeOptions),
    request_body(
        description = "JSON with `motions`, or multipart/form-data: one part per BVH file and a `labels` part (CSV or JSON)",
        content(
            (AnalyzeRequest = "application/json"),
            (String = "multipart/form-data"),
        )
    ),
    responses((status = 200, description = "The analysis and the model id", body = AnalyzeResponse), ModelProblems)
)]
async fn analyze(
    State(state): State<AppState>,
    budget: Budget,
    req: Request,
) -> Result<Response, ApiError> {
    let content_type = req
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_ascii_lowercase();
    let (motions, options) = if content_type.starts_with("multipart/form-data") {
        let Query(options) = Query::<AnalyzeOptions>::try_from_uri(req.uri())?;
        (read_multipart(req, &state).await?, options)
    } else if content_type.contains("json")
        && matches!(BodyKind::of(req.headers()), Ok(BodyKind::Json))
    {
        // The documented query options apply to JSON requests too (a field
        // of the body wins), so a bad one is refused here as well.
        let Query(query) = Query::<AnalyzeOptions>::try_from_uri(req.uri())?;
        let bytes = body_bytes(req, &state).await?;
        let body: AnalyzeRequest =
            blocking(move || serde_json::from_slice::<AnalyzeRequest>(&bytes)).await?;
        (body.motions, body.options.or(query))
    } else {
        return Err(ApiError::unsupported_media_type(
            "analyze takes application/json or multipart/form-data",
        ));
    };
    let options = options.training()?;
    let limits = state.limits.clone();
    let cache = state.models.clone();
    budget
        .run(move |stop| {
            let (id, model) = train_model(motions, &options, &limits, Some(&cache), stop)?;
            Ok::<_, ApiError>(Json(AnalyzeResponse::from_model(&id, &model)).into_response())
        })
        .await
}
