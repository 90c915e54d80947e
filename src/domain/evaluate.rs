//! The paper's two edit scores (section 4.3.3), and two seam numbers that
//! production tools look at.
//!
//! - Periodicity C of a channel: take the local extrema; join neighbouring
//!   maxima by a straight line; the amplitude A_k is the vertical distance
//!   from the minimum between them to that line;
//!   C = sum_{k=1}^{n-1} |A_{k+1} - A_k| / sum_{k=1}^{n} A_k. Lower is better.
//! - Smoothness D of a channel: the mean absolute second difference
//!   (degrees per frame squared) over a stretch of frames. Lower is better.
//! - At a seam: the largest velocity jump over the rotation channels
//!   (degrees per frame) and the pose distance between the two frames either
//!   side (mean and largest joint rotation angle, degrees).
//!
//! Clip scores use continuous rotation channels (unwrapped, no Euler twin
//! flips) and average over the moving
//! ones: channels whose range is at least `epsilon` times the largest range
//! (the channel selection of cycle extraction, SPEC section 2).
//!
//! ```
//! use motionsmith::domain::evaluate::{periodicity, smoothness};
//! let wave: Vec<f64> = (0..120).map(|f| (f as f64 * std::f64::consts::TAU / 30.0).sin()).collect();
//! assert!(periodicity(&wave).unwrap() < 1e-9);
//! let quad: Vec<f64> = (0..10).map(|f| 0.5 * (f * f) as f64).collect();
//! assert!((smoothness(&quad, 0..10, 0).unwrap() - 1.0).abs() < 1e-12);
//! ```

use std::ops::Range;

use crate::domain::bvh::Bvh;
use crate::domain::motion::rotation::channels_rotation;
use crate::domain::motion::{continuous_euler, moving_rotation_channels};

/// Why a clip could not be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvaluateError {
    #[error("frame range {start}..{end} is empty or outside the clip's {frames} frames")]
    BadRange {
        start: usize,
        end: usize,
        frames: usize,
    },
    #[error("the clip has no moving rotation channel to evaluate")]
    NoMovingChannels,
    #[error("epsilon must be in [0, 1], got {epsilon}")]
    BadEpsilon { epsilon: f64 },
}

/// Indices (into `series`) of the strict local extrema, alternating maxima
/// and minima; a run of equal values counts once, at its middle.
fn extrema(series: &[f64]) -> Vec<(f64, f64, bool)> {
    // Collapse plateaus to (centre position, value).
    let mut runs: Vec<(f64, f64)> = Vec::new();
    let mut start = 0;
    for k in 1..=series.len() {
        if k == series.len() || series[k] != series[start] {
            runs.push(((start + k - 1) as f64 / 2.0, series[start]));
            start = k;
        }
    }
    let mut out = Vec::new();
    for w in runs.windows(3) {
        let (prev, (x, y), next) = (w[0].1, w[1], w[2].1);
        if y > prev && y > next {
            out.push((x, y, true));
        } else if y < prev && y < next {
            out.push((x, y, false));
        }
    }
    out
}

/// The amplitudes A_k of a series (its units): for each pair of
/// neighbouring maxima, the distance from the minimum between them up to the
/// line joining them.
pub fn amplitudes(series: &[f64]) -> Vec<f64> {
    let ext = extrema(series);
    let mut out = Vec::new();
    // After plateau collapse extrema alternate, so max-min-max triples are
    // the neighbouring maxima with the minimum between them.
    for w in ext.windows(3) {
        if let [(x1, y1, true), (xm, ym, false), (x2, y2, true)] = *w {
            let line = y1 + (y2 - y1) * (xm - x1) / (x2 - x1);
            out.push(line - ym);
        }
    }
    out
}

/// Periodicity C of one series (dimensionless; lower is better). `None` when
/// the series has fewer than two amplitudes (nothing to compare) or none of
/// positive size.
pub fn periodicity(series: &[f64]) -> Option<f64> {
    let a = amplitudes(series);
    let total: f64 = a.iter().sum();
    if a.len() < 2 || total <= 0.0 {
        return None;
    }
    let change: f64 = a.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    Some(change / total)
}

