//! Blend two or more clips of one skeleton: each is time-normalised to a
//! common frame count (linear resampling of the continuous channels), then
//! mixed frame by frame with normalised weights: joint rotations as
//! quaternions (slerp, or a normalised weighted average, after aligning
//! every quaternion to the first clip's hemisphere), everything else as a
//! weighted mean. Euler triples are written back on the first clip's
//! branch, so a clip blended with itself is that clip. Before the time
//! normalisation the clips can be aligned in time ([`super::align`]):
//! cycles by phase (the default for clips that are each one cycle), open
//! clips by their footsteps (the default for walks) or by dynamic time
//! warping.

use nalgebra::{Quaternion, UnitQuaternion};

use crate::domain::bvh::Bvh;
use crate::domain::contact::FeetSpec;
use crate::domain::motion::rotation::{euler_to_quat, joint_rotation_order, quat_to_euler};
use crate::domain::motion::{
    clip_from_columns, continuous_euler, resample_linear, unwrapped_columns,
};

use super::align::{
    BlendAlign, ClipAlignment, DTW_BAND, DTW_MAX_CELLS, StepTimeline, footprint_drift, is_cycle,
    match_headings, phase_offset, pose_channels, sample_at, shift_cycle, strike_events,
    strike_offset, strike_phases, warp_times,
};
use super::connect::check_same_skeleton;
use super::floor::{FloorReport, inputs_floor, lift_onto_floor};
use super::{DEFAULT_MAX_FRAMES, EditError};

/// How rotations are mixed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BlendRotation {
    /// Slerp, extended to several clips by folding them in one at a time
    /// with weight w_k / (w_1 + ... + w_k).
    #[default]
    Slerp,
    /// Weighted sum of hemisphere-aligned quaternions, normalised.
    Average,
}

/// Settings of [`blend`].
#[derive(Debug, Clone, PartialEq)]
pub struct BlendOptions {
    /// Common frame count; default the weighted mean of the clips' lengths
    /// (registered by footsteps: the registered stretch at the clips' mean
    /// step rate).
    pub frames: Option<usize>,
    pub rotation: BlendRotation,
    /// Largest output, frames.
    pub max_frames: usize,
    /// Keep the blend on the inputs' common floor (the feet found by these
    /// names): the root is lifted where the blend's feet go deeper under it
    /// than the inputs' own feet go. Default off.
    pub keep_floor: Option<FeetSpec>,
    /// Time alignment before mixing (default [`BlendAlign::Auto`]).
    pub align: BlendAlign,
}

impl Default for BlendOptions {
    fn default() -> Self {
        BlendOptions {
            frames: None,
            rotation: BlendRotation::Slerp,
            max_frames: DEFAULT_MAX_FRAMES,
            keep_floor: None,
            align: BlendAlign::Auto,
        }
    }
}

/// What [`blend`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct BlendReport {
    /// Frames of the result.
    pub frames: usize,
    /// The weights after normalisation to sum 1.
    pub weights: Vec<f64>,
    /// Frames of each input.
    pub source_frames: Vec<usize>,
    pub rotation: BlendRotation,
    /// How the blend was kept on the inputs' floor, when asked and the
    /// clips have legs.
    pub floor: Option<FloorReport>,
    /// The alignment made: [`BlendAlign::Phase`], [`BlendAlign::Steps`],
    /// [`BlendAlign::Dtw`] or [`BlendAlign::Off`].
    pub align: BlendAlign,
    /// How each clip was moved in time (the first never is).
    pub alignment: Vec<ClipAlignment>,
    /// How far each clip was turned about the vertical onto the first
    /// clip's heading, degrees (aligned by phase or footsteps; else 0).
    pub heading_turns_deg: Vec<f64>,
}

fn mix(qs: &[UnitQuaternion<f64>], w: &[f64], how: BlendRotation) -> UnitQuaternion<f64> {
    let q0 = qs[0];
    let aligned = qs.iter().map(|q| {
        if q.coords.dot(&q0.coords) < 0.0 {
            UnitQuaternion::new_unchecked(-q.into_inner())
        } else {
            *q
        }
    });
    match how {
        BlendRotation::Slerp => {
            let mut acc = 0.0;
            let mut out = q0;
            for (q, &wk) in aligned.zip(w) {
                acc += wk;
                if wk > 0.0 {
                    out = out.try_slerp(&q, wk / acc, 1e-12).unwrap_or(q);
                }
            }
            out
        }
        BlendRotation::Average => {
            let sum = aligned
                .zip(w)
                .fold(Quaternion::new(0.0, 0.0, 0.0, 0.0), |s, (q, &wk)| {
                    s + q.into_inner() * wk
                });
            UnitQuaternion::try_new(sum, 1e-12).unwrap_or(q0)
        }
    }
}

