//! Ground contact: where each foot touches the floor, and how well it stays
//! planted there (SPEC section 8).
//!
//! Positions come from forward kinematics ([`crate::domain::motion::fk`]) in
//! the clip's own length unit, Y up. Each foot has two points: the ankle
//! (the heel's contact point) and the toe (the toe joint's End Site, or the
//! toe joint, or the ankle's End Site). A point's floor is its 5th
//! percentile height over the clip (for several clips joined or blended,
//! over all of them: [`Floors::common`]). A point is in contact in a frame
//! when it is within 3 cm of its floor and moves slower than 30 cm/s; it
//! stays in contact until it rises above 1.25 times the height (hysteresis)
//! or moves faster than 30 cm/s, and contacts shorter than
//! 0.1 s are dropped, gaps of up to 0.1 s inside one are filled. The centimetre
//! thresholds assume a human leg of [`REFERENCE_LEG_CM`]; for another
//! skeleton they scale by its leg length (hip to knee to ankle), so a
//! CMU-like clip in its own unit gets the same contacts as the same walk in
//! centimetres.
//!
//! ```
//! use motionsmith::domain::contact::{ContactOptions, FeetSpec, ground_report};
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let clip = walker(&WalkerParams::default()).unwrap();
//! let report = ground_report(&clip, &FeetSpec::default(), &ContactOptions::default(), None, Some(32.0)).unwrap();
//! assert_eq!(report.stance.len(), 2);
//! assert!(report.measures.slide_per_contact_frame.is_finite());
//! ```

mod detect;
mod feet;
mod follow;
mod lock;
mod measure;
mod root;

pub use detect::{Contacts, FootTracks, PointContacts, Stance, detect, foot_tracks, runs, stance};
pub use feet::{FeetSpec, Leg, Side, ToePoint, find_legs};
pub use follow::foot_lock_following;
pub use lock::{FootLockOptions, FootLockReport, FootPaths, foot_lock};
pub use measure::{GroundMeasures, measure};
pub use root::{RootMotion, RootVelocity, in_place};

use crate::domain::bvh::Bvh;

/// The leg length (hip to knee to ankle, cm) the centimetre thresholds are
/// stated for: a Bandai Namco actor's leg.
pub const REFERENCE_LEG_CM: f64 = 80.0;

/// Why contacts could not be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContactError {
    #[error(
        "no {side} foot joint found by name (looked for Foot_L, LeftFoot, mixamorig:LeftFoot, lFoot, LeftAnkle and their right-hand twins); name the ankle joints explicitly"
    )]
    NoFoot { side: &'static str },
    #[error("no joint named `{joint}`")]
    UnknownJoint { joint: String },
    #[error("ankle joint `{ankle}` has no knee and hip above it")]
    ShortLeg { ankle: String },
    #[error("ankle joint `{ankle}` has no toe joint and no End Site")]
    NoToe { ankle: String },
    #[error("joint `{joint}` was given as both the left and the right ankle")]
    SameFoot { joint: String },
    #[error("the clip has {frames} frames; contacts need at least 3")]
    TooShort { frames: usize },
    #[error("the leg has zero length; contacts need a skeleton with legs")]
    ZeroLeg,
    #[error(
        "joint `{joint}` has no three rotation channels on distinct axes; foot locking rewrites them"
    )]
    NoRotationChannels { joint: String },
    #[error("option `{name}` is invalid: {reason}")]
    InvalidOption { name: &'static str, reason: String },
}

/// Contact thresholds, in centimetres for a [`REFERENCE_LEG_CM`] leg.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactOptions {
    /// Highest a point may be above its floor to touch it (cm).
    pub height_cm: f64,
    /// Fastest a touching point may move (cm/s).
    pub speed_cm_s: f64,
    /// A contact frame whose horizontal speed is above this slides (cm/s).
    pub slide_speed_cm_s: f64,
    /// A toe plants in a cycle when its slowest horizontal speed is below
    /// this (cm/s).
    pub plant_speed_cm_s: f64,
    /// Exit height over entry height (>= 1).
    pub hysteresis: f64,
    /// Shortest contact kept (seconds).
    pub min_duration_s: f64,
    /// The floor's percentile of a point's heights (0..=100).
    pub floor_percentile: f64,
}

impl Default for ContactOptions {
    /// 3 cm, 30 cm/s, slide above 10 cm/s, plant below 5 cm/s, hysteresis
    /// 1.25, 0.1 s, 5th percentile.
    fn default() -> Self {
        ContactOptions {
            height_cm: 3.0,
            speed_cm_s: 30.0,
            slide_speed_cm_s: 10.0,
            plant_speed_cm_s: 5.0,
            hysteresis: 1.25,
            min_duration_s: 0.1,
            floor_percentile: 5.0,
        }
    }
}

impl ContactOptions {
    /// Checks every option is finite and in range.
    pub fn validate(&self) -> Result<(), ContactError> {
        let positive = [
            ("height_cm", self.height_cm),
            ("speed_cm_s", self.speed_cm_s),
            ("slide_speed_cm_s", self.slide_speed_cm_s),
            ("plant_speed_cm_s", self.plant_speed_cm_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ContactError::InvalidOption {
                    name,
                    reason: format!("{v} must be finite and > 0"),
                });
            }
        }
        if !(self.hysteresis.is_finite() && self.hysteresis >= 1.0) {
            return Err(ContactError::InvalidOption {
                name: "hysteresis",
                reason: format!("{} must be finite and >= 1", self.hysteresis),
            });
        }
        if !(self.min_duration_s.is_finite() && self.min_duration_s >= 0.0) {
            return Err(ContactError::InvalidOption {
                name: "min_duration_s",
                reason: format!("{} must be finite and >= 0", self.min_duration_s),
            });
        }
        if !(self.floor_percentile.is_finite() && (0.0..=100.0).contains(&self.floor_percentile)) {
            return Err(ContactError::InvalidOption {
                name: "floor_percentile",
                reason: format!("{} must be in 0..=100", self.floor_percentile),
            });
        }
        Ok(())
    }
}

