//! glTF 2.0 output of a clip, as a glTF JSON document with its buffer
//! embedded (base64 data URI) or as binary GLB: what web front ends and
//! game engines load natively. Bytes in memory; reading glTF back is not
//! offered (BVH stays the lossless format).
//!
//! The scene: one node per joint (named as the joint, in file order) whose
//! translation is the joint's rest translation in metres, End Sites as leaf
//! nodes named `<joint>_end`, a skin whose joints are the joint nodes (the
//! inverse bind matrices of the rest pose: every rotation identity) and one
//! animation:
//! - a rotation channel on every joint with rotation channels: unit
//!   quaternions of the product of its axis rotations in its own channel
//!   order (as [`crate::domain::motion::rotation`] reads them), the sign
//!   kept continuous along time;
//! - a translation channel on every joint whose position channels vary;
//!   position channels that hold one value become the node's translation
//!   (forward kinematics takes position channels in place of `OFFSET`);
//! - LINEAR samplers over times in seconds from 0, frame `f` at
//!   `f * frame_time`, plus one key at `frames * frame_time` holding the
//!   last frame, so that the animation lasts `frames * frame_time` as the
//!   clip does (each frame shows for one frame time).
//!
//! Lengths are the clip's unit times [`GltfOptions::unit_scale`] (metres
//! per unit; glTF's unit is the metre): 0.01 for centimetres (the Bandai
//! Namco data and the synthetic Bandai-like skeleton), about 0.0564 for the
//! CMU skeleton's unit (1/0.45 inch). Floats are 32-bit, as glTF has them.
//!
//! ```
//! use motionsmith::domain::gltf::{self, GltfOptions};
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let clip = walker(&WalkerParams { frames: 30, ..Default::default() }).unwrap();
//! let glb = gltf::write_glb(&clip, &GltfOptions::default(), None).unwrap();
//! assert_eq!(&glb[..4], b"glTF");
//! assert_eq!(u32::from_le_bytes([glb[8], glb[9], glb[10], glb[11]]) as usize, glb.len());
//! ```

mod buffer;

use base64::Engine;
use gltf_json as json;
use json::validation::Checked::Valid;
use nalgebra::UnitQuaternion;
use serde_json::value::RawValue;

use crate::domain::bvh::{Bvh, ChannelKind};
use crate::domain::motion::local_translation;
use crate::domain::motion::rotation::axis_quat;
use buffer::BinaryBuffer;

/// Metres per length unit of a clip by default: centimetres, the unit of
/// the Bandai Namco data and of the synthetic Bandai-like skeleton.
pub const DEFAULT_UNIT_SCALE: f64 = 0.01;

/// How a clip becomes glTF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GltfOptions {
    /// Metres per length unit of the clip (default 0.01: centimetres);
    /// finite and above 0.
    pub unit_scale: f64,
}

impl Default for GltfOptions {
    fn default() -> Self {
        GltfOptions {
            unit_scale: DEFAULT_UNIT_SCALE,
        }
    }
}

/// Why a clip could not be written as glTF.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GltfError {
    #[error("`unit_scale` is {value}; it must be a finite number above 0 (metres per length unit)")]
    InvalidUnitScale { value: f64 },
    #[error(
        "a length of joint `{joint}` is {value} m after `unit_scale`, beyond what glTF's 32-bit floats hold"
    )]
    OutOfRange { joint: String, value: f64 },
    #[error(
        "frame time {frame_time} s is too fine for {frames} frames: glTF's 32-bit key times would not increase"
    )]
    TimesNotIncreasing { frame_time: f64, frames: usize },
    #[error("the glTF document could not be written: {message}")]
    Serialize { message: String },
}

/// The clip as a glTF JSON document (UTF-8 bytes) with its buffer embedded
/// as a base64 data URI; `extras` (a JSON value) goes into the document's
/// top-level `extras`.
pub fn write_gltf(
    clip: &Bvh,
    options: &GltfOptions,
    extras: Option<Box<RawValue>>,
) -> Result<Vec<u8>, GltfError> {
    let (mut root, bin) = build(clip, options, extras)?;
    if let Some(buffer) = root.buffers.first_mut() {
        let data = base64::engine::general_purpose::STANDARD.encode(&bin);
        buffer.uri = Some(format!("data:application/octet-stream;base64,{data}"));
    }
    root.to_vec().map_err(serialize_error)
}

