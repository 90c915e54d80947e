//! The plot kinds: pure functions from plain data to SVG text.

use super::{Chart, Marker, Series, SeriesKind, render};

/// Name of the series of points whose clip has no label for the attribute.
pub const UNLABELLED: &str = "(unlabelled)";

/// Explained variance per component (a scree plot): one bar per component
/// (percent of the total variance) and the cumulative percentage as a line.
/// `ratios` are fractions in [0, 1], component 1 first.
pub fn scree(ratios: &[f64]) -> String {
    let bars: Vec<[f64; 2]> = ratios
        .iter()
        .enumerate()
        .map(|(k, r)| [k as f64, 100.0 * r])
        .collect();
    let mut total = 0.0;
    let cumulative: Vec<[f64; 2]> = ratios
        .iter()
        .enumerate()
        .map(|(k, r)| {
            total += if r.is_finite() { *r } else { 0.0 };
            [k as f64, 100.0 * total]
        })
        .collect();
    render(&Chart {
        title: "Explained variance per component".into(),
        x_label: "principal component".into(),
        y_label: "explained variance (%)".into(),
        x_categories: Some((1..=ratios.len()).map(|k| k.to_string()).collect()),
        series: vec![
            Series {
                name: "per component".into(),
                kind: SeriesKind::Bars,
                points: bars,
            },
            Series {
                name: "cumulative".into(),
                kind: SeriesKind::Line,
                points: cumulative,
            },
        ],
        markers: Vec::new(),
        y_from_zero: true,
    })
}

/// One clip in score space.
#[derive(Debug, Clone, PartialEq)]
pub struct ScorePoint {
    pub name: String,
    /// Scores on the two plotted components (the units of the vectors:
    /// degrees).
    pub x: f64,
    pub y: f64,
    /// The clip's group for the colouring attribute, if labelled.
    pub group: Option<String>,
}

/// Clip scores on components `x_component` and `y_component` (1-based, as
/// in the paper), one coloured series per group of `attribute` (groups in
/// sorted order, unlabelled clips last); a single series without attribute.
pub fn scores(
    points: &[ScorePoint],
    x_component: usize,
    y_component: usize,
    attribute: Option<&str>,
) -> String {
    let mut groups: Vec<&str> = points.iter().filter_map(|p| p.group.as_deref()).collect();
    groups.sort_unstable();
    groups.dedup();
    let mut series: Vec<Series> = groups
        .iter()
        .map(|g| Series {
            name: (*g).to_string(),
            kind: SeriesKind::Points,
            points: points
                .iter()
                .filter(|p| p.group.as_deref() == Some(g))
                .map(|p| [p.x, p.y])
                .collect(),
        })
        .collect();
    let unlabelled: Vec<[f64; 2]> = points
        .iter()
        .filter(|p| p.group.is_none())
        .map(|p| [p.x, p.y])
        .collect();
    if !unlabelled.is_empty() || series.is_empty() {
        let name = if attribute.is_some() {
            UNLABELLED
        } else {
            "clips"
        };
        series.push(Series {
            name: name.into(),
            kind: SeriesKind::Points,
            points: unlabelled,
        });
    }
    let by = attribute.map(|a| format!(" by {a}")).unwrap_or_default();
    render(&Chart {
        title: format!("Clip scores on components {x_component} and {y_component}{by}"),
        x_label: format!("component {x_component} score (degrees)"),
        y_label: format!("component {y_component} score (degrees)"),
        series,
        ..Chart::default()
    })
}

/// Per joint-axis importance of component `component` (1-based): one bar
/// per variable, its share of the component in percent. `labels` name the
/// variables (`Joint.axis`), `shares` are fractions summing to 1.
pub fn importance(labels: &[String], shares: &[f64], component: usize) -> String {
    render(&Chart {
        title: format!("Joint-axis importance of component {component}"),
        x_label: "joint axis".into(),
        y_label: "share of the component (%)".into(),
        x_categories: Some(labels.to_vec()),
        series: vec![Series {
            name: format!("component {component}"),
            kind: SeriesKind::Bars,
            points: shares
                .iter()
                .enumerate()
                .map(|(k, s)| [k as f64, 100.0 * s])
                .collect(),
        }],
        markers: Vec::new(),
        y_from_zero: true,
    })
}

