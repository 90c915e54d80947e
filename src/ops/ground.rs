//! Ground contact in the operations' answers (SPEC section 8, issue 12):
//! the request options every clip edit shares (`contacts`, `foot_lock`,
//! `root_motion`, the ankle names) and the `ground` part of their reports.
//!
//! Every option can be switched off, and with `contacts: false`,
//! `foot_lock: false` and `root_motion: keep` an edit answers exactly what
//! it answered before ground contact existed.

use serde::{Deserialize, Deserializer, Serialize};
use utoipa::ToSchema;

use super::problem::Problem;
use crate::domain::bvh::Bvh;
use crate::domain::contact::{
    self, ContactError, ContactOptions, FeetSpec, Floors, FootLockOptions, FootPaths,
    GroundMeasures, GroundReport, RootMotion, foot_tracks, ground_report_of,
};

impl From<ContactError> for Problem {
    fn from(e: ContactError) -> Self {
        let detail = e.to_string();
        match e {
            ContactError::InvalidOption { name, .. } => Problem::unprocessable(detail)
                .with_type("ground/invalid-option")
                .in_field(name),
            _ => Problem::unprocessable(detail).with_type("ground/no-feet"),
        }
    }
}

/// A boolean option given as JSON `true`/`false` or as the query strings
/// `"true"`/`"false"` (flattened options reach serde as strings from a
/// query).
fn flag<'de, D: Deserializer<'de>>(d: D) -> Result<Option<bool>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Flag {
        Bool(bool),
        Text(String),
    }
    match Option::<Flag>::deserialize(d)? {
        None => Ok(None),
        Some(Flag::Bool(b)) => Ok(Some(b)),
        Some(Flag::Text(t)) => match t.as_str() {
            "true" => Ok(Some(true)),
            "false" => Ok(Some(false)),
            other => Err(serde::de::Error::custom(format!(
                "expected true or false, got `{}`",
                other.chars().take(40).collect::<String>()
            ))),
        },
    }
}

/// Whether a clip answer reports contacts unless told otherwise.
pub const DEFAULT_CONTACTS: bool = true;
/// Whether an edit locks the feet unless told otherwise.
pub const DEFAULT_FOOT_LOCK: bool = true;

/// Contact options of every clip answer (extract-cycle, evaluate and the
/// edits).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, ToSchema)]
pub struct ContactParams {
    /// Add `ground` to the report: each foot's contacts, stance phase and
    /// the slide, sink and plant measures (default true). A skeleton whose
    /// feet are not recognised gets `ground.unavailable` unless this is set
    /// explicitly (then 422 `ground/no-feet`).
    #[serde(default, deserialize_with = "flag")]
    pub contacts: Option<bool>,
    /// The left ankle (foot) joint, when its name is not recognised
    /// (recognised: `Foot_L`, `LeftFoot`, `mixamorig:LeftFoot`, `lFoot`,
    /// `LeftAnkle`, ...).
    #[serde(default)]
    pub left_foot: Option<String>,
    /// The right ankle (foot) joint, likewise.
    #[serde(default)]
    pub right_foot: Option<String>,
}

/// Horizontal root travel of an edit's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RootMotionParam {
    /// The root travels (default).
    #[default]
    Keep,
    /// The horizontal travel is taken out (a treadmill walk) and
    /// `ground.root_velocity` gives it back per frame.
    InPlace,
}

/// Ground options of the edits (loop, connect, blend, emphasize).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, ToSchema)]
pub struct GroundParams {
    #[serde(flatten)]
    pub contact: ContactParams,
    /// Pin each stance foot where it struck (two-bone IK on hip, knee and
    /// ankle), keep the toes out of the floor, release at lift-off
    /// smoothly (default true; false gives the edit as it was before
    /// foot locking).
    #[serde(default, deserialize_with = "flag")]
    pub foot_lock: Option<bool>,
    /// `keep` (default) or `in_place`.
    #[serde(default)]
    pub root_motion: Option<RootMotionParam>,
}