/// The clip as binary glTF (GLB, `model/gltf-binary`): the JSON chunk and
/// the binary chunk; `extras` as for [`write_gltf`].
pub fn write_glb(
    clip: &Bvh,
    options: &GltfOptions,
    extras: Option<Box<RawValue>>,
) -> Result<Vec<u8>, GltfError> {
    let (root, mut bin) = build(clip, options, extras)?;
    let mut json = root.to_vec().map_err(serialize_error)?;
    // Chunks are 4-byte aligned: JSON padded with spaces, binary with zeros.
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let bin_chunk = if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = 12 + 8 + json.len() + bin_chunk;
    let length = |n: usize| {
        u32::try_from(n).map_err(|_| GltfError::Serialize {
            message: format!("{n} bytes exceed GLB's 4 GiB"),
        })
    };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&length(total)?.to_le_bytes());
    out.extend_from_slice(&length(json.len())?.to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&length(bin.len())?.to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    Ok(out)
}

fn serialize_error(e: impl std::fmt::Display) -> GltfError {
    GltfError::Serialize {
        message: e.to_string(),
    }
}

/// The document (buffer without URI) and its binary buffer.
fn build(
    clip: &Bvh,
    options: &GltfOptions,
    extras: Option<Box<RawValue>>,
) -> Result<(json::Root, Vec<u8>), GltfError> {
    let scale = options.unit_scale;
    if !(scale.is_finite() && scale > 0.0) {
        return Err(GltfError::InvalidUnitScale { value: scale });
    }
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some("motionsmith".into()),
            version: "2.0".into(),
            ..Default::default()
        },
        extras,
        ..Default::default()
    };
    let mut bin = BinaryBuffer::default();
    let n = clip.joints.len();
    let offsets = clip.channel_offsets();
    let cc = clip.channel_count();
    let joint_values = |j: usize, f: usize| {
        let start = f * cc + offsets[j];
        &clip.values[start..start + clip.joints[j].channels.len()]
    };
    let metres = |j: usize, t: [f64; 3]| -> Result<[f32; 3], GltfError> {
        let mut out = [0f32; 3];
        for (o, v) in out.iter_mut().zip(t) {
            let value = v * scale;
            *o = value as f32;
            if !o.is_finite() {
                return Err(GltfError::OutOfRange {
                    joint: clip.joints[j].name.clone(),
                    value,
                });
            }
        }
        Ok(out)
    };

    // Which joints move along their position channels.
    let moves: Vec<bool> = (0..n)
        .map(|j| {
            let joint = &clip.joints[j];
            joint.channels.iter().enumerate().any(|(i, ch)| {
                ch.kind == ChannelKind::Position
                    && (1..clip.frames).any(|f| joint_values(j, f)[i] != joint_values(j, 0)[i])
            })
        })
        .collect();
    // Rest translations: the OFFSET of a joint that moves, else what
    // forward kinematics uses in every frame.
    let mut rest = Vec::with_capacity(n);
    for (j, joint) in clip.joints.iter().enumerate() {
        let t = if moves[j] || clip.frames == 0 {
            joint.offset
        } else {
            local_translation(joint, joint_values(j, 0))
        };
        rest.push(metres(j, t)?);
    }

    // Nodes: the joints first (node j is joint j), then the End Sites.
    let mut children: Vec<Vec<json::Index<json::Node>>> = vec![Vec::new(); n];
    for (j, joint) in clip.joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            children[p].push(json::Index::new(index_u32(j)?));
        }
    }
    let mut end_nodes = Vec::new();
    for (j, joint) in clip.joints.iter().enumerate() {
        if let Some(end) = joint.end_site {
            children[j].push(json::Index::new(index_u32(n + end_nodes.len())?));
            end_nodes.push(json::Node {
                name: Some(format!("{}_end", joint.name)),
                translation: Some(metres(j, end)?),
                ..Default::default()
            });
        }
    }
    for ((joint, t), kids) in clip.joints.iter().zip(&rest).zip(children) {
        root.nodes.push(json::Node {
            name: Some(joint.name.clone()),
            translation: Some(*t),
            children: (!kids.is_empty()).then_some(kids),
            ..Default::default()
        });
    }
    root.nodes.extend(end_nodes);
    let roots = (0..n)
        .filter(|&j| clip.joints[j].parent.is_none())
        .map(|j| index_u32(j).map(json::Index::new))
        .collect::<Result<Vec<_>, _>>()?;
    root.scenes.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: roots.clone(),
    });
    root.scene = Some(json::Index::new(0));

    // The skin: inverse bind matrices of the rest pose (translations only).
    let mut world: Vec<[f32; 3]> = Vec::with_capacity(n);
    let mut matrices = Vec::with_capacity(16 * n);
    for (j, joint) in clip.joints.iter().enumerate() {
        let base = joint.parent.map_or([0.0; 3], |p| world[p]);
        let w = [
            base[0] + rest[j][0],
            base[1] + rest[j][1],
            base[2] + rest[j][2],
        ];
        world.push(w);
        // Column-major, the translation in the last column.
        matrices.extend_from_slice(&[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        matrices.extend_from_slice(&[-w[0], -w[1], -w[2], 1.0]);
    }
    if n > 0 {
        let ibm = bin.accessor(&mut root, &matrices, json::accessor::Type::Mat4, None);
        root.skins.push(json::Skin {
            extensions: None,
            extras: Default::default(),
            inverse_bind_matrices: Some(ibm),
            joints: (0..n)
                .map(|j| index_u32(j).map(json::Index::new))
                .collect::<Result<_, _>>()?,
            name: None,
            skeleton: roots.first().copied(),
        });
    }

    if clip.frames > 0 {
        animate(clip, &mut root, &mut bin, &moves, &metres, &joint_values)?;
    }
    let bytes = bin.into_bytes();
    if !bytes.is_empty() {
        root.buffers.push(json::Buffer {
            byte_length: bytes.len().into(),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
    }
    Ok((root, bytes))
}

/// The animation: one time accessor shared by every sampler, a rotation
/// channel per rotating joint, a translation channel per moving joint.
fn animate<'a>(
    clip: &'a Bvh,
    root: &mut json::Root,
    bin: &mut BinaryBuffer,
    moves: &[bool],
    metres: &dyn Fn(usize, [f64; 3]) -> Result<[f32; 3], GltfError>,
    joint_values: &dyn Fn(usize, usize) -> &'a [f64],
) -> Result<(), GltfError> {
    let frames = clip.frames;
    // Keys 0..=frames: the last holds the last frame (see the module docs).
    let times: Vec<f32> = (0..=frames)
        .map(|f| (f as f64 * clip.frame_time) as f32)
        .collect();
    if times.windows(2).any(|w| w[1] <= w[0]) {
        return Err(GltfError::TimesNotIncreasing {
            frame_time: clip.frame_time,
            frames,
        });
    }
    let last = times[frames];
    let input = bin.accessor(
        root,
        &times,
        json::accessor::Type::Scalar,
        Some(([0.0], [last])),
    );
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut add = |output, node: usize, path| -> Result<(), GltfError> {
        channels.push(json::animation::Channel {
            sampler: json::Index::new(index_u32(samplers.len())?),
            target: json::animation::Target {
                extensions: None,
                extras: Default::default(),
                node: json::Index::new(index_u32(node)?),
                path: Valid(path),
            },
            extensions: None,
            extras: Default::default(),
        });
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: Default::default(),
            input,
            interpolation: Valid(json::animation::Interpolation::Linear),
            output,
        });
        Ok(())
    };
    for (j, joint) in clip.joints.iter().enumerate() {
        if joint.channels.iter().any(|c| c.is_rotation()) {
            let mut quats = Vec::with_capacity(4 * (frames + 1));
            let mut previous: Option<UnitQuaternion<f64>> = None;
            for f in 0..frames {
                let mut q = UnitQuaternion::identity();
                for (ch, &v) in joint.channels.iter().zip(joint_values(j, f)) {
                    if ch.is_rotation() {
                        q *= axis_quat(ch.axis, v);
                    }
                }
                // q and -q are one rotation: keep the hemisphere of the
                // previous key so that interpolation takes the short way.
                if previous.is_some_and(|p| p.coords.dot(&q.coords) < 0.0) {
                    q = UnitQuaternion::new_unchecked(-q.into_inner());
                }
                let c = q.coords;
                quats.extend_from_slice(&[c.x as f32, c.y as f32, c.z as f32, c.w as f32]);
                previous = Some(q);
            }
            let hold: [f32; 4] = quats[quats.len() - 4..].try_into().unwrap_or([0.0; 4]);
            quats.extend_from_slice(&hold);
            let output = bin.accessor(root, &quats, json::accessor::Type::Vec4, None);
            add(output, j, json::animation::Property::Rotation)?;
        }
        if moves[j] {
            let mut positions = Vec::with_capacity(3 * (frames + 1));
            for f in 0..frames {
                positions
                    .extend_from_slice(&metres(j, local_translation(joint, joint_values(j, f)))?);
            }
            let hold: [f32; 3] = positions[positions.len() - 3..]
                .try_into()
                .unwrap_or([0.0; 3]);
            positions.extend_from_slice(&hold);
            let output = bin.accessor(root, &positions, json::accessor::Type::Vec3, None);
            add(output, j, json::animation::Property::Translation)?;
        }
    }
    if !channels.is_empty() {
        root.animations.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels,
            name: Some("clip".into()),
            samplers,
        });
    }
    Ok(())
}

/// A glTF index (32-bit).
fn index_u32(i: usize) -> Result<u32, GltfError> {
    u32::try_from(i).map_err(|_| GltfError::Serialize {
        message: format!("index {i} exceeds glTF's 32-bit indices"),
    })
}

#[cfg(test)]
mod tests;