/// The mean curve of one group over the normalised cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupCurve {
    pub group: String,
    /// One value per normalised frame (F values over one cycle).
    pub values: Vec<f64>,
}

/// Group-mean curves of `channel` over one normalised cycle (x in percent
/// of the cycle), one series per group of `attribute`; `unit` is the unit
/// of the values (e.g. `"degrees"`).
pub fn group_means(curves: &[GroupCurve], channel: &str, attribute: &str, unit: &str) -> String {
    let series = curves
        .iter()
        .map(|c| {
            let f = c.values.len().max(1) as f64;
            Series {
                name: c.group.clone(),
                kind: SeriesKind::Line,
                points: c
                    .values
                    .iter()
                    .enumerate()
                    .map(|(k, v)| [100.0 * k as f64 / f, *v])
                    .collect(),
            }
        })
        .collect();
    render(&Chart {
        title: format!("{channel}: mean over each {attribute} group"),
        x_label: "cycle (%)".into(),
        y_label: format!("{channel} ({unit})"),
        series,
        ..Chart::default()
    })
}

/// The mean autocorrelation A(tau) for tau = 0, 1, ... frames, with the
/// chosen period (frames, may be fractional) marked; with `frame_time`
/// (seconds) the marker also gives the period in seconds.
pub fn autocorrelation(curve: &[f64], period_frames: f64, frame_time: Option<f64>) -> String {
    let seconds = frame_time
        .filter(|t| t.is_finite() && *t > 0.0)
        .map(|t| format!(" ({:.3} s)", period_frames * t))
        .unwrap_or_default();
    render(&Chart {
        title: "Mean autocorrelation of the kept channels".into(),
        x_label: "lag (frames)".into(),
        y_label: "autocorrelation".into(),
        series: vec![Series {
            name: "A(tau)".into(),
            kind: SeriesKind::Line,
            points: curve
                .iter()
                .enumerate()
                .map(|(k, a)| [k as f64, *a])
                .collect(),
        }],
        markers: vec![Marker {
            x: period_frames,
            label: format!("period {period_frames:.1} frames{seconds}"),
        }],
        y_from_zero: true,
        ..Chart::default()
    })
}

/// One channel before and after an edit, on the output's frame index.
#[derive(Debug, Clone, PartialEq)]
pub struct EditCurves {
    /// What was done, e.g. `"Loop (lagrange)"`.
    pub title: String,
    /// The channel shown, e.g. `"Spine.Xrotation"`.
    pub channel: String,
    /// Unit of the values, e.g. `"degrees"`.
    pub unit: String,
    /// The channel without seam repair (plain repeat or concatenation).
    pub before: Vec<f64>,
    /// The channel of the edited clip.
    pub after: Vec<f64>,
    /// Output frames where a seam lies (the first frame after it).
    pub seams: Vec<f64>,
}

/// The channel curves before and after an edit, seams marked.
pub fn edit_curves(c: &EditCurves) -> String {
    let line = |name: &str, v: &[f64]| Series {
        name: name.into(),
        kind: SeriesKind::Line,
        points: v.iter().enumerate().map(|(k, y)| [k as f64, *y]).collect(),
    };
    render(&Chart {
        title: format!("{}: {}", c.title, c.channel),
        x_label: "frame".into(),
        y_label: format!("{} ({})", c.channel, c.unit),
        series: vec![line("before", &c.before), line("after", &c.after)],
        markers: c
            .seams
            .iter()
            .map(|&x| Marker {
                x,
                label: "seam".into(),
            })
            .collect(),
        ..Chart::default()
    })
}
