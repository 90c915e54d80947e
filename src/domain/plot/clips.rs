//! Plots of clip edits, for the `plot` option of extract-cycle, loop and
//! connect: the autocorrelation curve of an extraction (fig. 6), and one
//! channel before and after a loop or connect with the seams marked
//! (figs. 9, 11, 13). Channel values are continuous Euler angles (degrees,
//! unwrapped, twin flips removed) so that only real jumps show.

use super::PlotError;
use super::kinds::{self, EditCurves};
use crate::domain::bvh::Bvh;
use crate::domain::cycle::CycleReport;
use crate::domain::motion::{channel_label, continuous_euler, motion_root, rotation_channels};

/// The autocorrelation curve of an extraction with the chosen period
/// marked; `None` when the report carries no curve (run the extraction with
/// `CycleOptions { include_curve: true, .. }`). `frame_time` in seconds.
pub fn cycle_plot(report: &CycleReport, frame_time: f64) -> Option<String> {
    let curve = report.curve.as_deref()?;
    Some(kinds::autocorrelation(
        curve,
        report.period_frames_refined,
        Some(frame_time),
    ))
}

/// The frame-row index of the channel to plot: the one labelled `channel`
/// (`Joint.Channel`, e.g. `Spine.Xrotation`), or by default the rotation
/// channel, off the joint carrying the body's translation and heading, that
/// moves most (largest range of its continuous angle).
pub fn pick_channel(bvh: &Bvh, channel: Option<&str>) -> Result<usize, PlotError> {
    let rotations = rotation_channels(bvh);
    if let Some(name) = channel {
        return (0..bvh.channel_count())
            .find(|&c| channel_label(bvh, c) == name)
            .ok_or_else(|| PlotError::NoChannel {
                channel: name.to_string(),
                example: rotations
                    .first()
                    .map(|&c| channel_label(bvh, c))
                    .unwrap_or_else(|| "Joint.Xrotation".into()),
            });
    }
    let cols = continuous_euler(bvh);
    let root = motion_root(bvh);
    let layout = bvh.channel_layout();
    let range = |c: usize| {
        let col = &cols[c];
        let lo = col.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        hi - lo
    };
    let candidates: Vec<usize> = rotations
        .iter()
        .copied()
        .filter(|&c| layout.get(c).is_some_and(|&(j, _)| j != root))
        .collect();
    let pool = if candidates.is_empty() {
        rotations
    } else {
        candidates
    };
    pool.into_iter()
        .max_by(|&a, &b| range(a).total_cmp(&range(b)).then(b.cmp(&a)))
        .ok_or(PlotError::NoRotationChannel)
}

fn column(bvh: &Bvh, c: usize) -> Vec<f64> {
    continuous_euler(bvh).swap_remove(c)
}

/// Shifts `series` by the multiple of 360 degrees that brings its first
/// value nearest `reference` (two continuous clips can sit on different
/// branches of the same angle).
fn to_branch(series: &mut [f64], reference: f64) {
    if let Some(&first) = series.first() {
        let turns = ((reference - first) / 360.0).round();
        if turns.is_finite() && turns != 0.0 {
            for v in series.iter_mut() {
                *v += 360.0 * turns;
            }
        }
    }
}

fn unit_of(bvh: &Bvh, c: usize) -> &'static str {
    match bvh.channel_layout().get(c) {
        Some(&(_, ch)) if ch.is_rotation() => "degrees",
        _ => "file length unit",
    }
}

fn seam_markers(seams: &[usize]) -> Vec<f64> {
    // The seam lies between frames s - 1 and s.
    seams.iter().map(|&s| s as f64 - 0.5).collect()
}

fn check_layout(a: &Bvh, b: &Bvh) -> Result<(), PlotError> {
    if a.channel_count() != b.channel_count() {
        return Err(PlotError::NoChannel {
            channel: "(same channels in both clips)".into(),
            example: format!("{} vs {} channels", a.channel_count(), b.channel_count()),
        });
    }
    Ok(())
}

/// A loop: the input cycle repeated as is (before) against the looped clip
/// (after), `seam_frames` being the output frames that begin a new cycle
/// (`LoopReport::seam_frames`); `method` names the repair for the title.
pub fn loop_plot(
    cycle: &Bvh,
    looped: &Bvh,
    seam_frames: &[usize],
    method: &str,
    channel: Option<&str>,
) -> Result<String, PlotError> {
    check_layout(cycle, looped)?;
    let c = pick_channel(looped, channel)?;
    let one = column(cycle, c);
    let after = column(looped, c);
    let mut before: Vec<f64> = one.iter().copied().cycle().take(after.len()).collect();
    if one.is_empty() {
        before.clear();
    }
    to_branch(&mut before, after.first().copied().unwrap_or(0.0));
    Ok(kinds::edit_curves(&EditCurves {
        title: format!("Loop ({method})"),
        channel: channel_label(looped, c),
        unit: unit_of(looped, c).into(),
        before,
        after,
        seams: seam_markers(seam_frames),
    }))
}

/// A connect: the two clips simply concatenated (before) against the
/// connected clip (after); `seam_frame` is the first output frame of the
/// second clip (`ConnectReport::seam_frame`).
pub fn connect_plot(
    first: &Bvh,
    second: &Bvh,
    connected: &Bvh,
    seam_frame: usize,
    method: &str,
    channel: Option<&str>,
) -> Result<String, PlotError> {
    check_layout(first, connected)?;
    check_layout(second, connected)?;
    let c = pick_channel(connected, channel)?;
    let after = column(connected, c);
    let mut before = column(first, c);
    to_branch(&mut before, after.first().copied().unwrap_or(0.0));
    let mut tail = column(second, c);
    // Put the second clip on the branch nearest where the first one ends, so
    // that the plotted jump is the real one, not a 360-degree artefact.
    let end = before.last().copied().unwrap_or(0.0);
    to_branch(&mut tail, end);
    before.extend(tail);
    Ok(kinds::edit_curves(&EditCurves {
        title: format!("Connect ({method})"),
        channel: channel_label(connected, c),
        unit: unit_of(connected, c).into(),
        before,
        after,
        seams: seam_markers(&[seam_frame]),
    }))
}
