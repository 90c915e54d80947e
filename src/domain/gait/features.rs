//! Naming PCA components after labelled attributes, and fitting an attribute
//! axis in PCA score space.
//!
//! For every attribute (a column of free-form labels, one per clip, missing
//! allowed) and every component this measures how well the component's
//! scores separate the attribute's groups: the AUC for two groups (the
//! probability that a clip of the `positive` group scores higher than one of
//! the other group) and eta^2 (between-group share of the sum of squares) for
//! any number. The component that separates best carries the attribute's name
//! (the paper's "gender feature").
//!
//! Beyond the paper, an axis is fitted from the labels with a shrinkage
//! linear discriminant in score space, oriented toward a named group. Its
//! `axis_auc` is cross-validated: stratified k-fold, each clip scored by an
//! axis fitted without it. (The components themselves come from an
//! unsupervised fit that never saw the labels.)

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::domain::rng::SplitMix64;

/// Labels of one attribute, one entry per clip (`None`: not labelled).
#[derive(Debug, Clone, PartialEq)]
pub struct LabelColumn {
    pub attribute: String,
    pub values: Vec<Option<String>>,
}

/// Settings of the attribute analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureParams {
    /// Folds of the cross-validated `axis_auc` (capped by the smallest group).
    pub folds: usize,
    /// Shrinkage of the within-group covariance toward a multiple of the
    /// identity, in [0, 1]: 0 is plain LDA, 1 the difference of group means.
    /// `None` (default): chosen by cross-validation over [`SHRINKAGE_GRID`].
    pub shrinkage: Option<f64>,
    /// Seed of the fold assignment.
    pub seed: u64,
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams {
            folds: 5,
            shrinkage: None,
            seed: 0xfea7,
        }
    }
}

/// How one component separates one attribute's groups.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Separation {
    /// Two groups only: AUC toward the attribute's `positive` group.
    pub auc: Option<f64>,
    pub eta2: f64,
    /// Mean score of each group on this component.
    pub group_means: BTreeMap<String, f64>,
}

/// An axis in score space oriented toward one group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupAxis {
    /// The group the axis points to (positive values: more like it).
    pub toward: String,
    /// Unit vector in score space (one entry per component).
    pub direction: Vec<f64>,
    /// Mean projection of all training clips (the origin of `value`).
    pub center: f64,
    /// Standard deviation of the projections of all training clips: one unit
    /// of emphasis `amount`.
    pub scale: f64,
    /// Each group's mean on the axis, in standard deviations from `center`.
    pub group_means: BTreeMap<String, f64>,
    /// Cross-validated AUC of `toward` against the rest (None: a group too
    /// small to hold out).
    pub axis_auc: Option<f64>,
    /// Shrinkage the axis was fitted with.
    pub shrinkage: f64,
}

impl GroupAxis {
    /// Position of a score vector on the axis, in standard deviations from
    /// the training mean toward `toward`.
    pub fn value(&self, scores: &[f64]) -> f64 {
        (dot(&self.direction, scores) - self.center) / self.scale
    }

    /// The group whose mean on the axis is nearest to `value`.
    pub fn nearest_group(&self, value: f64) -> Option<&str> {
        self.group_means
            .iter()
            .min_by(|a, b| (a.1 - value).abs().total_cmp(&(b.1 - value).abs()))
            .map(|(g, _)| g.as_str())
    }
}

/// Everything learned about one attribute.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttributeFeature {
    pub attribute: String,
    /// Groups in sorted order, with their clip counts.
    pub groups: BTreeMap<String, usize>,
    /// 0-based index of the component that separates best.
    pub component: usize,
    /// Two groups: the group on the positive side of `component`; more: the
    /// group with the highest mean on it.
    pub positive: String,
    /// One entry per component.
    pub separation: Vec<Separation>,
    /// Two groups: one axis toward `positive`; more: one per group against
    /// the rest.
    pub axes: Vec<GroupAxis>,
}