/// The thresholds in the clip's own length unit (per second for speeds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    pub height: f64,
    pub speed: f64,
    pub slide_speed: f64,
    pub plant_speed: f64,
}

impl Thresholds {
    /// `o`'s centimetre thresholds scaled to a leg of `leg_length` (clip
    /// units).
    pub fn scaled(o: &ContactOptions, leg_length: f64) -> Thresholds {
        let k = leg_length / REFERENCE_LEG_CM;
        Thresholds {
            height: o.height_cm * k,
            speed: o.speed_cm_s * k,
            slide_speed: o.slide_speed_cm_s * k,
            plant_speed: o.plant_speed_cm_s * k,
        }
    }
}

/// The floor height (clip units) of each foot point: `[left, right]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floors {
    pub ankle: [f64; 2],
    pub toe: [f64; 2],
}

impl Floors {
    /// One floor for several clips on the same skeleton: each point's
    /// percentile over all their frames.
    pub fn common(tracks: &[&FootTracks], percentile: f64) -> Floors {
        let mut ankle = [0.0; 2];
        let mut toe = [0.0; 2];
        for s in 0..2 {
            let heights = |point: usize| -> Vec<f64> {
                tracks
                    .iter()
                    .flat_map(|t| t.points[s][point].iter().map(|p| p[1]))
                    .collect()
            };
            ankle[s] = percentile_of(heights(0), percentile);
            toe[s] = percentile_of(heights(1), percentile);
        }
        Floors { ankle, toe }
    }

    /// The floor of point `point` (0 ankle, 1 toe) of side index `side`.
    pub fn point(&self, side: usize, point: usize) -> f64 {
        if point == 0 {
            self.ankle[side]
        } else {
            self.toe[side]
        }
    }

    /// Every floor moved by `dy` (clip units).
    pub fn raised(&self, dy: f64) -> Floors {
        Floors {
            ankle: self.ankle.map(|h| h + dy),
            toe: self.toe.map(|h| h + dy),
        }
    }
}

/// The floor of several clips of one skeleton together (each point's
/// default percentile over all their frames); `None` when a clip's feet
/// are not found.
pub fn common_floor(clips: &[&Bvh], spec: &FeetSpec) -> Option<Floors> {
    let tracks: Vec<FootTracks> = clips
        .iter()
        .map(|c| foot_tracks(c, spec).ok())
        .collect::<Option<_>>()?;
    let refs: Vec<&FootTracks> = tracks.iter().collect();
    Some(Floors::common(
        &refs,
        ContactOptions::default().floor_percentile,
    ))
}

/// The `p`th percentile (linear between order statistics) of `values`; 0
/// for none.
pub(crate) fn percentile_of(mut values: Vec<f64>, p: f64) -> f64 {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let rank = (p / 100.0).clamp(0.0, 1.0) * (values.len() - 1) as f64;
    let lo = rank.floor() as usize;
    let hi = (lo + 1).min(values.len() - 1);
    values[lo] + (values[hi] - values[lo]) * (rank - lo as f64)
}

/// Everything known about a clip's ground contact.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundReport {
    /// The legs the feet belong to (left, right).
    pub legs: [Leg; 2],
    /// Hip to knee to ankle of the left leg in the first frame (clip units).
    pub leg_length: f64,
    pub thresholds: Thresholds,
    /// The clip's own floors.
    pub floors: Floors,
    /// The floors the sink and float measures are taken against (the own
    /// floors unless a reference was given).
    pub reference_floors: Floors,
    pub contacts: Contacts,
    /// Left then right.
    pub stance: Vec<Stance>,
    pub measures: GroundMeasures,
}

/// Contacts, stance phases and measures of `bvh` (see the module docs).
/// `reference` is the floor to measure sinking and floating against (an
/// edit's input floor); `cycle_frames` the cycle length (frames) for the
/// stance phase and the per-cycle plant test (the whole clip is one cycle
/// when `None`).
pub fn ground_report(
    bvh: &Bvh,
    spec: &FeetSpec,
    o: &ContactOptions,
    reference: Option<&Floors>,
    cycle_frames: Option<f64>,
) -> Result<GroundReport, ContactError> {
    let tracks = foot_tracks(bvh, spec)?;
    ground_report_of(&tracks, o, None, reference, cycle_frames)
}

/// [`ground_report`] from tracks already computed; `floors` overrides the
/// clip's own floors for detection (one floor for several clips).
pub fn ground_report_of(
    tracks: &FootTracks,
    o: &ContactOptions,
    floors: Option<&Floors>,
    reference: Option<&Floors>,
    cycle_frames: Option<f64>,
) -> Result<GroundReport, ContactError> {
    o.validate()?;
    let own = Floors::common(&[tracks], o.floor_percentile);
    let floors = floors.copied().unwrap_or(own);
    let reference = reference.copied().unwrap_or(floors);
    let thresholds = Thresholds::scaled(o, tracks.leg_length);
    let contacts = detect(tracks, &floors, &thresholds, o);
    let stance = stance(&contacts, cycle_frames);
    let measures = measure(tracks, &contacts, &reference, &thresholds, cycle_frames);
    Ok(GroundReport {
        legs: tracks.legs.clone(),
        leg_length: tracks.leg_length,
        thresholds,
        floors,
        reference_floors: reference,
        contacts,
        stance,
        measures,
    })
}

#[cfg(test)]
pub(crate) mod scripted;
#[cfg(test)]
mod tests;