/// Smoothness D of one series: mean |x[f-1] - 2 x[f] + x[f+1]| over the
/// frames `frames` widened by `margin` on each side and clipped to where both
/// neighbours exist (series units per frame squared). `None` when no frame
/// is left.
pub fn smoothness(series: &[f64], frames: Range<usize>, margin: usize) -> Option<f64> {
    let lo = frames.start.saturating_sub(margin).max(1);
    let hi = frames
        .end
        .saturating_add(margin)
        .min(series.len().saturating_sub(1));
    if lo >= hi {
        return None;
    }
    let sum: f64 = (lo..hi)
        .map(|f| (series[f - 1] - 2.0 * series[f] + series[f + 1]).abs())
        .sum();
    Some(sum / (hi - lo) as f64)
}

/// What to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluateOptions {
    /// Frames scored by C (and by D unless `smooth_frames` is set);
    /// `None` is the whole clip.
    pub frames: Option<Range<usize>>,
    /// Frames scored by D (e.g. the corrected frames of a seam); `None` is
    /// `frames`.
    pub smooth_frames: Option<Range<usize>>,
    /// Frames added on each side of `smooth_frames` for D.
    pub margin: usize,
    /// Channel selection threshold (fraction of the largest range).
    pub epsilon: f64,
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        EvaluateOptions {
            frames: None,
            smooth_frames: None,
            margin: 2,
            epsilon: 0.1,
        }
    }
}

/// Scores of one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelScore {
    /// `Joint.Xrotation` style name.
    pub name: String,
    /// Frame-row index of the channel.
    pub channel: usize,
    /// Periodicity (None: fewer than two amplitudes in the stretch).
    pub c: Option<f64>,
    /// Smoothness, degrees per frame squared.
    pub d: f64,
}

/// Scores of a clip: means over the moving rotation channels, and each.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Mean C over the moving channels that have one.
    pub c: Option<f64>,
    /// Mean D over the moving channels (degrees per frame squared).
    pub d: f64,
    pub channels: Vec<ChannelScore>,
}

/// Scores C and D on a clip's moving rotation channels.
pub fn evaluate(bvh: &Bvh, opts: &EvaluateOptions) -> Result<Evaluation, EvaluateError> {
    if !(0.0..=1.0).contains(&opts.epsilon) {
        return Err(EvaluateError::BadEpsilon {
            epsilon: opts.epsilon,
        });
    }
    let frames = opts.frames.clone().unwrap_or(0..bvh.frames);
    let smooth = opts.smooth_frames.clone().unwrap_or(frames.clone());
    for r in [&frames, &smooth] {
        if r.start >= r.end || r.end > bvh.frames {
            return Err(EvaluateError::BadRange {
                start: r.start,
                end: r.end,
                frames: bvh.frames,
            });
        }
    }
    let cols = continuous_euler(bvh);
    evaluate_columns(bvh, &cols, frames, smooth, opts.margin, opts.epsilon)
}

/// [`evaluate`] on columns already unwrapped (ranges checked by the caller).
pub(crate) fn evaluate_columns(
    bvh: &Bvh,
    cols: &[Vec<f64>],
    frames: Range<usize>,
    smooth: Range<usize>,
    margin: usize,
    epsilon: f64,
) -> Result<Evaluation, EvaluateError> {
    let moving = moving_rotation_channels(bvh, cols, frames.clone(), epsilon);
    if moving.is_empty() {
        return Err(EvaluateError::NoMovingChannels);
    }
    let names = channel_names(bvh);
    let channels: Vec<ChannelScore> = moving
        .iter()
        .map(|&c| ChannelScore {
            name: names[c].clone(),
            channel: c,
            c: periodicity(&cols[c][frames.clone()]),
            d: smoothness(&cols[c], smooth.clone(), margin).unwrap_or(0.0),
        })
        .collect();
    let cs: Vec<f64> = channels.iter().filter_map(|s| s.c).collect();
    let c = (!cs.is_empty()).then(|| cs.iter().sum::<f64>() / cs.len() as f64);
    let d = channels.iter().map(|s| s.d).sum::<f64>() / channels.len() as f64;
    Ok(Evaluation { c, d, channels })
}