impl AttributeFeature {
    /// The axis pointing toward `group`, with its sign (-1 when the axis
    /// points to the other group of a two-group attribute).
    pub fn axis_toward(&self, group: &str) -> Option<(&GroupAxis, f64)> {
        if let Some(axis) = self.axes.iter().find(|a| a.toward == group) {
            return Some((axis, 1.0));
        }
        if self.groups.len() == 2 && self.groups.contains_key(group) {
            return self.axes.first().map(|a| (a, -1.0));
        }
        None
    }

    /// AUC (two groups) or eta^2 of the named component.
    pub fn strength(&self, component: usize) -> f64 {
        let s = &self.separation[component];
        match s.auc {
            Some(auc) => auc.max(1.0 - auc),
            None => s.eta2,
        }
    }
}

/// Why an attribute could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FeatureError {
    #[error("attribute `{attribute}` has {found} labels for {expected} clips")]
    LabelCount {
        attribute: String,
        expected: usize,
        found: usize,
    },
    #[error("attribute `{attribute}` needs at least two labelled groups, found {groups}")]
    TooFewGroups { attribute: String, groups: usize },
    #[error("the score matrix has no components")]
    NoComponents,
}

/// Analyses one attribute over the training scores (N rows of k values).
pub fn analyse_attribute(
    scores: &[Vec<f64>],
    labels: &LabelColumn,
    params: &FeatureParams,
) -> Result<AttributeFeature, FeatureError> {
    if labels.values.len() != scores.len() {
        return Err(FeatureError::LabelCount {
            attribute: labels.attribute.clone(),
            expected: scores.len(),
            found: labels.values.len(),
        });
    }
    let k = scores.first().map_or(0, Vec::len);
    if k == 0 {
        return Err(FeatureError::NoComponents);
    }
    let mut groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, v) in labels.values.iter().enumerate() {
        if let Some(v) = v {
            groups.entry(v.clone()).or_default().push(i);
        }
    }
    if groups.len() < 2 {
        return Err(FeatureError::TooFewGroups {
            attribute: labels.attribute.clone(),
            groups: groups.len(),
        });
    }
    let names: Vec<&String> = groups.keys().collect();
    let per_component: Vec<(f64, BTreeMap<String, f64>)> = (0..k)
        .map(|c| {
            let column: Vec<f64> = scores.iter().map(|s| s[c]).collect();
            eta_squared(&column, &groups)
        })
        .collect();
    let two = groups.len() == 2;
    // Strength for naming: |AUC - 0.5| orientation-free for two groups.
    let raw_auc = |c: usize| {
        let column: Vec<f64> = scores.iter().map(|s| s[c]).collect();
        auc(
            &pick(&column, &groups[names[1]]),
            &pick(&column, &groups[names[0]]),
        )
    };
    let strength = |c: usize| {
        if two {
            let a = raw_auc(c);
            a.max(1.0 - a)
        } else {
            per_component[c].0
        }
    };
    // Components with numerically zero variance (rank-deficient training
    // sets) separate groups by rounding noise alone: never name them.
    let variance: Vec<f64> = (0..k)
        .map(|c| {
            let n = scores.len().max(1) as f64;
            let mean = scores.iter().map(|s| s[c]).sum::<f64>() / n;
            scores.iter().map(|s| (s[c] - mean).powi(2)).sum::<f64>() / n
        })
        .collect();
    let top_variance = variance.iter().copied().fold(0.0, f64::max);
    let component = (0..k)
        .filter(|&c| variance[c] > 1e-12 * top_variance)
        .max_by(|&a, &b| {
            // AUC ties (often at 1.0) go to the larger eta^2, then the earlier component.
            strength(a)
                .total_cmp(&strength(b))
                .then(per_component[a].0.total_cmp(&per_component[b].0))
                .then(b.cmp(&a))
        })
        .unwrap_or(0);
    let means = &per_component[component].1;
    let positive = means
        .iter()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(g, _)| g.clone())
        .unwrap_or_default();
    let separation = (0..k)
        .map(|c| Separation {
            auc: two.then(|| {
                let a = raw_auc(c);
                if positive == *names[1] { a } else { 1.0 - a }
            }),
            eta2: per_component[c].0,
            group_means: per_component[c].1.clone(),
        })
        .collect();
    let targets: Vec<String> = if two {
        vec![positive.clone()]
    } else {
        groups.keys().cloned().collect()
    };
    let axes = targets
        .iter()
        .map(|t| fit_group_axis(scores, &groups, t, params))
        .collect();
    Ok(AttributeFeature {
        attribute: labels.attribute.clone(),
        groups: groups.iter().map(|(g, v)| (g.clone(), v.len())).collect(),
        component,
        positive,
        separation,
        axes,
    })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn pick(values: &[f64], idx: &[usize]) -> Vec<f64> {
    idx.iter().map(|&i| values[i]).collect()
}