/// The alignment `asked` comes to for these clips (their continuous
/// columns): `Auto` is phase alignment when every clip is one cycle, else
/// registration by footsteps when `steps` (the clips' common timeline by
/// footsteps, computed on demand) exists.
fn resolve_align(
    asked: BlendAlign,
    conts: &[Vec<Vec<f64>>],
    channels: &[usize],
    steps: &mut dyn FnMut() -> Option<StepTimeline>,
) -> Result<(BlendAlign, Option<StepTimeline>), EditError> {
    let cyclic = |k: usize| is_cycle(&conts[k], channels);
    let refuse = |reason: String| EditError::InvalidOption {
        field: "align",
        reason,
    };
    Ok(match asked {
        BlendAlign::Auto if (0..conts.len()).all(cyclic) => (BlendAlign::Phase, None),
        BlendAlign::Auto => match steps() {
            Some(t) => (BlendAlign::Steps, Some(t)),
            None => (BlendAlign::Off, None),
        },
        BlendAlign::Phase => match (0..conts.len()).find(|&k| !cyclic(k)) {
            Some(k) => {
                return Err(refuse(format!(
                    "clip {k} is not one cycle (it does not close as a loop): \
                     extract a cycle first, or use `steps`, `dtw` or `off`"
                )));
            }
            None => (BlendAlign::Phase, None),
        },
        BlendAlign::Steps => match steps() {
            Some(t) => (BlendAlign::Steps, Some(t)),
            None => {
                return Err(refuse(
                    "`steps` needs legs and at least two strikes of the same feet, in the \
                     same order, in every clip; use `dtw` or `off`"
                        .into(),
                ));
            }
        },
        other => (other, None),
    })
}