/// `Joint.Channel` names in frame-row order.
pub(crate) fn channel_names(bvh: &Bvh) -> Vec<String> {
    bvh.channel_layout()
        .iter()
        .map(|&(j, ch)| format!("{}.{}", bvh.joints[j].name, ch.name()))
        .collect()
}

/// The numbers of one seam.
#[derive(Debug, Clone, PartialEq)]
pub struct SeamScore {
    /// First frame after the seam (the seam lies between `frame - 1` and
    /// `frame`).
    pub frame: usize,
    /// Largest |step across the seam - mean of the steps either side| over
    /// the rotation channels, degrees per frame; zero on any quadratic.
    pub max_velocity_jump: f64,
    /// Name of the channel with that jump.
    pub max_velocity_jump_channel: String,
    /// Mean over joints of the rotation angle between the poses at
    /// `frame - 1` and `frame`, degrees.
    pub pose_distance_mean: f64,
    /// Largest joint rotation angle between those two poses, degrees.
    pub pose_distance_max: f64,
}

/// Scores the seam before `frame`; needs two frames before it and one after
/// (`2 <= frame < frames - 1`), else `None`.
pub fn seam_score(bvh: &Bvh, frame: usize) -> Option<SeamScore> {
    let cols = continuous_euler(bvh);
    seam_score_columns(bvh, &cols, frame)
}