/// AUC of `pos` over `neg` (ties count one half), by ranks in O(n log n).
pub fn auc(pos: &[f64], neg: &[f64]) -> f64 {
    if pos.is_empty() || neg.is_empty() {
        return 0.5;
    }
    let mut all: Vec<(f64, bool)> = pos
        .iter()
        .map(|&v| (v, true))
        .chain(neg.iter().map(|&v| (v, false)))
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut rank_sum = 0.0;
    let mut i = 0;
    while i < all.len() {
        let mut j = i;
        while j + 1 < all.len() && all[j + 1].0 == all[i].0 {
            j += 1;
        }
        // Tied values share the mean of ranks i+1 ..= j+1.
        let rank = (i + j) as f64 / 2.0 + 1.0;
        rank_sum += rank * all[i..=j].iter().filter(|e| e.1).count() as f64;
        i = j + 1;
    }
    let np = pos.len() as f64;
    let nn = neg.len() as f64;
    (rank_sum - np * (np + 1.0) / 2.0) / (np * nn)
}

/// eta^2 of one score column over the labelled clips, and the group means.
fn eta_squared(
    column: &[f64],
    groups: &BTreeMap<String, Vec<usize>>,
) -> (f64, BTreeMap<String, f64>) {
    let all: Vec<f64> = groups.values().flat_map(|idx| pick(column, idx)).collect();
    let grand = all.iter().sum::<f64>() / all.len() as f64;
    let total: f64 = all.iter().map(|v| (v - grand).powi(2)).sum();
    let mut between = 0.0;
    let mut means = BTreeMap::new();
    for (g, idx) in groups {
        let m = idx.iter().map(|&i| column[i]).sum::<f64>() / idx.len() as f64;
        between += idx.len() as f64 * (m - grand).powi(2);
        means.insert(g.clone(), m);
    }
    let eta2 = if total > 0.0 { between / total } else { 0.0 };
    (eta2, means)
}

/// Shrinkage LDA direction (unit, score space) of `toward` against `rest`.
fn lda_direction(
    scores: &[Vec<f64>],
    toward: &[usize],
    rest: &[usize],
    shrinkage: f64,
) -> Vec<f64> {
    let k = scores[0].len();
    let mean_of = |idx: &[usize]| {
        let mut m = DVector::zeros(k);
        for &i in idx {
            m += DVector::from_column_slice(&scores[i]);
        }
        m / idx.len().max(1) as f64
    };
    let (ma, mb) = (mean_of(toward), mean_of(rest));
    let mut sw = DMatrix::zeros(k, k);
    for (idx, m) in [(toward, &ma), (rest, &mb)] {
        for &i in idx {
            let d = DVector::from_column_slice(&scores[i]) - m;
            sw += &d * d.transpose();
        }
    }
    let dof = (toward.len() + rest.len()).saturating_sub(2).max(1) as f64;
    sw /= dof;
    let diff = &ma - &mb;
    let gamma = shrinkage.clamp(0.0, 1.0);
    let ridge = sw.trace() / k as f64;
    let reg = sw * (1.0 - gamma) + DMatrix::identity(k, k) * (gamma * ridge);
    let w = if ridge > 0.0 {
        reg.cholesky()
            .map(|c| c.solve(&diff))
            .unwrap_or_else(|| diff.clone())
    } else {
        diff.clone()
    };
    let norm = w.norm();
    if norm > 0.0 && norm.is_finite() {
        (w / norm).iter().copied().collect()
    } else {
        vec![0.0; k]
    }
}

