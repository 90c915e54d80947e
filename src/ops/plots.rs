//! The model plots as operations (`GET /v1/models/{id}/plots/*.svg`):
//! their options, their checks and the domain-error mapping; each answers
//! an SVG document.

use serde::Deserialize;
use utoipa::IntoParams;

use super::problem::Problem;
use crate::domain::gait::GaitModel;
use crate::domain::plot::{self, PlotError};

/// Components (numbered from 1) of the scores plot's x and y axes, and of
/// the importance plot, when the query names none.
pub const DEFAULT_SCORES_X: usize = 1;
pub const DEFAULT_SCORES_Y: usize = 2;
pub const DEFAULT_IMPORTANCE_COMPONENT: usize = 1;

impl From<PlotError> for Problem {
    fn from(e: PlotError) -> Self {
        let slug = match &e {
            PlotError::NoComponent { .. } => "plots/no-component",
            PlotError::NoAttribute { .. } => "plots/no-attribute",
            PlotError::NoChannel { .. } | PlotError::NoRotationChannel => "plots/no-channel",
            _ => "plots/unusable-model",
        };
        Problem::unprocessable(e.to_string()).with_type(slug)
    }
}

/// Components and colouring of the scores plot.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ScoresQuery {
    /// Component on the x axis, from 1 (default 1).
    pub x: Option<usize>,
    /// Component on the y axis, from 1 (default 2).
    pub y: Option<usize>,
    /// Labelled attribute whose groups colour the points (e.g. `gender`);
    /// without it, one series of all clips.
    pub attribute: Option<String>,
}

/// The component of the importance plot.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ImportanceQuery {
    /// Component, from 1 (default 1).
    pub component: Option<usize>,
}

/// Channel and attribute of the group-means plot.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct GroupMeansQuery {
    /// Variable to plot as `Joint.axis` (e.g. `UpperArm_L.Zrotation`, or
    /// `UpperArm_L.rz` for a rotation-vector model); default: the variable
    /// that matters most to the attribute's component.
    pub channel: Option<String>,
    /// Labelled attribute whose groups are averaged (default: the model's
    /// first attribute).
    pub attribute: Option<String>,
}

/// Explained variance per component.
pub fn scree(model: &GaitModel) -> String {
    plot::model::scree(model)
}

/// Training-clip scores on two components, coloured by `attribute`'s
/// groups when one is asked.
pub fn scores(model: &GaitModel, q: &ScoresQuery) -> Result<String, Problem> {
    let (x, y) = (
        q.x.unwrap_or(DEFAULT_SCORES_X),
        q.y.unwrap_or(DEFAULT_SCORES_Y),
    );
    let groups = match &q.attribute {
        Some(a) => Some(clip_groups(model, a)?),
        None => None,
    };
    let colour = q.attribute.as_deref().zip(groups.as_deref());
    Ok(plot::model::scores(model, x, y, colour)?)
}

/// Per joint-axis importance of one component.
pub fn importance(model: &GaitModel, q: &ImportanceQuery) -> Result<String, Problem> {
    Ok(plot::model::importance(
        model,
        q.component.unwrap_or(DEFAULT_IMPORTANCE_COMPONENT),
    )?)
}

/// Group-mean curves of one channel; the attribute defaults to the model's
/// first.
pub fn group_means(model: &GaitModel, q: &GroupMeansQuery) -> Result<String, Problem> {
    let attribute = match &q.attribute {
        Some(a) => a.clone(),
        None => model
            .features
            .first()
            .map(|f| f.attribute.clone())
            .ok_or_else(|| {
                Problem::unprocessable(
                    "the model was trained without labels: it has no groups to average",
                )
                .with_type("plots/no-attribute")
            })?,
    };
    Ok(plot::model::group_means(
        model,
        &attribute,
        q.channel.as_deref(),
    )?)
}

/// Each training clip's group for `attribute`, in the model's clip order.
///
/// Models exported before the clips' labels were stored do not know them;
/// their scores plot cannot be coloured truthfully and the request is
/// refused rather than guessed.
fn clip_groups(model: &GaitModel, attribute: &str) -> Result<Vec<Option<String>>, Problem> {
    if !model.features.iter().any(|f| f.attribute == attribute) {
        let known: Vec<&str> = model
            .features
            .iter()
            .map(|f| f.attribute.as_str())
            .collect();
        return Err(PlotError::NoAttribute {
            attribute: attribute.to_string(),
            known: if known.is_empty() {
                "none (the model was trained without labels)".into()
            } else {
                known.join(", ")
            },
        }
        .into());
    }
    model.clip_groups(attribute).ok_or_else(|| {
        Problem::unprocessable(format!(
            "this model was exported without its training clips' labels, so the scores \
             cannot be coloured by `{attribute}`; retrain it, or leave out `attribute`"
        ))
        .with_type("plots/no-clip-labels")
    })
}
