//! What a clip-producing operation answers: the clip, its report and, when
//! asked, an SVG chart. The service renders it as JSON or BVH text; the CLI
//! writes it to files.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::problem::Problem;
use crate::domain::bvh::{self, Bvh};

/// The answer format a client asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ClipFormat {
    /// `{"bvh": "...", "report": {...}}`.
    #[default]
    Json,
    /// The BVH text alone (`text/plain`).
    Bvh,
}

/// What a clip-producing operation made: the clip, its report and, when
/// the request set `plot`, an SVG chart.
#[derive(Debug, Clone)]
pub struct ClipAnswer<R> {
    pub clip: Bvh,
    pub report: R,
    pub plot: Option<String>,
}

impl<R: Serialize> ClipAnswer<R> {
    /// The bytes of the JSON answer `{"bvh", "report", "plot"?}` (CPU
    /// work: writing a long clip takes time).
    pub fn json(&self) -> Result<Vec<u8>, Problem> {
        clip_json(bvh::write(&self.clip), &self.report, self.plot.clone())
    }
}

/// The JSON answer of a clip-producing endpoint.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ClipResponse<R> {
    /// The resulting clip as BVH text.
    pub bvh: String,
    /// What the operation did.
    pub report: R,
    /// SVG chart of the operation, only when the request set `plot` (on
    /// extract-cycle, loop and connect): see those operations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plot: Option<String>,
}

/// The bytes of the JSON answer of a clip-producing operation, from the
/// clip's BVH `text`.
pub fn clip_json<R: Serialize>(
    text: String,
    report: &R,
    plot: Option<String>,
) -> Result<Vec<u8>, Problem> {
    serde_json::to_vec(&ClipResponse {
        bvh: text,
        report,
        plot,
    })
    .map_err(Problem::internal)
}