/// Fits the axis toward `target` on all labelled clips and cross-validates it.
fn fit_group_axis(
    scores: &[Vec<f64>],
    groups: &BTreeMap<String, Vec<usize>>,
    target: &str,
    params: &FeatureParams,
) -> GroupAxis {
    let toward: Vec<usize> = groups.get(target).cloned().unwrap_or_default();
    let rest: Vec<usize> = groups
        .iter()
        .filter(|(g, _)| g.as_str() != target)
        .flat_map(|(_, v)| v.iter().copied())
        .collect();
    let shrinkage = choose_shrinkage(scores, &toward, &rest, params);
    let direction = lda_direction(scores, &toward, &rest, shrinkage);
    let proj: Vec<f64> = scores.iter().map(|s| dot(&direction, s)).collect();
    let n = proj.len() as f64;
    let center = proj.iter().sum::<f64>() / n;
    let var = proj.iter().map(|p| (p - center).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let scale = if var > 0.0 { var.sqrt() } else { 1.0 };
    let group_means = groups
        .iter()
        .map(|(g, idx)| {
            let m = idx.iter().map(|&i| proj[i]).sum::<f64>() / idx.len() as f64;
            (g.clone(), (m - center) / scale)
        })
        .collect();
    GroupAxis {
        toward: target.to_string(),
        direction,
        center,
        scale,
        group_means,
        axis_auc: cross_validated_auc(scores, &toward, &rest, params),
        shrinkage,
    }
}

/// Shrinkage values tried when `FeatureParams::shrinkage` is `None`.
pub const SHRINKAGE_GRID: [f64; 5] = [0.01, 0.1, 0.3, 0.6, 1.0];
/// Shrinkage used when a group is too small for an inner cross-validation.
const FALLBACK_SHRINKAGE: f64 = 0.3;

/// The shrinkage of the axis toward `toward`: fixed, or chosen by k-fold
/// AUC over [`SHRINKAGE_GRID`] on these clips only (ties: the stronger).
fn choose_shrinkage(
    scores: &[Vec<f64>],
    toward: &[usize],
    rest: &[usize],
    params: &FeatureParams,
) -> f64 {
    if let Some(g) = params.shrinkage {
        return g;
    }
    let mut best = (f64::NEG_INFINITY, FALLBACK_SHRINKAGE);
    for &g in &SHRINKAGE_GRID {
        match cv_auc(scores, toward, rest, params, &|_: &[usize], _: &[usize]| g) {
            Some(a) if a >= best.0 => best = (a, g),
            Some(_) => {}
            None => return FALLBACK_SHRINKAGE,
        }
    }
    best.1
}

/// Cross-validated AUC with the shrinkage chosen inside each training part
/// (nested), so the selection never sees the held-out clips.
fn cross_validated_auc(
    scores: &[Vec<f64>],
    toward: &[usize],
    rest: &[usize],
    params: &FeatureParams,
) -> Option<f64> {
    cv_auc(
        scores,
        toward,
        rest,
        params,
        &|ta: &[usize], tb: &[usize]| choose_shrinkage(scores, ta, tb, params),
    )
}

/// Stratified k-fold AUC: every clip is projected on an axis fitted without
/// its fold (shrinkage from `gamma_for` on the training part), calibrated
/// by that fold's training projections, then pooled.
fn cv_auc(
    scores: &[Vec<f64>],
    toward: &[usize],
    rest: &[usize],
    params: &FeatureParams,
    gamma_for: &dyn Fn(&[usize], &[usize]) -> f64,
) -> Option<f64> {
    let folds = params.folds.min(toward.len()).min(rest.len());
    if folds < 2 {
        return None;
    }
    let mut rng = SplitMix64::new(params.seed);
    let assign = |idx: &[usize], rng: &mut SplitMix64| {
        let mut order = idx.to_vec();
        for i in (1..order.len()).rev() {
            order.swap(i, rng.below(i as u64 + 1) as usize);
        }
        order
            .into_iter()
            .enumerate()
            .map(|(pos, i)| (i, pos % folds))
            .collect::<Vec<_>>()
    };
    let fa = assign(toward, &mut rng);
    let fb = assign(rest, &mut rng);
    let part = |v: &[(usize, usize)], f: usize, held: bool| {
        v.iter()
            .filter(|e| (e.1 == f) == held)
            .map(|e| e.0)
            .collect::<Vec<_>>()
    };
    let (mut held_a, mut held_b) = (Vec::new(), Vec::new());
    for f in 0..folds {
        let (ta, tb) = (part(&fa, f, false), part(&fb, f, false));
        let w = lda_direction(scores, &ta, &tb, gamma_for(&ta, &tb));
        let mean_proj = |idx: &[usize]| {
            idx.iter().map(|&i| dot(&w, &scores[i])).sum::<f64>() / idx.len() as f64
        };
        let mid = (mean_proj(&ta) + mean_proj(&tb)) / 2.0;
        let spread = (mean_proj(&ta) - mean_proj(&tb))
            .abs()
            .max(f64::MIN_POSITIVE);
        let cal = |i: usize| (dot(&w, &scores[i]) - mid) / spread;
        held_a.extend(part(&fa, f, true).into_iter().map(cal));
        held_b.extend(part(&fb, f, true).into_iter().map(cal));
    }
    Some(auc(&held_a, &held_b))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` clips with per-component noise sd `sds`; clips labelled "b" get
    /// `shift` added to their scores.
    fn planted(n: usize, sds: &[f64], shift: &[f64], seed: u64) -> (Vec<Vec<f64>>, LabelColumn) {
        let mut rng = SplitMix64::new(seed);
        let mut scores = Vec::new();
        let mut values = Vec::new();
        for i in 0..n {
            let b = i % 2 == 1;
            let s: Vec<f64> = sds
                .iter()
                .zip(shift)
                .map(|(sd, sh)| sd * rng.normal() + if b { *sh } else { 0.0 })
                .collect();
            scores.push(s);
            values.push(Some(if b { "b" } else { "a" }.to_string()));
        }
        let labels = LabelColumn {
            attribute: "style".into(),
            values,
        };
        (scores, labels)
    }

    #[test]
    fn auc_counts_ordered_pairs_and_ties_as_halves() {
        assert_eq!(auc(&[3.0, 4.0], &[1.0, 2.0]), 1.0);
        assert_eq!(auc(&[1.0, 2.0], &[3.0, 4.0]), 0.0);
        assert_eq!(auc(&[1.0, 3.0], &[2.0]), 0.5);
        assert_eq!(auc(&[2.0, 2.0], &[2.0]), 0.5);
        assert_eq!(auc(&[2.0, 5.0], &[2.0, 1.0]), (1.0 + 0.5 + 2.0) / 4.0);
    }

    #[test]
    fn the_component_carrying_the_group_shift_is_named_after_the_attribute() {
        let sds = [10.0, 8.0, 2.0, 5.0, 4.0];
        let (scores, labels) = planted(40, &sds, &[0.0, 0.0, 8.0, 0.0, 0.0], 1);
        let f = analyse_attribute(&scores, &labels, &FeatureParams::default()).unwrap();
        assert_eq!(f.component, 2);
        assert_eq!(f.positive, "b");
        assert!(f.separation[2].auc.unwrap() > 0.95);
        assert!(f.separation[2].eta2 > 0.7);
        assert!(f.separation[2].group_means["b"] > f.separation[2].group_means["a"]);
        assert_eq!(f.groups["a"], 20);
    }

    #[test]
    fn a_component_with_numerically_zero_variance_is_never_named() {
        // Component 2 is rounding noise whose sign happens to follow the
        // groups perfectly; component 1 separates well but not perfectly.
        let (mut scores, labels) = planted(40, &[1.0, 1.0], &[1.5, 0.0], 6);
        for (i, s) in scores.iter_mut().enumerate() {
            s[1] = if i % 2 == 1 { 1e-16 } else { -1e-16 };
        }
        let f = analyse_attribute(&scores, &labels, &FeatureParams::default()).unwrap();
        assert_eq!(f.separation[1].auc, Some(1.0));
        assert_eq!(f.component, 0);
    }

    #[test]
    fn the_fitted_axis_follows_an_oblique_planted_direction() {
        let sds = [1.0; 6];
        let d = [0.0, 0.6, 0.0, 0.8, 0.0, 0.0];
        let shift: Vec<f64> = d.iter().map(|x| x * 4.0).collect();
        let (scores, labels) = planted(40, &sds, &shift, 2);
        let f = analyse_attribute(&scores, &labels, &FeatureParams::default()).unwrap();
        let axis = &f.axes[0];
        assert_eq!(axis.toward, f.positive);
        let cos = dot(&axis.direction, &d);
        assert!(cos >= 0.95, "cos {cos}");
        let cv = axis.axis_auc.unwrap();
        assert!(cv >= 0.95, "axis_auc {cv}");
        // The axis separates better than either single component.
        assert!(cv > f.strength(f.component) - 0.02);
        // Means at +-2 on the axis, total sd sqrt(1 + 4): about +-0.89 sd.
        assert!(axis.group_means["b"] > 0.7 && axis.group_means["a"] < -0.7);
    }

    #[test]
    fn axis_values_are_standard_deviations_of_the_training_projections() {
        let (scores, labels) = planted(30, &[3.0, 1.0, 2.0], &[1.0, 2.0, 0.0], 3);
        let f = analyse_attribute(&scores, &labels, &FeatureParams::default()).unwrap();
        let axis = &f.axes[0];
        let values: Vec<f64> = scores.iter().map(|s| axis.value(s)).collect();
        let mean = values.iter().sum::<f64>() / 30.0;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 29.0;
        assert!(mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12);
        let other = if f.positive == "a" { "b" } else { "a" };
        let (_, sign) = f.axis_toward(other).unwrap();
        assert_eq!(sign, -1.0);
        assert!(f.axis_toward("c").is_none());
    }

    #[test]
    fn random_labels_give_a_cross_validated_auc_near_chance() {
        // 30 noise dimensions for 40 clips: a training-fit AUC would be near 1.
        let (scores, labels) = planted(40, &[1.0; 30], &[0.0; 30], 4);
        let params = FeatureParams {
            shrinkage: Some(0.01),
            ..FeatureParams::default()
        };
        let f = analyse_attribute(&scores, &labels, &params).unwrap();
        let cv = f.axes[0].axis_auc.unwrap();
        assert!(cv < 0.8, "held-out AUC {cv} on random labels");
    }

    #[test]
    fn three_groups_use_eta_squared_and_one_axis_per_group() {
        let mut rng = SplitMix64::new(5);
        let mut scores = Vec::new();
        let mut values = Vec::new();
        for i in 0..45 {
            let g = i % 3;
            scores.push(vec![rng.normal() * 5.0, rng.normal() + 4.0 * g as f64]);
            values.push(Some(["old", "mid", "young"][g].to_string()));
        }
        values[0] = None;
        let labels = LabelColumn {
            attribute: "age".into(),
            values,
        };
        let f = analyse_attribute(&scores, &labels, &FeatureParams::default()).unwrap();
        assert_eq!(f.component, 1);
        assert_eq!(f.positive, "young");
        assert!(f.separation[1].auc.is_none() && f.separation[1].eta2 > 0.8);
        assert_eq!(f.axes.len(), 3);
        assert_eq!(f.groups["old"], 14);
        let (young, sign) = f.axis_toward("young").unwrap();
        assert_eq!(sign, 1.0);
        assert!(young.axis_auc.unwrap() > 0.95);
        assert_eq!(young.nearest_group(young.group_means["mid"]), Some("mid"));
    }

    #[test]
    fn unusable_labels_get_typed_errors() {
        let scores = vec![vec![1.0], vec![2.0]];
        let short = LabelColumn {
            attribute: "x".into(),
            values: vec![Some("a".into())],
        };
        assert!(matches!(
            analyse_attribute(&scores, &short, &FeatureParams::default()),
            Err(FeatureError::LabelCount {
                expected: 2,
                found: 1,
                ..
            })
        ));
        let one = LabelColumn {
            attribute: "x".into(),
            values: vec![Some("a".into()), None],
        };
        assert!(matches!(
            analyse_attribute(&scores, &one, &FeatureParams::default()),
            Err(FeatureError::TooFewGroups { groups: 1, .. })
        ));
    }
}