/// Blends clips with weights; returns the blend and the report.
pub fn blend(clips: &[(&Bvh, f64)], o: &BlendOptions) -> Result<(Bvh, BlendReport), EditError> {
    if clips.len() < 2 {
        return Err(EditError::TooFewClips { got: clips.len() });
    }
    for (index, &(_, weight)) in clips.iter().enumerate() {
        if !weight.is_finite() || weight < 0.0 {
            return Err(EditError::BadWeight { index, weight });
        }
    }
    let total: f64 = clips.iter().map(|c| c.1).sum();
    if total <= 0.0 || !total.is_finite() {
        return Err(EditError::BadWeight {
            index: 0,
            weight: clips[0].1,
        });
    }
    let bvhs: Vec<&Bvh> = clips.iter().map(|c| c.0).collect();
    check_same_skeleton(&bvhs)?;
    if let Some(short) = bvhs.iter().find(|b| b.frames == 0) {
        return Err(EditError::TooShort {
            frames: short.frames,
            needed: 1,
        });
    }
    let w: Vec<f64> = clips.iter().map(|c| c.1 / total).collect();
    let feet = o.keep_floor.clone().unwrap_or_default();
    let pose = pose_channels(bvhs[0]);
    let mut conts: Vec<Vec<Vec<f64>>> = bvhs.iter().map(|b| continuous_euler(b)).collect();
    let mut steps = || {
        let events: Vec<Vec<(usize, usize)>> = bvhs
            .iter()
            .map(|b| strike_events(b, &feet))
            .collect::<Option<_>>()?;
        let lengths: Vec<usize> = bvhs.iter().map(|b| b.frames).collect();
        StepTimeline::new(&events, &lengths, &w)
    };
    let (align, timeline) = resolve_align(o.align, &conts, &pose, &mut steps)?;
    let frames = match (o.frames, &timeline) {
        (Some(f), _) => f,
        (None, Some(t)) => t.frames(),
        (None, None) => bvhs
            .iter()
            .zip(&w)
            .map(|(b, wk)| b.frames as f64 * wk)
            .sum::<f64>()
            .round() as usize,
    };
    if frames == 0 {
        return Err(EditError::InvalidOption {
            field: "frames",
            reason: "must be at least 1".into(),
        });
    }
    if frames > o.max_frames {
        return Err(EditError::TooManyFrames {
            frames,
            limit: o.max_frames,
        });
    }
    let mut alignment = vec![ClipAlignment::None; bvhs.len()];
    if align == BlendAlign::Phase {
        let first_strikes = strike_phases(bvhs[0], &feet);
        for k in 1..bvhs.len() {
            let by_strikes =
                first_strikes.and_then(|a| strike_offset(a, strike_phases(bvhs[k], &feet)?));
            let fraction = by_strikes.unwrap_or_else(|| phase_offset(&conts[0], &conts[k], &pose));
            // An exact match (a clip with itself) is left untouched.
            if fraction != 0.0 {
                conts[k] = shift_cycle(
                    bvhs[k],
                    &conts[k],
                    fraction,
                    footprint_drift(bvhs[k], &feet),
                );
            }
            alignment[k] = ClipAlignment::Phase {
                fraction,
                frames: fraction * bvhs[k].frames as f64,
                by_strikes: by_strikes.is_some(),
            };
        }
    }
    // Each clip's time at each blend frame, when registered by footsteps
    // (else linear time normalisation).
    let step_times: Option<Vec<Vec<f64>>> = timeline.as_ref().map(|t| {
        (0..bvhs.len())
            .map(|k| t.times(k, frames, bvhs[k].frames - 1))
            .collect()
    });
    let resample = |k: usize, c: &[f64]| match &step_times {
        Some(times) => sample_at(c, &times[k]),
        None => resample_linear(c, frames),
    };
    if let (Some(t), Some(times)) = (&timeline, &step_times) {
        for (k, a) in alignment.iter_mut().enumerate() {
            *a = t.alignment(k, &times[k]);
        }
    }
    let mut sources: Vec<Vec<Vec<f64>>> = conts
        .iter()
        .enumerate()
        .map(|(k, cols)| cols.iter().map(|c| resample(k, c)).collect())
        .collect();
    if align == BlendAlign::Dtw {
        let band = ((DTW_BAND * frames as f64).ceil() as usize).max(1);
        for k in 1..bvhs.len() {
            let times = warp_times(&sources[0], &sources[k], &pose, band).ok_or_else(|| {
                EditError::InvalidOption {
                    field: "align",
                    reason: format!(
                        "dtw over {frames} frames would fill more than {DTW_MAX_CELLS} cells; \
                         ask for fewer `frames`"
                    ),
                }
            })?;
            let shifts: Vec<f64> = times
                .iter()
                .enumerate()
                .map(|(i, t)| (t - i as f64).abs())
                .collect();
            alignment[k] = ClipAlignment::Warp {
                mean_shift_frames: shifts.iter().sum::<f64>() / frames as f64,
                max_shift_frames: shifts.iter().copied().fold(0.0, f64::max),
                band_frames: band,
            };
            sources[k] = sources[k].iter().map(|c| sample_at(c, &times)).collect();
        }
    }
    let layout = bvhs[0];
    let heading_turns_deg = if matches!(align, BlendAlign::Phase | BlendAlign::Steps) {
        match_headings(layout, &mut sources)
    } else {
        vec![0.0; bvhs.len()]
    };
    // Output triples follow the first clip's own representation (its file
    // triples, only unwrapped), so that blending a clip with itself gives the
    // file back even where its triples flip to the twin.
    let own: Vec<Vec<f64>> = unwrapped_columns(layout)
        .iter()
        .map(|c| resample(0, c))
        .collect();
    let channels = layout.channel_count();
    // Weighted means first; rotation triples are overwritten below.
    let mut out: Vec<Vec<f64>> = (0..channels)
        .map(|c| {
            (0..frames)
                .map(|f| sources.iter().zip(&w).map(|(s, wk)| s[c][f] * wk).sum())
                .collect()
        })
        .collect();
    let offsets = layout.channel_offsets();
    let mut qs = Vec::with_capacity(clips.len());
    for (j, joint) in layout.joints.iter().enumerate() {
        let Some((order, pos)) = joint_rotation_order(joint) else {
            continue;
        };
        let idx = pos.map(|p| offsets[j] + p);
        for f in 0..frames {
            qs.clear();
            qs.extend(
                sources
                    .iter()
                    .map(|s| euler_to_quat(order, idx.map(|c| s[c][f]))),
            );
            let q = mix(&qs, &w, o.rotation);
            let near = idx.map(|c| own[c][f]);
            let t = quat_to_euler(order, &q, Some(near));
            for k in 0..3 {
                out[idx[k]][f] = t[k];
            }
        }
    }
    let floor = o.keep_floor.as_ref().and_then(|spec| {
        let (floors, deepest) = inputs_floor(&bvhs, spec)?;
        lift_onto_floor(layout, &mut out, 0..frames, &floors, deepest, spec)
    });
    let report = BlendReport {
        frames,
        weights: w,
        source_frames: bvhs.iter().map(|b| b.frames).collect(),
        rotation: o.rotation,
        floor,
        align,
        alignment,
        heading_turns_deg,
    };
    Ok((clip_from_columns(layout, out), report))
}
