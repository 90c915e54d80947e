//! What a clip-producing operation answers: the clip, its report and, when
//! asked, an SVG chart, encoded as the client asked: JSON, BVH text (the
//! lossless or the portable form), glTF JSON or GLB. The service sends the
//! encoded bytes; the CLI writes them to files.

use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::problem::Problem;
use crate::domain::bvh::{self, Bvh};
use crate::domain::gltf::{self, GltfError, GltfOptions};

/// The answer format a client asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ClipFormat {
    /// `{"bvh": "...", "report": {...}}`.
    #[default]
    Json,
    /// The BVH text alone (`text/plain`).
    Bvh,
    /// glTF 2.0 JSON with the buffer embedded as base64 (`model/gltf+json`),
    /// the report in the document's `extras`.
    Gltf,
    /// Binary glTF (`model/gltf-binary`), the report in the JSON chunk's
    /// `extras`.
    Glb,
}

impl ClipFormat {
    /// The media type of an answer in this format.
    pub const fn media_type(self) -> &'static str {
        match self {
            ClipFormat::Json => "application/json",
            ClipFormat::Bvh => "text/plain; charset=utf-8",
            ClipFormat::Gltf => "model/gltf+json",
            ClipFormat::Glb => "model/gltf-binary",
        }
    }
}

/// Which BVH text a clip answer holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum BvhForm {
    /// The clip as the operation made it, written losslessly (a Bandai
    /// clip keeps its 6 channels on every joint).
    #[default]
    Lossless,
    /// The same motion in a form that readers which add position channels
    /// to OFFSET (three.js's `BVHLoader`) and readers which replace OFFSET
    /// by them agree on: constant position channels of non-root joints
    /// folded into OFFSET, every joint that keeps position channels with a
    /// zero OFFSET.
    Portable,
}

/// How a clip answer is encoded: JSON fields beside the request's own, or
/// query parameters (the query wins over the body).
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, ToSchema, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct OutputOptions {
    /// `json` (`{bvh, report}`), `bvh` (the BVH text alone), `gltf` (glTF
    /// JSON, buffer embedded) or `glb` (binary glTF); with `gltf` and
    /// `glb` the report (and `plot`) go into the document's `extras`.
    /// Default: `json`, or `bvh` when `Accept` prefers `text/plain`
    /// (synth: `bvh`).
    #[serde(default)]
    pub format: Option<ClipFormat>,
    /// `lossless` (default) or `portable`: which BVH text the `bvh` and
    /// `json` formats hold. Lossless on every endpoint, so that an answer
    /// has its input's skeleton and channels and can go back into connect
    /// or blend with the clips it came from; ask for `portable` for a
    /// reader such as three.js's `BVHLoader`.
    #[serde(default)]
    pub bvh_form: Option<BvhForm>,
    /// Metres per length unit of the clip, for `gltf` and `glb` (default
    /// 0.01: centimetres, as the Bandai Namco data and the synthetic
    /// `bandai` skeleton; the synthetic `cmu` skeleton's unit is about
    /// 0.056444 m, CMU's 1/0.45 inch).
    #[serde(default)]
    #[param(exclusive_minimum = 0.0)]
    #[schema(exclusive_minimum = 0.0)]
    pub unit_scale: Option<f64>,
}

/// A GLB answer in the OpenAPI document: binary glTF 2.0 bytes.
#[derive(ToSchema)]
#[schema(value_type = String, format = Binary)]
#[allow(dead_code)]
pub struct GlbFile(Vec<u8>);

/// A glTF answer in the OpenAPI document: a glTF 2.0 JSON document whose
/// buffer is embedded as a base64 data URI.
#[derive(ToSchema)]
#[schema(value_type = Object)]
#[allow(dead_code)]
pub struct GltfDocument(serde_json::Value);

/// A resolved output: every option decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    pub format: ClipFormat,
    pub bvh_form: BvhForm,
    pub gltf: GltfOptions,
}

impl OutputOptions {
    /// Each option from `self`, else from `fallback`.
    pub fn or(self, fallback: &OutputOptions) -> OutputOptions {
        OutputOptions {
            format: self.format.or(fallback.format),
            bvh_form: self.bvh_form.or(fallback.bvh_form),
            unit_scale: self.unit_scale.or(fallback.unit_scale),
        }
    }