/// [`seam_score`] on columns (`cols[c][f]`, any length) laid out as `bvh`'s
/// channels; `bvh` gives only the skeleton.
pub(crate) fn seam_score_columns(bvh: &Bvh, cols: &[Vec<f64>], frame: usize) -> Option<SeamScore> {
    let frames = cols.first().map_or(0, Vec::len);
    if frame < 2 || frame + 1 >= frames {
        return None;
    }
    let names = channel_names(bvh);
    let mut best = (0.0, String::new());
    for (c, (_, ch)) in bvh.channel_layout().iter().enumerate() {
        if !ch.is_rotation() {
            continue;
        }
        let x = &cols[c];
        let before = x[frame - 1] - x[frame - 2];
        let across = x[frame] - x[frame - 1];
        let after = x[frame + 1] - x[frame];
        let jump = (across - 0.5 * (before + after)).abs();
        if jump > best.0 || best.1.is_empty() {
            best = (jump, names[c].clone());
        }
    }
    let offsets = bvh.channel_offsets();
    let mut angles = Vec::new();
    for (j, joint) in bvh.joints.iter().enumerate() {
        if !joint.channels.iter().any(|c| c.is_rotation()) {
            continue;
        }
        let off = offsets[j];
        let n = joint.channels.len();
        let at = |f: usize| -> Vec<f64> { (off..off + n).map(|c| cols[c][f]).collect() };
        let a = channels_rotation(&joint.channels, &at(frame - 1));
        let b = channels_rotation(&joint.channels, &at(frame));
        angles.push(a.angle_to(&b).to_degrees());
    }
    let mean = if angles.is_empty() {
        0.0
    } else {
        angles.iter().sum::<f64>() / angles.len() as f64
    };
    Some(SeamScore {
        frame,
        max_velocity_jump: best.0,
        max_velocity_jump_channel: best.1,
        pose_distance_mean: mean,
        pose_distance_max: angles.iter().cloned().fold(0.0, f64::max),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::bvh::{Channel, Joint};
    use std::f64::consts::TAU;

    #[test]
    fn periodicity_is_zero_on_a_sinusoid_with_whole_frames_per_period() {
        for period in [12usize, 25, 30, 37] {
            for phase in [0.0, 0.3, 1.1] {
                let s: Vec<f64> = (0..period * 5)
                    .map(|f| 40.0 * (TAU * f as f64 / period as f64 + phase).sin() - 7.0)
                    .collect();
                let c = periodicity(&s).unwrap();
                assert!(c.abs() < 1e-9, "period {period} phase {phase}: C = {c}");
            }
        }
    }

    #[test]
    fn periodicity_of_a_hand_computed_amplitude_modulated_series_is_the_formula() {
        // Maxima (1,2) (3,6) (5,4) (7,8); minima (2,1) (4,0) (6,3).
        // A1 = 4 - 1 = 3, A2 = 5 - 0 = 5, A3 = 6 - 3 = 3.
        let s = [0.0, 2.0, 1.0, 6.0, 0.0, 4.0, 3.0, 8.0, 0.0];
        assert_eq!(amplitudes(&s), vec![3.0, 5.0, 3.0]);
        let c = periodicity(&s).unwrap();
        assert!((c - 4.0 / 11.0).abs() < 1e-12);
    }

    #[test]
    fn a_plateau_counts_as_one_extremum_at_its_middle() {
        // Maxima (1,4) and (4.5,4) with a plateau; minimum (3,0): A = 4.
        // Then maxima (4.5,4), (7,2); minimum (6,1): line at 6 is 2.8, A = 1.8.
        let s = [0.0, 4.0, 2.0, 0.0, 4.0, 4.0, 1.0, 2.0, 0.0];
        let a = amplitudes(&s);
        assert_eq!(a.len(), 2);
        assert!((a[0] - 4.0).abs() < 1e-12);
        assert!((a[1] - 1.8).abs() < 1e-12);
    }

    #[test]
    fn periodicity_needs_two_amplitudes() {
        assert_eq!(periodicity(&[0.0, 1.0, 0.0, 1.0, 0.0]), None);
        assert_eq!(periodicity(&[1.0; 20]), None);
        assert_eq!(periodicity(&[]), None);
    }

    #[test]
    fn smoothness_of_a_quadratic_is_its_second_difference() {
        let (a, b, c) = (-0.35, 2.0, 11.0);
        let s: Vec<f64> = (0..40)
            .map(|f| a * (f * f) as f64 + b * f as f64 + c)
            .collect();
        for (range, margin) in [(0..40, 0), (10..14, 2), (0..3, 5), (35..40, 1)] {
            let d = smoothness(&s, range.clone(), margin).unwrap();
            assert!((d - 2.0 * a.abs()).abs() < 1e-9, "{range:?}: {d}");
        }
        assert_eq!(smoothness(&s[..2], 0..2, 0), None);
    }

    #[test]
    fn smoothness_counts_only_the_frames_asked_for() {
        let mut s = vec![0.0; 20];
        s[10] = 3.0; // second differences 3, -6, 3 at frames 9, 10, 11
        assert!((smoothness(&s, 10..11, 0).unwrap() - 6.0).abs() < 1e-12);
        assert!((smoothness(&s, 10..11, 1).unwrap() - 4.0).abs() < 1e-12);
        assert!((smoothness(&s, 0..5, 0).unwrap()).abs() < 1e-12);
    }

    fn clip(series: &[Vec<f64>]) -> Bvh {
        let joints = vec![
            Joint {
                name: "Hips".into(),
                parent: None,
                offset: [0.0; 3],
                channels: Channel::POSITION_THEN_ZXY_ROTATION.to_vec(),
                end_site: None,
            },
            Joint {
                name: "Knee".into(),
                parent: Some(0),
                offset: [0.0, -1.0, 0.0],
                channels: vec![
                    Channel::Z_ROTATION,
                    Channel::X_ROTATION,
                    Channel::Y_ROTATION,
                ],
                end_site: Some([0.0, -1.0, 0.0]),
            },
        ];
        let frames = series[0].len();
        let mut values = Vec::new();
        for f in 0..frames {
            for s in series {
                values.push(s[f]);
            }
        }
        Bvh {
            joints,
            frame_time: 1.0 / 30.0,
            frames,
            values,
        }
    }

    #[test]
    fn clip_scores_average_over_the_moving_rotation_channels_only() {
        let n = 120;
        let t = |f: usize| TAU * f as f64 / 30.0;
        let knee_x: Vec<f64> = (0..n).map(|f| 50.0 * t(f).sin()).collect();
        // Quadratic, so its D is 2 * 0.01 exactly, and monotone: no C.
        let hips_y: Vec<f64> = (0..n).map(|f| 0.01 * (f * f) as f64).collect();
        let tiny: Vec<f64> = (0..n).map(|f| 0.1 * t(f).cos()).collect();
        let zero = vec![0.0; n];
        let walk: Vec<f64> = (0..n).map(|f| 3.0 * f as f64).collect();
        let bvh = clip(&[
            walk,
            zero.clone(),
            zero.clone(),
            tiny.clone(),
            zero.clone(),
            hips_y,
            zero.clone(),
            knee_x.clone(),
            tiny,
        ]);
        let e = evaluate(&bvh, &EvaluateOptions::default()).unwrap();
        let names: Vec<&str> = e.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["Hips.Yrotation", "Knee.Xrotation"]);
        assert_eq!(e.channels[0].c, None);
        assert!((e.channels[0].d - 0.02).abs() < 1e-9);
        assert!(e.channels[1].c.unwrap() < 1e-9);
        let knee_d = smoothness(&knee_x, 0..n, 0).unwrap();
        assert!((e.channels[1].d - knee_d).abs() < 1e-12);
        assert!((e.d - 0.5 * (0.02 + knee_d)).abs() < 1e-12);
        assert!(e.c.unwrap() < 1e-9);
    }

    #[test]
    fn evaluate_rejects_an_empty_or_outside_range() {
        let bvh = clip(&vec![vec![0.0, 1.0, 0.0]; 9]);
        let opts = EvaluateOptions {
            frames: Some(2..5),
            ..EvaluateOptions::default()
        };
        assert_eq!(
            evaluate(&bvh, &opts),
            Err(EvaluateError::BadRange {
                start: 2,
                end: 5,
                frames: 3
            })
        );
        let still = clip(&vec![vec![1.0; 5]; 9]);
        assert_eq!(
            evaluate(&still, &EvaluateOptions::default()),
            Err(EvaluateError::NoMovingChannels)
        );
    }

    #[test]
    fn seam_score_finds_the_velocity_jump_and_the_pose_distance() {
        let n = 20;
        let smooth: Vec<f64> = (0..n).map(|f| 0.2 * (f * f) as f64 - f as f64).collect();
        let mut stepped = smooth.clone();
        for v in &mut stepped[10..] {
            *v += 12.0;
        }
        let zero = vec![0.0; n];
        let mut cols = vec![zero.clone(); 9];
        cols[5] = smooth;
        cols[7] = stepped;
        let bvh = clip(&cols);
        let s = seam_score(&bvh, 10).unwrap();
        assert!((s.max_velocity_jump - 12.0).abs() < 1e-9);
        assert_eq!(s.max_velocity_jump_channel, "Knee.Xrotation");
        // Hips turn about Y by the step of the quadratic, the knee by that of
        // its own channel plus 12 degrees.
        let hips_step = 0.2 * 19.0 - 1.0;
        assert!((s.pose_distance_max - (hips_step + 12.0)).abs() < 1e-9);
        assert!((s.pose_distance_mean - (hips_step + 6.0)).abs() < 1e-9);
        let clean = seam_score(&bvh, 5).unwrap();
        assert!(clean.max_velocity_jump < 1e-9);
        assert_eq!(seam_score(&bvh, 1), None);
        assert_eq!(seam_score(&bvh, 19), None);
    }
}