/// The contact options resolved: what to do and whether it was asked for
/// explicitly (then a skeleton without recognised feet is an error).
#[derive(Debug, Clone, PartialEq)]
pub struct GroundPlan {
    pub contacts: bool,
    pub foot_lock: bool,
    pub root_motion: RootMotion,
    /// Contacts or foot locking were asked for explicitly.
    pub explicit: bool,
    pub feet: FeetSpec,
    /// Seconds a released foot takes back to the clip's own motion (the
    /// foot lock's `release_s`; the lock's default unless an operation
    /// sets its own).
    pub release_s: f64,
}

impl GroundPlan {
    /// Whether the plan looks at the feet (contacts or locking).
    pub fn wants_feet(&self) -> bool {
        self.contacts || self.foot_lock
    }

    /// The foot lock options of the plan (default contacts).
    pub fn lock_options(&self) -> FootLockOptions {
        FootLockOptions {
            contact: ContactOptions::default(),
            release_s: self.release_s,
        }
    }
}

impl ContactParams {
    /// The plan of an operation that reports contacts only.
    pub fn plan(&self) -> GroundPlan {
        GroundPlan {
            contacts: self.contacts.unwrap_or(DEFAULT_CONTACTS),
            foot_lock: false,
            root_motion: RootMotion::Keep,
            explicit: self.contacts == Some(true),
            feet: FeetSpec {
                left: self.left_foot.clone(),
                right: self.right_foot.clone(),
            },
            release_s: FootLockOptions::default().release_s,
        }
    }
}

impl GroundParams {
    /// The plan of an edit: foot locking on unless switched off.
    pub fn plan(&self) -> GroundPlan {
        let mut plan = self.contact.plan();
        plan.foot_lock = self.foot_lock.unwrap_or(DEFAULT_FOOT_LOCK);
        plan.explicit |= self.foot_lock == Some(true);
        plan.root_motion = match self.root_motion.unwrap_or_default() {
            RootMotionParam::Keep => RootMotion::Keep,
            RootMotionParam::InPlace => RootMotion::InPlace,
        };
        plan
    }
}

/// The contact thresholds in the clip's length unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ThresholdsOut {
    /// Highest above the floor a touching point may be (3 cm for an 80 cm leg).
    pub height: f64,
    /// Fastest a touching point may move, units per second (30 cm/s).
    pub speed: f64,
    /// A contact frame faster than this slides, units per second (10 cm/s).
    pub slide_speed: f64,
    /// A toe plants in a cycle when it slows below this, units per second (5 cm/s).
    pub plant_speed: f64,
}

/// Floor heights (clip units) of each foot point, `[left, right]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FloorsOut {
    pub ankle: [f64; 2],
    pub toe: [f64; 2],
}

impl From<&Floors> for FloorsOut {
    fn from(f: &Floors) -> Self {
        FloorsOut {
            ankle: f.ankle,
            toe: f.toe,
        }
    }
}

/// One foot's contacts and stance phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FootOut {
    /// `left` or `right`.
    pub side: String,
    /// The ankle joint's name.
    pub ankle_joint: String,
    /// Frames the ankle (heel) touches the floor, as `[first, end)` ranges.
    pub ankle_contacts: Vec<[usize; 2]>,
    /// Frames the toe touches the floor, as `[first, end)` ranges.
    pub toe_contacts: Vec<[usize; 2]>,
    /// First frame of each stance (ankle or toe touching).
    pub strikes: Vec<usize>,
    /// First frame after each stance.
    pub lift_offs: Vec<usize>,
    /// Share of the frames in stance.
    pub duty_factor: f64,
    /// Strike and lift-off as a fraction of the cycle (circular mean), when
    /// the clip has a known cycle and the stance a strike or lift-off inside it.
    pub strike_phase: Option<f64>,
    pub lift_off_phase: Option<f64>,
}

/// How well the feet stay on the ground. Lengths in clip units
/// (centimetres for the Bandai clips), speeds in units per second.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MeasuresOut {
    /// Point-frames in contact (ankle and toe of both feet).
    pub contact_frames: usize,
    /// Horizontal travel of the contact points per contact frame.
    pub slide_per_contact_frame: f64,
    /// Share of contact frames sliding faster than `thresholds.slide_speed`.
    pub sliding_share: f64,
    /// Deepest any foot point goes below the floor.
    pub deepest_below_floor: f64,
    /// Deepest a toe goes below the floor.
    pub deepest_toe_below_floor: f64,
    /// Largest median height above the floor of a point's contact frames.
    pub stance_float: f64,
    /// The largest, over both toes and every cycle, of the toe's slowest
    /// horizontal speed in that cycle.
    pub slowest_toe_speed_worst_cycle: f64,
    /// The slowest horizontal toe speed anywhere.
    pub slowest_toe_speed: f64,
    /// Every toe slows below `thresholds.plant_speed` in every cycle.
    pub planted_every_cycle: bool,
    /// Cycles of the plant test.
    pub cycles: usize,
}