    /// The output, `default_format` where no format was asked for.
    pub fn resolve(&self, default_format: ClipFormat) -> Output {
        Output {
            format: self.format.unwrap_or(default_format),
            bvh_form: self.bvh_form.unwrap_or_default(),
            gltf: GltfOptions {
                unit_scale: self.unit_scale.unwrap_or(gltf::DEFAULT_UNIT_SCALE),
            },
        }
    }
}

/// An encoded answer: its bytes and their media type.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoded {
    pub bytes: Vec<u8>,
    pub media_type: &'static str,
}

impl Output {
    /// The clip's BVH text in the asked form.
    pub fn bvh_text(&self, clip: &Bvh) -> String {
        match self.bvh_form {
            BvhForm::Lossless => bvh::write(clip),
            BvhForm::Portable => bvh::write(&bvh::portable(clip)),
        }
    }

    /// The clip alone in a clip format (BVH text, glTF or GLB); `json`
    /// is the caller's own document (inspect's summary), given as `json`.
    pub fn encode_clip(
        &self,
        clip: &Bvh,
        json: impl FnOnce() -> Result<Vec<u8>, Problem>,
    ) -> Result<Encoded, Problem> {
        self.check()?;
        let bytes = match self.format {
            ClipFormat::Json => json()?,
            ClipFormat::Bvh => self.bvh_text(clip).into_bytes(),
            ClipFormat::Gltf => gltf::write_gltf(clip, &self.gltf, None)?,
            ClipFormat::Glb => gltf::write_glb(clip, &self.gltf, None)?,
        };
        Ok(self.encoded(bytes))
    }

    /// A `unit_scale` that is no length is refused whatever the format,
    /// so a request is valid or not by its own options.
    pub fn check(&self) -> Result<(), Problem> {
        let u = self.gltf.unit_scale;
        if u.is_finite() && u > 0.0 {
            Ok(())
        } else {
            Err(GltfError::InvalidUnitScale { value: u }.into())
        }
    }

    fn encoded(&self, bytes: Vec<u8>) -> Encoded {
        Encoded {
            bytes,
            media_type: self.format.media_type(),
        }
    }
}

impl From<GltfError> for Problem {
    fn from(e: GltfError) -> Self {
        let detail = e.to_string();
        match e {
            GltfError::InvalidUnitScale { .. } => Problem::unprocessable(detail)
                .with_type("gltf/invalid-unit-scale")
                .in_field("unit_scale"),
            GltfError::Serialize { .. } => Problem::internal(detail),
            _ => Problem::unprocessable(detail).with_type("gltf/unrepresentable"),
        }
    }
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
    /// The bytes of the JSON answer `{"bvh", "report", "plot"?}` with the
    /// lossless BVH (CPU work: writing a long clip takes time).
    pub fn json(&self) -> Result<Vec<u8>, Problem> {
        clip_json(bvh::write(&self.clip), &self.report, self.plot.clone())
    }

    /// The answer in the asked output (CPU work).
    pub fn encode(&self, output: &Output) -> Result<Encoded, Problem> {
        output.check()?;
        let bytes = match output.format {
            ClipFormat::Json => {
                clip_json(output.bvh_text(&self.clip), &self.report, self.plot.clone())?
            }
            ClipFormat::Bvh => output.bvh_text(&self.clip).into_bytes(),
            ClipFormat::Gltf => gltf::write_gltf(&self.clip, &output.gltf, Some(self.extras()?))?,
            ClipFormat::Glb => gltf::write_glb(&self.clip, &output.gltf, Some(self.extras()?))?,
        };
        Ok(output.encoded(bytes))
    }

    /// The glTF `extras`: `{"report": ..., "plot"?: "<svg>"}`.
    fn extras(&self) -> Result<Box<serde_json::value::RawValue>, Problem> {
        #[derive(Serialize)]
        struct Extras<'a, R> {
            report: &'a R,
            #[serde(skip_serializing_if = "Option::is_none")]
            plot: Option<&'a str>,
        }
        serde_json::value::to_raw_value(&Extras {
            report: &self.report,
            plot: self.plot.as_deref(),
        })
        .map_err(Problem::internal)
    }
}

/// The JSON answer of a clip-producing endpoint.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ClipResponse<R> {
    /// The resulting clip as BVH text (`bvh_form`: lossless by default).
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
