//! Foot point tracks from forward kinematics, contact detection and stance
//! phases.

use std::ops::Range;

use crate::domain::bvh::Bvh;
use crate::domain::motion::fk::{Pose, frame_pose};

use super::feet::{FeetSpec, Leg, ToePoint, find_legs};
use super::{ContactError, ContactOptions, Floors, Thresholds};

/// World positions of each foot point over a clip.
#[derive(Debug, Clone, PartialEq)]
pub struct FootTracks {
    /// Left then right.
    pub legs: [Leg; 2],
    /// `points[side][point][frame]`: point 0 the ankle, 1 the toe; world
    /// position in clip units, Y up.
    pub points: [[Vec<[f64; 3]>; 2]; 2],
    /// Seconds per frame.
    pub frame_time: f64,
    /// Hip to knee to ankle of the left leg in the first frame (clip units).
    pub leg_length: f64,
}

impl FootTracks {
    /// Frames of the clip.
    pub fn frames(&self) -> usize {
        self.points[0][0].len()
    }

    /// The speed (clip units per second) of point `point` of side `side` in
    /// every frame: the slower of the steps to the previous and to the next
    /// frame, so the frame a foot strikes (still afterwards) and the last
    /// frame before it lifts (still before) both count as still; horizontal
    /// only (X and Z) when `horizontal`.
    pub fn speeds(&self, side: usize, point: usize, horizontal: bool) -> Vec<f64> {
        point_speeds(&self.points[side][point], self.frame_time, horizontal)
    }
}

/// [`FootTracks::speeds`] of one point's positions `p` (clip units),
/// `frame_time` seconds apart.
fn point_speeds(p: &[[f64; 3]], frame_time: f64, horizontal: bool) -> Vec<f64> {
    let n = p.len();
    let step = |a: &[f64; 3], b: &[f64; 3]| {
        let dy = if horizontal { 0.0 } else { a[1] - b[1] };
        ((a[0] - b[0]).powi(2) + dy * dy + (a[2] - b[2]).powi(2)).sqrt() / frame_time
    };
    (0..n)
        .map(|f| {
            let back = (f > 0).then(|| step(&p[f], &p[f - 1]));
            let ahead = (f + 1 < n).then(|| step(&p[f + 1], &p[f]));
            match (back, ahead) {
                (Some(b), Some(a)) => b.min(a),
                (Some(v), None) | (None, Some(v)) => v,
                (None, None) => 0.0,
            }
        })
        .collect()
}

fn length(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The foot point tracks of `bvh` (legs found by name or by `spec`).
pub fn foot_tracks(bvh: &Bvh, spec: &FeetSpec) -> Result<FootTracks, ContactError> {
    foot_tracks_visiting(bvh, spec, |_, _, _| {})
}

/// [`foot_tracks`], handing each frame's pose to `visit` (frame, legs,
/// pose) on the way, so a caller that needs more of the pose (foot
/// locking) runs forward kinematics only once.
pub(crate) fn foot_tracks_visiting(
    bvh: &Bvh,
    spec: &FeetSpec,
    mut visit: impl FnMut(usize, &[Leg; 2], &Pose),
) -> Result<FootTracks, ContactError> {
    if bvh.frames < 3 {
        return Err(ContactError::TooShort { frames: bvh.frames });
    }
    let legs = find_legs(bvh, spec)?;
    let mut points: [[Vec<[f64; 3]>; 2]; 2] = Default::default();
    let mut leg_length = 0.0;
    for f in 0..bvh.frames {
        let Some(pose) = frame_pose(bvh, f) else {
            break;
        };
        if f == 0 {
            let l = &legs[0];
            leg_length = length(pose.positions[l.hip], pose.positions[l.knee])
                + length(pose.positions[l.knee], pose.positions[l.ankle]);
        }
        for (s, leg) in legs.iter().enumerate() {
            points[s][0].push(pose.positions[leg.ankle]);
            let toe = match leg.toe {
                ToePoint::EndSite(j) => pose.end_sites[j].unwrap_or(pose.positions[j]),
                ToePoint::Joint(j) => pose.positions[j],
            };
            points[s][1].push(toe);
        }
        visit(f, &legs, &pose);
    }
    if !(leg_length.is_finite() && leg_length > 0.0) {
        return Err(ContactError::ZeroLeg);
    }
    Ok(FootTracks {
        legs,
        points,
        frame_time: bvh.frame_time,
        leg_length,
    })
}

/// Contact frames of one foot.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointContacts {
    /// Per frame: the ankle touches the floor.
    pub ankle: Vec<bool>,
    /// Per frame: the toe touches the floor.
    pub toe: Vec<bool>,
}