impl From<&GroundMeasures> for MeasuresOut {
    fn from(m: &GroundMeasures) -> Self {
        MeasuresOut {
            contact_frames: m.contact_frames,
            slide_per_contact_frame: m.slide_per_contact_frame,
            sliding_share: m.sliding_share,
            deepest_below_floor: m.deepest_below_floor,
            deepest_toe_below_floor: m.deepest_toe_below_floor,
            stance_float: m.stance_float,
            slowest_toe_speed_worst_cycle: m.slowest_toe_speed_worst_cycle,
            slowest_toe_speed: m.slowest_toe_speed,
            planted_every_cycle: m.planted_every_cycle,
            cycles: m.cycles,
        }
    }
}

/// What foot locking did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FootLockOut {
    /// The measures of the edit before locking (same floor).
    pub before: MeasuresOut,
    /// Point-frames pinned.
    pub pinned_frames: usize,
    /// Frames where a pin was out of the leg's reach.
    pub unreachable_frames: usize,
    /// Largest distance an ankle was moved (clip units).
    pub largest_correction: f64,
}

/// Contacts, stance and measures of the answer's clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ContactsOut {
    /// Hip to knee to ankle in the first frame (clip units).
    pub leg_length: f64,
    pub thresholds: ThresholdsOut,
    /// The floor the contacts and measures are taken against (for connect
    /// and blend one floor of all inputs, for emphasize the input's).
    pub floor: FloorsOut,
    /// Left then right.
    pub feet: Vec<FootOut>,
    /// Of the answer's clip (before `in_place` takes the travel out).
    pub measures: MeasuresOut,
}

/// The `ground` part of a report.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct GroundOut {
    /// When `contacts` is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<ContactsOut>,
    /// When `foot_lock` is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_lock: Option<FootLockOut>,
    /// With `root_motion: in_place`: per frame, the horizontal velocity
    /// `[x, z]` (units per second) of the travel taken out; summing
    /// `velocity * frame_time` over frames 0..k gives the travel up to
    /// frame k.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub root_velocity: Option<Vec<[f64; 2]>>,
    /// Why there are no contacts and no foot locking: the skeleton's feet
    /// were not recognised (name them with `left_foot` and `right_foot`)
    /// or the clip is too short.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unavailable: Option<String>,
}

fn ranges(flags: &[bool]) -> Vec<[usize; 2]> {
    contact::runs(flags)
        .into_iter()
        .map(|r| [r.start, r.end])
        .collect()
}

fn contacts_out(bvh: &Bvh, r: &GroundReport) -> ContactsOut {
    let feet = r
        .stance
        .iter()
        .zip(&r.contacts.feet)
        .zip(&r.legs)
        .map(|((st, pc), leg)| FootOut {
            side: leg.side.name().to_string(),
            ankle_joint: bvh.joints[leg.ankle].name.clone(),
            ankle_contacts: ranges(&pc.ankle),
            toe_contacts: ranges(&pc.toe),
            strikes: st.strikes.clone(),
            lift_offs: st.lift_offs.clone(),
            duty_factor: st.duty_factor,
            strike_phase: st.strike_phase,
            lift_off_phase: st.lift_off_phase,
        })
        .collect();
    ContactsOut {
        leg_length: r.leg_length,
        thresholds: ThresholdsOut {
            height: r.thresholds.height,
            speed: r.thresholds.speed,
            slide_speed: r.thresholds.slide_speed,
            plant_speed: r.thresholds.plant_speed,
        },
        floor: (&r.reference_floors).into(),
        feet,
        measures: (&r.measures).into(),
    }
}

/// Where an edit's answer stands: `floors` is the floor its feet must stay
/// on (one floor of all inputs, or the input's; the clip's own when
/// `None`), `cycle_frames` its cycle length for the stance phase and the
/// per-cycle plant test.
#[derive(Debug, Clone, Copy, Default)]
pub struct Ground<'a> {
    pub floors: Option<&'a Floors>,
    pub cycle_frames: Option<f64>,
}

