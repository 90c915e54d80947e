//! One floor for edits that join or mix clips (SPEC section 8): the feet of
//! the frames an edit made may not go deeper under the inputs' common floor
//! ([`Floors::common`]) than the inputs' own feet go. Where they would, the
//! root is raised by a smooth bump (a raised cosine of
//! [`LIFT_HALF_WIDTH_S`] each side) that covers every frame's shortfall.

use std::ops::Range;

use crate::domain::bvh::{Axis, Bvh};
use crate::domain::contact::{ContactOptions, FeetSpec, Floors, FootTracks, foot_tracks};
use crate::domain::motion::{clip_from_columns, root_position_channels};

/// Half width of the bump that lifts the root, seconds: short enough to
/// stay local to a seam, long enough not to jolt the hips.
pub const LIFT_HALF_WIDTH_S: f64 = 0.2;

/// How an edit kept the feet on the inputs' floor. Heights in clip units
/// (centimetres for the Bandai clips).
#[derive(Debug, Clone, PartialEq)]
pub struct FloorReport {
    /// The inputs' common floor of each foot point.
    pub floors: Floors,
    /// How far the inputs' own toes go under that floor (>= 0): the edit's
    /// feet may go as deep, no deeper.
    pub inputs_deepest_toe: f64,
    /// The frames whose feet were checked (the frames the edit made).
    pub frames: Range<usize>,
    /// Over those frames, the lowest toe above the floor before and after
    /// the lift (negative: under it).
    pub lowest_toe_before: f64,
    pub lowest_toe: f64,
    /// The largest lift given to the root.
    pub largest_lift: f64,
}

/// The inputs' common floor and how deep their toes go under it; `None`
/// when a clip has no legs to stand on (no foot found by name or `spec`).
pub(crate) fn inputs_floor(clips: &[&Bvh], spec: &FeetSpec) -> Option<(Floors, f64)> {
    let tracks: Vec<FootTracks> = clips
        .iter()
        .map(|c| foot_tracks(c, spec).ok())
        .collect::<Option<_>>()?;
    let refs: Vec<&FootTracks> = tracks.iter().collect();
    let floors = Floors::common(&refs, ContactOptions::default().floor_percentile);
    let deepest = refs
        .iter()
        .map(|t| lowest_toe(t, &floors, 0..t.frames()))
        .fold(0.0_f64, |d, low| d.max(-low));
    Some((floors, deepest))
}

/// The lowest toe height above its floor over `frames` of `tracks`.
fn lowest_toe(tracks: &FootTracks, floors: &Floors, frames: Range<usize>) -> f64 {
    (0..2)
        .flat_map(|s| {
            tracks.points[s][1][frames.clone()]
                .iter()
                .map(move |p| p[1] - floors.toe[s])
        })
        .fold(f64::INFINITY, f64::min)
}

/// Raises the root's height column of `cols` (laid out as `layout`) where
/// the feet of `frames` go deeper than `deepest` under `floors`; the bump
/// may reach [`LIFT_HALF_WIDTH_S`] beyond `frames`. `None` when the clip
/// has no legs or no vertical root channel (nothing is changed then).
pub(crate) fn lift_onto_floor(
    layout: &Bvh,
    cols: &mut [Vec<f64>],
    frames: Range<usize>,
    floors: &Floors,
    deepest: f64,
    spec: &FeetSpec,
) -> Option<FloorReport> {
    let len = cols.first().map_or(0, Vec::len);
    let frames = frames.start.min(len)..frames.end.min(len);
    let lay = layout.channel_layout();
    let height = root_position_channels(layout)
        .into_iter()
        .find(|&c| lay[c].1.axis == Axis::Y)?;
    let stretch: Vec<Vec<f64>> = cols.iter().map(|c| c[frames.clone()].to_vec()).collect();
    let tracks = foot_tracks(&clip_from_columns(layout, stretch), spec).ok()?;
    let n = tracks.frames();
    // Each frame's shortfall: how far its lowest foot point is under the
    // allowed depth.
    let short: Vec<f64> = (0..n)
        .map(|f| {
            let mut worst: f64 = 0.0;
            for s in 0..2 {
                for p in 0..2 {
                    let allowed = floors.point(s, p) - deepest;
                    worst = worst.max(allowed - tracks.points[s][p][f][1]);
                }
            }
            worst
        })
        .collect();
    let half = ((LIFT_HALF_WIDTH_S / layout.frame_time).round() as usize).max(1);
    let start = frames.start.saturating_sub(half);
    let end = (frames.end + half).min(len);
    let mut largest: f64 = 0.0;
    for (g, v) in cols[height].iter_mut().enumerate().take(end).skip(start) {
        let lift = lift_at(&short, g as f64 - frames.start as f64, half);
        *v += lift;
        largest = largest.max(lift);
    }
    let before = lowest_toe(&tracks, floors, 0..n);
    // The root carries the whole leg: every toe rises with it.
    let after = (0..2)
        .flat_map(|s| (0..n).map(move |f| (s, f)))
        .map(|(s, f)| tracks.points[s][1][f][1] + lift_at(&short, f as f64, half) - floors.toe[s])
        .fold(f64::INFINITY, f64::min);
    Some(FloorReport {
        floors: *floors,
        inputs_deepest_toe: deepest,
        frames,
        lowest_toe_before: before,
        lowest_toe: after,
        largest_lift: largest,
    })
}

/// The lift at frame `f` of the checked stretch (its own frame numbers,
/// outside it too): over the frames short of the floor, the largest of their
/// shortfall times a raised cosine of `half` frames each side, so the lift
/// covers each frame's shortfall and eases off around it.
fn lift_at(short: &[f64], f: f64, half: usize) -> f64 {
    let h = half as f64;
    let lo = (f - h).ceil().max(0.0) as usize;
    let hi = ((f + h).floor().max(-1.0) + 1.0) as usize;
    (lo..hi.min(short.len()))
        .filter(|&g| short[g] > 0.0)
        .map(|g| {
            let k = (f - g as f64).abs() / h;
            short[g] * 0.5 * (1.0 + (std::f64::consts::PI * k.min(1.0)).cos())
        })
        .fold(0.0, f64::max)
}
