//! Server-side SVG charts of the paper's figures, hand-written (no browser,
//! no plotting crate): a small line / scatter / bar renderer ([`render`])
//! and the plot kinds built on it:
//!
//! - [`scree`]: explained variance per component;
//! - [`scores`]: clip scores on two components coloured by a label (figs. 1-2);
//! - [`importance`]: per joint-axis importance of one component (fig. 4);
//! - [`group_means`]: group-mean curves of one channel over the cycle (fig. 5);
//! - [`autocorrelation`]: A(tau) with the chosen period marked (fig. 6);
//! - [`edit_curves`]: one channel before and after a loop or connect, with
//!   the seams marked (figs. 9, 11, 13).
//!
//! [`model`] derives the data of the first four from a trained
//! [`GaitModel`](crate::domain::gait::GaitModel); [`cycle_plot`],
//! [`loop_plot`] and [`connect_plot`] draw the last two from an extraction
//! report or from the clips of an edit. Each series is one `<g class="series ...">` element, the vertical
//! markers are `<line class="marker">`, both axes carry a label with its
//! unit. Output is deterministic and every coordinate is finite.
//!
//! ```
//! use motionsmith::domain::plot;
//! let svg = plot::autocorrelation(&[1.0, 0.5, -0.2, 0.4, 0.9, 0.4], 4.0, Some(1.0 / 30.0));
//! assert!(svg.starts_with("<svg"));
//! assert_eq!(svg.matches("<g class=\"series").count(), 1);
//! assert!(svg.contains("lag (frames)"));
//! ```

mod clips;
mod kinds;
pub mod model;
mod svg;
#[cfg(test)]
mod tests;

pub use clips::{connect_plot, cycle_plot, loop_plot, pick_channel};
pub use kinds::{
    EditCurves, GroupCurve, ScorePoint, UNLABELLED, autocorrelation, edit_curves, group_means,
    importance, scores, scree,
};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesKind {
    /// A polyline through the points; a non-finite point breaks the line.
    Line,
    /// One dot per point.
    Points,
    /// One bar per point, from zero to y, at category x (0, 1, ...).
    Bars,
}

impl SeriesKind {
    fn class(self) -> &'static str {
        match self {
            SeriesKind::Line => "line",
            SeriesKind::Points => "points",
            SeriesKind::Bars => "bars",
        }
    }
}

/// One named set of points `[x, y]` in data units.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub kind: SeriesKind,
    pub points: Vec<[f64; 2]>,
}

/// A vertical line at `x` (data units) with a short label: a seam, a period.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub x: f64,
    pub label: String,
}

/// Everything a chart shows. Axis labels carry their unit, e.g.
/// `"lag (frames)"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Names of the categories at x = 0, 1, ... (bar charts); the x axis then
    /// shows these instead of numeric ticks.
    pub x_categories: Option<Vec<String>>,
    pub series: Vec<Series>,
    pub markers: Vec<Marker>,
    /// Include y = 0 in the value range (bars always do).
    pub y_from_zero: bool,
}

/// Renders a chart as a standalone SVG document (UTF-8 text).
pub fn render(chart: &Chart) -> String {
    svg::render(chart)
}

/// Why the data for a plot could not be assembled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    #[error("component {component} does not exist; the model has components 1..={available}")]
    NoComponent { component: usize, available: usize },
    #[error("the model has no attribute `{attribute}`; it knows: {known}")]
    NoAttribute { attribute: String, known: String },
    #[error("no channel `{channel}`; channels look like `{example}`")]
    NoChannel { channel: String, example: String },
    #[error("the clip has no rotation channel to plot")]
    NoRotationChannel,
    #[error("the model is malformed: {reason}")]
    BadModel { reason: String },
}
