//! Mirror: a clip reflected left for right (`domain::mirror`), behind
//! `POST /v1/mirror` and `motionsmith mirror`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::{ClipAnswer, OutputOptions};
use super::problem::Problem;
use crate::domain::bvh::{Axis, Bvh};
use crate::domain::mirror::{self, MirrorError, MirrorOptions};

impl From<MirrorError> for Problem {
    fn from(e: MirrorError) -> Self {
        Problem::unprocessable(e.to_string()).with_type("mirror/unusable-input")
    }
}

/// A world axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum MirrorAxis {
    X,
    Y,
    Z,
}

impl From<MirrorAxis> for Axis {
    fn from(a: MirrorAxis) -> Axis {
        match a {
            MirrorAxis::X => Axis::X,
            MirrorAxis::Y => Axis::Y,
            MirrorAxis::Z => Axis::Z,
        }
    }
}

impl From<Axis> for MirrorAxis {
    fn from(a: Axis) -> MirrorAxis {
        match a {
            Axis::X => MirrorAxis::X,
            Axis::Y => MirrorAxis::Y,
            Axis::Z => MirrorAxis::Z,
        }
    }
}

/// Options of `POST /v1/mirror`.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct MirrorParams {
    /// Left/right pairs of joint names, `[left, right]` (JSON only);
    /// default: found by name (`_L`/`_R`, `Left`/`Right`, `l`/`r`
    /// prefixes as in `lhumerus`). Given pairs are the only ones swapped.
    #[serde(default)]
    pub pairs: Option<Vec<[String; 2]>>,
    /// The world axis the reflection negates (`x`, `y` or `z`); default:
    /// the horizontal axis nearest the pairs' mean left-to-right direction.
    #[serde(default)]
    pub axis: Option<MirrorAxis>,
}

/// JSON request of `POST /v1/mirror`.
#[derive(Debug, Deserialize, ToSchema)]
pub struct MirrorRequest {
    /// The clip as BVH text.
    pub bvh: String,
    #[serde(flatten)]
    pub options: MirrorParams,
    #[serde(flatten)]
    pub output: OutputOptions,
}

/// What the mirror did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MirrorReport {
    /// The pairs swapped, `[left, right]`.
    pub pairs: Vec<[String; 2]>,
    /// Joints mirrored onto themselves (the body's middle).
    pub unpaired: Vec<String>,
    /// Joints under a paired parent without a partner of their own: kept
    /// as they are.
    pub unmatched: Vec<String>,
    /// The world axis negated.
    pub axis: MirrorAxis,
    /// The mean left-to-right direction found (unit vector), when `axis`
    /// was not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sideways: Option<[f64; 3]>,
    /// Joints whose local frame needed a half turn to meet its partner's
    /// (rigs whose right-side bones point the other way along their axis).
    pub turned_frames: Vec<String>,
}

impl MirrorParams {
    /// The domain's options.
    pub fn options(&self) -> MirrorOptions {
        MirrorOptions {
            pairs: self
                .pairs
                .as_ref()
                .map(|p| p.iter().map(|[l, r]| (l.clone(), r.clone())).collect()),
            axis: self.axis.map(Axis::from),
        }
    }

    /// The operation behind `POST /v1/mirror` (and `motionsmith mirror`).
    pub fn mirror(&self, clip: &Bvh) -> Result<ClipAnswer<MirrorReport>, Problem> {
        let (out, r) = mirror::mirror(clip, &self.options())?;
        Ok(ClipAnswer {
            clip: out,
            report: MirrorReport {
                pairs: r.pairs.into_iter().map(|(l, r)| [l, r]).collect(),
                unpaired: r.unpaired,
                unmatched: r.unmatched,
                axis: r.axis.into(),
                sideways: r.sideways,
                turned_frames: r.turned_frames,
            },
            plot: None,
        })
    }
}
