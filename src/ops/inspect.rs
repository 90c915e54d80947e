//! Inspect: a clip's skeleton and timing (`POST /v1/inspect`,
//! `motionsmith inspect`).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::OutputOptions;
use crate::domain::bvh::Bvh;

/// JSON request of the one-clip endpoints that take no options but the
/// output's.
#[derive(Debug, Deserialize, ToSchema)]
pub struct BvhRequest {
    /// The clip as BVH text.
    pub bvh: String,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// Inspect takes no options.
#[derive(Debug, Default, Deserialize)]
pub struct NoOptions {}

/// A clip's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct InspectResponse {
    /// Name of the root joint.
    pub root: String,
    /// Every joint in file (depth-first) order.
    pub joints: Vec<JointSummary>,
    /// Number of frames.
    pub frames: usize,
    /// Seconds per frame.
    pub frame_time: f64,
    /// `frames * frame_time`, in seconds.
    pub duration_s: f64,
    /// Channels per frame over all joints.
    pub channel_count: usize,
}

/// One joint of a clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JointSummary {
    /// The name as the file spells it.
    pub name: String,
    /// Name of the parent joint; `null` for the root.
    pub parent: Option<String>,
    /// Offset from the parent, in the file's length unit.
    pub offset: [f64; 3],
    /// Channel names in file order (`Xposition` ... `Zrotation`).
    pub channels: Vec<String>,
    /// Offset of the joint's End Site, if it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_site: Option<[f64; 3]>,
}

impl From<&Bvh> for InspectResponse {
    fn from(clip: &Bvh) -> Self {
        let joints = clip
            .joints
            .iter()
            .map(|j| JointSummary {
                name: j.name.clone(),
                parent: j.parent.map(|p| clip.joints[p].name.clone()),
                offset: j.offset,
                channels: j.channels.iter().map(|c| c.name().to_string()).collect(),
                end_site: j.end_site,
            })
            .collect();
        InspectResponse {
            root: clip
                .joints
                .first()
                .map(|j| j.name.clone())
                .unwrap_or_default(),
            joints,
            frames: clip.frames,
            frame_time: clip.frame_time,
            duration_s: clip.duration_s(),
            channel_count: clip.channel_count(),
        }
    }
}