impl PointContacts {
    /// Per frame: the ankle or the toe touches (the foot is in stance).
    pub fn foot(&self) -> Vec<bool> {
        self.ankle
            .iter()
            .zip(&self.toe)
            .map(|(&a, &t)| a || t)
            .collect()
    }

    /// Per frame and point: in contact in `self` or in `other` (of as
    /// many frames).
    pub fn or(&self, other: &PointContacts) -> PointContacts {
        let either = |a: &[bool], b: &[bool]| a.iter().zip(b).map(|(&x, &y)| x || y).collect();
        PointContacts {
            ankle: either(&self.ankle, &other.ankle),
            toe: either(&self.toe, &other.toe),
        }
    }

    /// Point `point`'s frames (0 ankle, 1 toe).
    pub fn point(&self, point: usize) -> &[bool] {
        if point == 0 { &self.ankle } else { &self.toe }
    }
}

/// Contacts of both feet (left then right).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Contacts {
    pub feet: [PointContacts; 2],
}

/// Runs of `true` as frame ranges.
pub fn runs(flags: &[bool]) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (f, &on) in flags.iter().chain(std::iter::once(&false)).enumerate() {
        match (on, start) {
            (true, None) => start = Some(f),
            (false, Some(s)) => {
                out.push(s..f);
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// One point's contact frames, as detected before and after joining:
/// `raw` has entry below both thresholds and exit above the height times
/// the hysteresis or above the speed; `settled` has then gaps of up to
/// `min_frames` filled (a jolt inside a stance: a swing lasts longer) and
/// runs shorter than `min_frames` dropped (unless the clip's first or last
/// frame cuts them).
struct Detected {
    raw: Vec<bool>,
    settled: Vec<bool>,
}

fn point_contacts(
    heights: impl Iterator<Item = f64>,
    speeds: &[f64],
    t: &Thresholds,
    hysteresis: f64,
    min_frames: usize,
) -> Detected {
    let mut on = false;
    let raw: Vec<bool> = heights
        .zip(speeds)
        .map(|(h, &v)| {
            // Hysteresis on the height only: a heel peeling off is slow at
            // first, and a wider speed band would keep it "in contact" for
            // frames after it has left its place.
            on = if on {
                h <= t.height * hysteresis && v <= t.speed
            } else {
                h <= t.height && v <= t.speed
            };
            on
        })
        .collect();
    let mut flags = raw.clone();
    let found = runs(&flags);
    for w in found.windows(2) {
        if w[1].start - w[0].end <= min_frames {
            flags[w[0].end..w[1].start]
                .iter_mut()
                .for_each(|x| *x = true);
        }
    }
    let n = flags.len();
    for r in runs(&flags) {
        // A stance cut by the clip's first or last frame is short because
        // the clip is, not because the foot only brushed the floor.
        let cut = r.start == 0 || r.end == n;
        if r.len() < min_frames && !cut {
            flags[r].iter_mut().for_each(|x| *x = false);
        }
    }
    Detected {
        raw,
        settled: flags,
    }
}

/// The contacts of every foot point against `floors` with thresholds `t`.
pub fn detect(
    tracks: &FootTracks,
    floors: &Floors,
    t: &Thresholds,
    o: &ContactOptions,
) -> Contacts {
    let feet = [0, 1].map(|s| {
        let floor = [floors.point(s, 0), floors.point(s, 1)];
        let [ankle, toe] =
            detect_points(&tracks.points[s], floor, tracks.frame_time, t, o).map(|d| d.settled);
        PointContacts { ankle, toe }
    });
    Contacts { feet }
}

/// Of the contacts [`detect`] finds for one foot (`points[0]` the ankle,
/// `points[1]` the toe, world, clip units, `frame_time` seconds apart, over
/// floors `floor`), the runs joined across a gap: a stance
/// the detector made whole over frames that move too fast to be contacts
/// of their own (those frames count in the slide).
pub(crate) fn joined_contacts(
    points: &[Vec<[f64; 3]>; 2],
    floor: [f64; 2],
    frame_time: f64,
    t: &Thresholds,
    o: &ContactOptions,
) -> PointContacts {
    let [ankle, toe] = detect_points(points, floor, frame_time, t, o).map(|d| {
        let mut joined = vec![false; d.settled.len()];
        for r in runs(&d.settled) {
            if r.clone().any(|f| !d.raw[f]) {
                joined[r].iter_mut().for_each(|x| *x = true);
            }
        }
        joined
    });
    PointContacts { ankle, toe }
}

/// Both points' contacts of one foot, before and after joining (as
/// [`joined_contacts`] takes them).
fn detect_points(
    points: &[Vec<[f64; 3]>; 2],
    floor: [f64; 2],
    frame_time: f64,
    t: &Thresholds,
    o: &ContactOptions,
) -> [Detected; 2] {
    let min_frames = ((o.min_duration_s / frame_time).round() as usize).max(1);
    [0, 1].map(|p| {
        let heights = points[p].iter().map(|q| q[1] - floor[p]);
        point_contacts(
            heights,
            &point_speeds(&points[p], frame_time, false),
            t,
            o.hysteresis,
            min_frames,
        )
    })
}

/// The stance phase of one foot.
#[derive(Debug, Clone, PartialEq)]
pub struct Stance {
    /// First frame of each stance (the strike).
    pub strikes: Vec<usize>,
    /// First frame after each stance (the lift-off; the clip's frame count
    /// when the stance lasts to the end).
    pub lift_offs: Vec<usize>,
    /// Share of the frames in stance (0..=1).
    pub duty_factor: f64,
    /// The strike's place in the cycle (fraction 0..1, circular mean over
    /// the strikes not at the clip's first frame), when a cycle length was
    /// given and there is one.
    pub strike_phase: Option<f64>,
    /// The lift-off's place in the cycle (as `strike_phase`).
    pub lift_off_phase: Option<f64>,
}

/// Circular mean of frame positions as a fraction of `cycle` frames.
fn phase_of(frames: &[usize], cycle: f64) -> Option<f64> {
    if frames.is_empty() || !(cycle.is_finite() && cycle > 0.0) {
        return None;
    }
    let (s, c) = frames.iter().fold((0.0, 0.0), |(s, c), &f| {
        let a = std::f64::consts::TAU * f as f64 / cycle;
        (s + a.sin(), c + a.cos())
    });
    if s.hypot(c) < 1e-9 {
        return None;
    }
    Some((s.atan2(c) / std::f64::consts::TAU).rem_euclid(1.0))
}

/// Stance phases of both feet (left then right) from their contacts.
pub fn stance(contacts: &Contacts, cycle_frames: Option<f64>) -> Vec<Stance> {
    contacts
        .feet
        .iter()
        .map(|pc| {
            let foot = pc.foot();
            let n = foot.len();
            let found = runs(&foot);
            // A stance cut by the clip's ends has no true strike or lift-off.
            let strikes: Vec<usize> = found.iter().map(|r| r.start).collect();
            let lift_offs: Vec<usize> = found.iter().map(|r| r.end).collect();
            let inner_strikes: Vec<usize> = strikes.iter().copied().filter(|&f| f > 0).collect();
            let inner_lifts: Vec<usize> = lift_offs.iter().copied().filter(|&f| f < n).collect();
            let duty = if n == 0 {
                0.0
            } else {
                foot.iter().filter(|&&x| x).count() as f64 / n as f64
            };
            let cycle = cycle_frames.unwrap_or(n as f64);
            Stance {
                strike_phase: cycle_frames.and_then(|_| phase_of(&inner_strikes, cycle)),
                lift_off_phase: cycle_frames.and_then(|_| phase_of(&inner_lifts, cycle)),
                strikes,
                lift_offs,
                duty_factor: duty,
            }
        })
        .collect()
}
