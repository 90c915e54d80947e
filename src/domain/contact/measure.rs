//! How well the feet stay on the ground: slide, sink, float and plant.

use super::detect::{Contacts, FootTracks};
use super::{Floors, Thresholds};

/// Ground-contact measures of a clip (SPEC section 8). Lengths in clip
/// units (centimetres for the Bandai clips), speeds in clip units per
/// second.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundMeasures {
    /// Point-frames in contact, over the four foot points.
    pub contact_frames: usize,
    /// Horizontal distance the contact points travel between consecutive
    /// contact frames (not counting the steps into a contact's first frame
    /// and out of its last, where the foot arrives or leaves), summed over
    /// the points and divided by `contact_frames` (units per contact
    /// frame); 0 with no contact.
    pub slide_per_contact_frame: f64,
    /// Share (0..=1) of the contact frames (a contact's first and last
    /// frames never count) whose horizontal speed is above the slide
    /// threshold.
    pub sliding_share: f64,
    /// How far the lowest foot point goes below the reference floor
    /// (units, >= 0).
    pub deepest_below_floor: f64,
    /// How far the toes go below the reference floor (units, >= 0).
    pub deepest_toe_below_floor: f64,
    /// Over the points, the largest median height above the reference floor
    /// of a point's contact frames (units): a stance foot floating.
    pub stance_float: f64,
    /// Over both toes and every cycle, the largest of the toe's slowest
    /// horizontal speed in that cycle (units/s): below the plant threshold
    /// means every toe plants in every cycle.
    pub slowest_toe_speed_worst_cycle: f64,
    /// Over both toes, the slowest horizontal speed anywhere (units/s).
    pub slowest_toe_speed: f64,
    /// Every toe plants in every cycle.
    pub planted_every_cycle: bool,
    /// Cycles the plant test looked at.
    pub cycles: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The measures of `tracks` with `contacts`, sink and float against
/// `reference`, the plant test per cycle of `cycle_frames` frames (whole
/// windows only; the whole clip when `None` or longer than the clip).
pub fn measure(
    tracks: &FootTracks,
    contacts: &Contacts,
    reference: &Floors,
    t: &Thresholds,
    cycle_frames: Option<f64>,
) -> GroundMeasures {
    let n = tracks.frames();
    let mut contact_frames = 0usize;
    let mut travelled = 0.0;
    let mut sliding = 0usize;
    let mut deepest: f64 = 0.0;
    let mut deepest_toe: f64 = 0.0;
    let mut stance_float = f64::NEG_INFINITY;
    for s in 0..2 {
        for p in 0..2 {
            let pts = &tracks.points[s][p];
            let on = contacts.feet[s].point(p);
            let speeds = tracks.speeds(s, p, true);
            let floor = reference.point(s, p);
            let mut heights = Vec::new();
            for f in 0..n {
                let below = floor - pts[f][1];
                deepest = deepest.max(below);
                if p == 1 {
                    deepest_toe = deepest_toe.max(below);
                }
                if !on[f] {
                    continue;
                }
                contact_frames += 1;
                heights.push(pts[f][1] - floor);
                // A contact's first and last frames are where the foot
                // arrives and leaves within the frame (a strike or lift-off
                // between two samples): their steps are that motion, not a
                // slide.
                let inner = f > 0 && on[f - 1] && f + 1 < n && on[f + 1];
                if !inner {
                    continue;
                }
                if speeds[f] > t.slide_speed {
                    sliding += 1;
                }
                if f > 1 && on[f - 2] {
                    travelled += (pts[f][0] - pts[f - 1][0]).hypot(pts[f][2] - pts[f - 1][2]);
                }
            }
            if !heights.is_empty() {
                stance_float = stance_float.max(median(heights));
            }
        }
    }
    // The plant test: each toe's slowest horizontal speed in each cycle.
    let window = cycle_frames
        .filter(|c| c.is_finite() && *c >= 2.0 && *c <= n as f64)
        .map(|c| c.round() as usize)
        .unwrap_or(n)
        .max(1);
    let cycles = (n / window).max(1);
    let mut worst: f64 = 0.0;
    let mut slowest = f64::INFINITY;
    for s in 0..2 {
        let speeds = tracks.speeds(s, 1, true);
        for k in 0..cycles {
            // The last window takes the frames left over.
            let end = if k + 1 == cycles { n } else { (k + 1) * window };
            let low = speeds[k * window..end]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(low);
            slowest = slowest.min(low);
        }
    }
    GroundMeasures {
        contact_frames,
        slide_per_contact_frame: if contact_frames == 0 {
            0.0
        } else {
            travelled / contact_frames as f64
        },
        sliding_share: if contact_frames == 0 {
            0.0
        } else {
            sliding as f64 / contact_frames as f64
        },
        deepest_below_floor: deepest,
        deepest_toe_below_floor: deepest_toe,
        stance_float: if stance_float.is_finite() {
            stance_float
        } else {
            0.0
        },
        slowest_toe_speed_worst_cycle: worst,
        slowest_toe_speed: if slowest.is_finite() { slowest } else { 0.0 },
        planted_every_cycle: worst < t.plant_speed,
        cycles,
    }
}