impl<'a> Ground<'a> {
    /// On `floors`, no known cycle.
    pub fn on(floors: Option<&'a Floors>) -> Self {
        Ground {
            floors,
            cycle_frames: None,
        }
    }
}

/// The `ground` of a report on a clip that is answered unchanged
/// (evaluate, inspect-like operations): contacts only.
pub fn report(clip: &Bvh, plan: &GroundPlan, at: Ground<'_>) -> Result<Option<GroundOut>, Problem> {
    if !plan.contacts {
        return Ok(None);
    }
    let only_contacts = GroundPlan {
        foot_lock: false,
        root_motion: RootMotion::Keep,
        ..plan.clone()
    };
    let mut out = GroundOut::default();
    match feet(clip, &only_contacts, at, None) {
        Ok((_, contacts, _)) => out.contacts = contacts,
        Err(e) if plan.explicit => return Err(e.into()),
        Err(e) => out.unavailable = Some(e.to_string()),
    }
    Ok(Some(out))
}

/// Runs the plan on an edit's answer `clip`: foot locking, then the
/// contact report, then `in_place`. Returns the clip to answer and the
/// report's `ground` (None when the plan does nothing).
pub fn apply(
    clip: Bvh,
    plan: &GroundPlan,
    at: Ground<'_>,
) -> Result<(Bvh, Option<GroundOut>), Problem> {
    apply_following(clip, plan, at, None)
}

/// [`apply`] with the stance feet locked onto `paths` when given
/// ([`contact::foot_lock_following`]: a retargeted clip's feet follow the
/// source's).
pub fn apply_following(
    clip: Bvh,
    plan: &GroundPlan,
    at: Ground<'_>,
    paths: Option<&FootPaths>,
) -> Result<(Bvh, Option<GroundOut>), Problem> {
    let in_place = plan.root_motion == RootMotion::InPlace;
    if !plan.contacts && !plan.foot_lock && !in_place {
        return Ok((clip, None));
    }
    let mut out = GroundOut::default();
    let mut clip = clip;
    if plan.wants_feet() {
        match feet(&clip, plan, at, paths) {
            Ok((locked, contacts, lock)) => {
                if let Some(locked) = locked {
                    clip = locked;
                }
                out.contacts = contacts;
                out.foot_lock = lock;
            }
            Err(e) if plan.explicit => return Err(e.into()),
            Err(e) => out.unavailable = Some(e.to_string()),
        }
    }
    if in_place {
        let (placed, v) = contact::in_place(&clip, at.cycle_frames);
        clip = placed;
        out.root_velocity = Some(v.velocity);
    }
    Ok((clip, Some(out)))
}

type FeetWork = (Option<Bvh>, Option<ContactsOut>, Option<FootLockOut>);

/// Foot locking and the contact report of `clip`, as the plan asks.
fn feet(
    clip: &Bvh,
    plan: &GroundPlan,
    at: Ground<'_>,
    paths: Option<&FootPaths>,
) -> Result<FeetWork, ContactError> {
    let o = plan.lock_options();
    let options = o.contact.clone();
    let (locked, lock) = if plan.foot_lock {
        let (locked, r) = match paths {
            Some(p) => {
                contact::foot_lock_following(clip, &plan.feet, at.floors, at.cycle_frames, &o, p)?
            }
            None => contact::foot_lock(clip, &plan.feet, at.floors, at.cycle_frames, &o)?,
        };
        let out = FootLockOut {
            before: (&r.before).into(),
            pinned_frames: r.pinned_frames,
            unreachable_frames: r.unreachable_frames,
            largest_correction: r.largest_correction,
        };
        (Some(locked), Some(out))
    } else {
        (None, None)
    };
    let contacts = if plan.contacts {
        let answered = locked.as_ref().unwrap_or(clip);
        let tracks = foot_tracks(answered, &plan.feet)?;
        let r = ground_report_of(&tracks, &options, at.floors, at.floors, at.cycle_frames)?;
        Some(contacts_out(answered, &r))
    } else {
        None
    };
    Ok((locked, contacts, lock))
}
