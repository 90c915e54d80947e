//! Analyze: train a gait model (PCA features) from labelled clips and
//! report the analysis (`POST /v1/analyze`, `motionsmith analyze`).

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::problem::Problem;
use crate::cache::ModelCache;
use crate::domain::bvh::BvhLimits;
use crate::domain::gait::{
    self, CycleMode, FeatureParams, GaitModel, Representation, TrainingClip, TrainingOptions,
};
use crate::domain::interrupt::Interrupt;
use crate::domain::mirror::{MirrorOptions, mirror};
use crate::domain::pca::Centering;

/// Most clips in one training request.
pub const MAX_MOTIONS: usize = 10_000;
/// Most components kept.
pub const MAX_COMPONENTS: usize = 200;
/// Most joint-axes listed per component.
const TOP_CHANNELS: usize = 8;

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
    /// 4 to 1000.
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
    /// Also train on each clip's mirror (left for right, `POST /v1/mirror`
    /// with its defaults), named `NAME (mirrored)` with the clip's labels.
    /// Default false.
    pub mirror: Option<bool>,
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
    pub fn or(self, fallback: AnalyzeOptions) -> AnalyzeOptions {
        AnalyzeOptions {
            frames: self.frames.or(fallback.frames),
            centering: self.centering.or(fallback.centering),
            components: self.components.or(fallback.components),
            joints: self.joints.or(fallback.joints),
            cycle: self.cycle.or(fallback.cycle),
            representation: self.representation.or(fallback.representation),
            mirror: self.mirror.or(fallback.mirror),
        }
    }

    /// The domain's training options; 422 for an out-of-range `components`.
    pub fn training(&self) -> Result<TrainingOptions, Problem> {
        if let Some(c) = self.components
            && (c == 0 || c > MAX_COMPONENTS)
        {
            return Err(Problem::unprocessable(format!(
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
    /// What the client should know about the model, e.g. that it has no
    /// attributes because no clip was labelled; left out when empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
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
            warnings: model_warnings(m),
        }
    }
}

/// What a model lacks that its user would expect: attributes, when it has
/// none (no clip was labelled, or no attribute had two groups).
pub fn model_warnings(m: &GaitModel) -> Vec<String> {
    if !m.features.is_empty() {
        return Vec::new();
    }
    let labelled = m.clip_labels.iter().any(|l| !l.is_empty());
    vec![if labelled {
        "no labelled attribute has two groups among the clips, so the model has no \
         attributes: emphasize and score can use its components only"
            .to_string()
    } else {
        format!(
            "no clip has labels, so the model has no attributes: emphasize and score can \
             use its components only; {}",
            super::models::HOW_TO_LABEL
        )
    }]
}

/// The operation behind `POST /v1/analyze` (and `motionsmith analyze`):
/// parses the clips, then answers the model cached under their content id
/// in `cache`, or trains it (checking `stop` between clips and stages) and
/// caches it when a cache is given.
pub fn train_model(
    motions: Vec<MotionInput>,
    options: &TrainingOptions,
    mirror: bool,
    limits: &BvhLimits,
    cache: Option<&ModelCache>,
    stop: &dyn Interrupt,
) -> Result<(String, Arc<GaitModel>), Problem> {
    let mut clips = parse_motions(motions, limits)?;
    if mirror {
        clips = with_mirrors(clips)?;
    }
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

/// The clips followed by their mirrors (labels copied). The mirrored
/// clips enter the model id like any clip, so a model with mirrors has
/// its own id.
pub fn with_mirrors(clips: Vec<TrainingClip>) -> Result<Vec<TrainingClip>, Problem> {
    let mut mirrored = Vec::with_capacity(clips.len());
    for (i, clip) in clips.iter().enumerate() {
        let (bvh, _) = mirror(&clip.bvh, &MirrorOptions::default())
            .map_err(|e| Problem::from(e).in_field(&format!("motions[{i}].bvh")))?;
        mirrored.push(TrainingClip {
            name: format!("{} (mirrored)", clip.name),
            bvh,
            labels: clip.labels.clone(),
        });
    }
    let mut all = clips;
    all.extend(mirrored);
    Ok(all)
}

/// Parses the clips of a request (on the blocking pool).
pub fn parse_motions(
    motions: Vec<MotionInput>,
    limits: &BvhLimits,
) -> Result<Vec<TrainingClip>, Problem> {
    if motions.len() > MAX_MOTIONS {
        return Err(
            Problem::too_large(format!("at most {MAX_MOTIONS} motions per request"))
                .in_field("motions"),
        );
    }
    motions
        .into_iter()
        .enumerate()
        .map(|(i, m)| {
            let bvh = super::parse_clip(&m.bvh, limits)
                .map_err(|e| e.in_field(&format!("motions[{i}].bvh")))?;
            Ok(TrainingClip {
                name: m.name,
                bvh,
                labels: m.labels,
            })
        })
        .collect()
}

/// Gives each motion its row of a labels table: CSV like
/// `bandai-namco-2/labels.csv` (rows matched by file name, with or without
/// folders) or JSON `{file: {attribute: group}}`. Motions without a row keep
/// their labels.
pub fn apply_labels(motions: &mut [MotionInput], text: &str) -> Result<(), Problem> {
    let table = super::labels::parse_table(text)?;
    for m in motions {
        if let Some(l) = gait::labels_for(&table, &m.name) {
            m.labels = l.clone();
        }
    }
    Ok(())
}
