//! The data of the model plots, read from a trained
//! [`GaitModel`]: explained variance, training scores, per joint-axis
//! importance and group-mean curves. Components are numbered from 1.

use super::PlotError;
use super::kinds::{self, GroupCurve, ScorePoint};
use crate::domain::gait::{AttributeFeature, GaitModel, Representation};

/// Scree plot of the model's explained-variance ratios.
pub fn scree(model: &GaitModel) -> String {
    kinds::scree(&model.pca.explained_variance_ratio)
}

fn check_component(model: &GaitModel, component: usize) -> Result<usize, PlotError> {
    let available = model.pca.n_components();
    if component == 0 || component > available {
        return Err(PlotError::NoComponent {
            component,
            available,
        });
    }
    Ok(component - 1)
}

fn feature<'a>(model: &'a GaitModel, attribute: &str) -> Result<&'a AttributeFeature, PlotError> {
    model
        .features
        .iter()
        .find(|f| f.attribute == attribute)
        .ok_or_else(|| PlotError::NoAttribute {
            attribute: attribute.to_string(),
            known: known_attributes(model),
        })
}

fn known_attributes(model: &GaitModel) -> String {
    if model.features.is_empty() {
        "none (the model was trained without labels)".into()
    } else {
        let names: Vec<&str> = model
            .features
            .iter()
            .map(|f| f.attribute.as_str())
            .collect();
        names.join(", ")
    }
}

/// Scores of the training clips on components `x` and `y` (1-based).
/// `groups`, when given, holds each training clip's group for `attribute`
/// (in the model's clip order); it must name an attribute of the model.
pub fn scores(
    model: &GaitModel,
    x: usize,
    y: usize,
    colour_by: Option<(&str, &[Option<String>])>,
) -> Result<String, PlotError> {
    let (cx, cy) = (check_component(model, x)?, check_component(model, y)?);
    if let Some((attribute, groups)) = colour_by {
        feature(model, attribute)?;
        if groups.len() != model.pca.scores.len() {
            return Err(PlotError::BadModel {
                reason: format!(
                    "{} labels for {} training clips",
                    groups.len(),
                    model.pca.scores.len()
                ),
            });
        }
    }
    let points: Vec<ScorePoint> = model
        .pca
        .scores
        .iter()
        .enumerate()
        .map(|(i, s)| ScorePoint {
            name: model.clip_names.get(i).cloned().unwrap_or_default(),
            x: s.get(cx).copied().unwrap_or(f64::NAN),
            y: s.get(cy).copied().unwrap_or(f64::NAN),
            group: colour_by.and_then(|(_, g)| g[i].clone()),
        })
        .collect();
    Ok(kinds::scores(&points, x, y, colour_by.map(|(a, _)| a)))
}

/// Per joint-axis importance of `component` (1-based).
pub fn importance(model: &GaitModel, component: usize) -> Result<String, PlotError> {
    let c = check_component(model, component)?;
    let shares = model
        .joint_axis_importance(c)
        .ok_or(PlotError::NoComponent {
            component,
            available: model.pca.n_components(),
        })?;
    Ok(kinds::importance(
        &model.variable_labels(),
        &shares,
        component,
    ))
}

/// Unit of the model's variables.
fn unit(model: &GaitModel) -> &'static str {
    match model.options.representation {
        Representation::Euler => "degrees",
        Representation::Rotvec => "degrees, rotation vector",
    }
}

/// The group-mean curves of one variable (`Joint.axis`, as in
/// [`GaitModel::variable_labels`]) for each group of `attribute`; without a
/// channel, the variable whose group curves lie furthest apart (largest
/// mean over the cycle of the spread between the groups).
///
/// A group's curve is the mean of its clips' reconstructions on the kept
/// components: the model mean plus, per component, the group's mean score
/// times the component (exactly the group mean when no component was cut).
pub fn group_mean_curves(
    model: &GaitModel,
    attribute: &str,
    channel: Option<&str>,
) -> Result<(String, Vec<GroupCurve>), PlotError> {
    let f = feature(model, attribute)?;
    let labels = model.variable_labels();
    let frames = model.frames;
    let k = model.pca.n_components();
    let p = model.pca.mean.len();
    if f.separation.len() != k || p != labels.len() * frames || p == 0 {
        return Err(PlotError::BadModel {
            reason: "feature, mean or variables do not match the components".into(),
        });
    }
    // Whole mean vector of each group.
    let vectors: Vec<(String, Vec<f64>)> = f
        .groups
        .keys()
        .map(|g| {
            let mut x = model.pca.mean.clone();
            for (s, v) in f.separation.iter().zip(&model.pca.components) {
                let score = s.group_means.get(g).copied().unwrap_or(0.0);
                for (xi, vi) in x.iter_mut().zip(v) {
                    *xi += score * vi;
                }
            }
            (g.clone(), x)
        })
        .collect();
    let variable = match channel {
        Some(name) => {
            labels
                .iter()
                .position(|l| l == name)
                .ok_or_else(|| PlotError::NoChannel {
                    channel: name.to_string(),
                    example: labels.first().cloned().unwrap_or_default(),
                })?
        }
        None => {
            let spread = |var: usize| -> f64 {
                (var * frames..(var + 1) * frames)
                    .map(|i| {
                        let vals = vectors.iter().map(|(_, x)| x[i]);
                        let hi = vals.clone().fold(f64::NEG_INFINITY, f64::max);
                        let lo = vals.fold(f64::INFINITY, f64::min);
                        hi - lo
                    })
                    .sum()
            };
            (0..labels.len())
                .max_by(|&a, &b| spread(a).total_cmp(&spread(b)).then(b.cmp(&a)))
                .unwrap_or(0)
        }
    };
    let range = variable * frames..(variable + 1) * frames;
    let curves = vectors
        .into_iter()
        .map(|(group, x)| GroupCurve {
            group,
            values: x[range.clone()].to_vec(),
        })
        .collect();
    Ok((labels[variable].clone(), curves))
}

/// Group-mean curves of one channel (see [`group_mean_curves`]).
pub fn group_means(
    model: &GaitModel,
    attribute: &str,
    channel: Option<&str>,
) -> Result<String, PlotError> {
    let (label, curves) = group_mean_curves(model, attribute, channel)?;
    Ok(kinds::group_means(&curves, &label, attribute, unit(model)))
}
