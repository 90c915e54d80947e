//! Foot locking: pinning each stance foot where it struck (two-bone IK on
//! hip, knee and ankle) and releasing it smoothly at lift-off.
//!
//! Each foot point (ankle, toe) carries a correction: target position minus
//! the clip's own. While the point is in contact the correction holds it at
//! its pin, the place the corrected point had at the contact's first frame
//! (raised to the floor when it was under it), so nothing jumps at a strike;
//! the pin fixes the point's ground position and its lowest height, so a
//! heel rising before lift-off rises as captured (a rise that comes back
//! down within the contact, a bob, is held down). A toe flat on the floor
//! while its heel is in contact is pinned too, even when it moves too fast
//! in the clip to count as a contact of its own.
//! A point out of contact while the other point of its foot is pinned
//! follows that point's correction (the foot moves as one piece); a point
//! with neither pinned has no correction of its own. Whenever a point's
//! rule changes other than at a strike, the difference between its
//! corrected path so far and the new rule becomes an offset that fades to
//! zero over the release time with continuous position and velocity (the
//! decay curve of the seam inertialization). The foot stays rigid: the
//! corrected toe keeps the clip's distance from the corrected ankle; while
//! the toe is pinned the ankle moves instead, so a heel rolling off turns
//! the foot about its pinned toe (the ankle then moves over the ground by
//! about h^2 / 2L for a heel rise h on a foot of length L). Targets never go under the
//! floor. Then per frame and leg: the foot turns about the ankle target so
//! the toe points at its target, the leg's two-bone IK puts the ankle on
//! its target, and the new hip, knee and ankle rotations are written back
//! into their own Euler channels, nearest the clip's own angles. Frames
//! whose corrections are zero keep every value bit for bit.
//!
//! The output is then read as the measures read it: where its own contact
//! detector joins a stance across frames the lock left as captured (a toe
//! scuffing along the floor after lift-off until the release slows it, a
//! heel touching down a frame before the clip's contact and rolling onto
//! it), those stances are pinned whole and the foot is locked again.
//!
//! One forward-kinematics pass gives the tracks and the leg orientations;
//! the output's foot points follow from the IK without a second pass.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::domain::bvh::Bvh;
use crate::domain::edit::inertialize::decaying_offset;
use crate::domain::motion::fk::Pose;
use crate::domain::motion::ik::{SOFT_REACH, TwoBoneSolution, two_bone_ik};
use crate::domain::motion::rotation::{EulerOrder, joint_rotation_order, quat_to_euler};

use super::detect::{Contacts, FootTracks, PointContacts, foot_tracks_visiting, joined_contacts};
use super::feet::Leg;
use super::measure::GroundMeasures;
use super::{ContactError, ContactOptions, FeetSpec, Floors, Thresholds, ground_report_of};

/// How to lock the feet.
#[derive(Debug, Clone, PartialEq)]
pub struct FootLockOptions {
    pub contact: ContactOptions,
    /// Seconds over which a released foot returns to the clip's own motion
    /// after lift-off (and eases onto its pin before a strike).
    pub release_s: f64,
}

impl Default for FootLockOptions {
    /// Default contacts, 0.2 s release.
    fn default() -> Self {
        FootLockOptions {
            contact: ContactOptions::default(),
            release_s: 0.2,
        }
    }
}

impl FootLockOptions {
    /// Checks the contact options and that `release_s` is finite and >= 0.
    pub fn validate(&self) -> Result<(), ContactError> {
        self.contact.validate()?;
        if !(self.release_s.is_finite() && self.release_s >= 0.0) {
            return Err(ContactError::InvalidOption {
                name: "release_s",
                reason: format!("{} must be finite and >= 0", self.release_s),
            });
        }
        Ok(())
    }
}

/// What foot locking did.
#[derive(Debug, Clone, PartialEq)]
pub struct FootLockReport {
    /// The floors contacts were detected against and both measures taken
    /// against (clip units).
    pub floors: Floors,
    /// The measures of the clip as it came in and as it goes out (against
    /// the same floors).
    pub before: GroundMeasures,
    pub after: GroundMeasures,
    /// Point-frames pinned (ankle and toe, both feet).
    pub pinned_frames: usize,
    /// The frames pinned, per foot (left then right) and point: the
    /// input's contacts, a toe flat on the floor under a heel in contact,
    /// and frames the output would otherwise show as contacts of its own.
    pub pinned: [PointContacts; 2],
    /// Leg-frames where the ankle's target was out of the leg's reach (the
    /// leg is stretched toward it instead).
    pub unreachable_frames: usize,
    /// Largest distance an ankle was moved (clip units).
    pub largest_correction: f64,
}

/// What the IK needs of one leg in one frame: world orientations (child to
/// world) of the hip's parent, hip, knee and ankle, and world positions of
/// hip, knee and ankle (clip units).
struct LegPose {
    parent: Matrix3<f64>,
    hip: Matrix3<f64>,
    knee: Matrix3<f64>,
    ankle: Matrix3<f64>,
    hip_at: Vector3<f64>,
    knee_at: Vector3<f64>,
    ankle_at: Vector3<f64>,
}

fn leg_pose(bvh: &Bvh, leg: &Leg, pose: &Pose) -> LegPose {
    let at = |j: usize| Vector3::from(pose.positions[j]);
    LegPose {
        parent: bvh.joints[leg.hip]
            .parent
            .map_or_else(Matrix3::identity, |p| pose.orientations[p]),
        hip: pose.orientations[leg.hip],
        knee: pose.orientations[leg.knee],
        ankle: pose.orientations[leg.ankle],
        hip_at: at(leg.hip),
        knee_at: at(leg.knee),
        ankle_at: at(leg.ankle),
    }
}

/// Where a joint's three rotation channels sit in a frame row.
#[derive(Debug, Clone, Copy)]
struct EulerSlot {
    order: EulerOrder,
    columns: [usize; 3],
}

fn euler_slot(bvh: &Bvh, offsets: &[usize], joint: usize) -> Result<EulerSlot, ContactError> {
    let (order, at) = joint_rotation_order(&bvh.joints[joint]).ok_or_else(|| {
        ContactError::NoRotationChannels {
            joint: bvh.joints[joint].name.clone(),
        }
    })?;
    Ok(EulerSlot {
        order,
        columns: at.map(|i| offsets[joint] + i),
    })
}

/// Writes local rotation `m` into `slot` of `row`, on the Euler branch
/// nearest the row's current angles.
fn write_rotation(row: &mut [f64], slot: EulerSlot, m: Matrix3<f64>) {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    let near = slot.columns.map(|c| row[c]);
    let angles = quat_to_euler(slot.order, &q, Some(near));
    for (c, v) in slot.columns.into_iter().zip(angles) {
        row[c] = v;
    }
}

/// How a foot point's correction is made in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Rule {
    /// In contact: held at its pin.
    Pinned,
    /// Out of contact, the foot's other point pinned: its correction.
    Follow,
    /// Neither point in contact: none.
    Free,
}

/// One point's rule since frame `since`, its pin (when pinned) and the
/// offset (value and velocity per frame at `since`) fading over the
/// release.
struct PointState {
    rule: Rule,
    pin: Vector3<f64>,
    offset: Vector3<f64>,
    offset_velocity: Vector3<f64>,
    since: usize,
}

fn fading(x0: &Vector3<f64>, v0: &Vector3<f64>, k: f64, frames: f64) -> Vector3<f64> {
    Vector3::from_fn(|i, _| decaying_offset(x0[i], v0[i], k, frames))
}

/// Moves frame `f`'s corrected toe (or, when `move_ankle`, the corrected
/// ankle) along the ankle-toe line so the two are as far apart as in the
/// clip (`ankle0`, `toe0`): the foot is rigid, and the corrections must say
/// where its points really go, or the next rule change would start from a
/// place the foot never was.
fn keep_foot_length(
    c: &mut [Vec<Vector3<f64>>; 2],
    f: usize,
    ankle0: Vector3<f64>,
    toe0: Vector3<f64>,
    move_ankle: bool,
) {
    if c[0][f] == Vector3::zeros() && c[1][f] == Vector3::zeros() {
        return;
    }
    let (ankle, toe) = (ankle0 + c[0][f], toe0 + c[1][f]);
    let length = (toe0 - ankle0).norm();
    let Some(dir) = (toe - ankle).try_normalize(f64::MIN_POSITIVE) else {
        return;
    };
    if move_ankle {
        c[0][f] = toe - dir * length - ankle0;
    } else {
        c[1][f] = ankle + dir * length - toe0;
    }
}

/// Per frame, the lowest height (clip units) the point still comes down to
/// before its contact ends (its own height out of contact). A point that
/// rises in contact and comes back down (an emphasised heel bobbing while
/// the toe is down) stays down: with both points of a rigid foot pinned
/// over the ground a bob can only slide one of them. A rise that lasts to
/// the contact's end (the heel rolling off) is kept as captured.
fn lowest_ahead_in_contact(points: &[[f64; 3]], on: &[bool]) -> Vec<f64> {
    let mut lowest: Vec<f64> = points.iter().map(|q| q[1]).collect();
    for f in (0..lowest.len().saturating_sub(1)).rev() {
        if on[f] && on[f + 1] {
            lowest[f] = lowest[f].min(lowest[f + 1]);
        }
    }
    lowest
}

/// A toe counts as down on a pinned heel within this share of the contact
/// height over its floor: flat on the floor, not still swinging down about
/// the heel (pinning that would drag the heel).
const TOE_DOWN: f64 = 0.25;

/// `on` with the toe also in contact wherever the ankle is and the toe is
/// down (at most `toe_top`, clip units): a toe flat on the floor but moving
/// too fast to count as a contact in the clip would, following the pinned
/// heel, slow into one in the output and slide there.
fn toe_down_on_pinned_heel(toe: &[[f64; 3]], on: &PointContacts, toe_top: f64) -> PointContacts {
    let mut out = on.clone();
    for (f, t) in out.toe.iter_mut().enumerate() {
        *t = *t || (on.ankle[f] && toe[f][1] <= toe_top);
    }
    out
}

/// Locking passes at most: each also pins the stances the previous pass's
/// output joined across fast frames.
const CONTACT_PASSES: usize = 3;

/// Where one frame's foot really goes: `realize(f, ankle, toe)` takes
/// the frame's wanted ankle and toe (world, clip units) and gives the
/// positions the leg reaches (floors, foot rigidity, the leg's reach).
type Realize<'a> = dyn FnMut(usize, Vector3<f64>, Vector3<f64>) -> [Vector3<f64>; 2] + 'a;

/// [`Realize`] that also says something of the frame (`S`: the leg's IK).
type RealizeSaying<'a, S> =
    dyn FnMut(usize, Vector3<f64>, Vector3<f64>) -> ([Vector3<f64>; 2], S) + 'a;

/// The corrections (clip units, per frame) of one foot's ankle and toe
/// (`points[0]`, `points[1]`) with contacts `on`, pins raised to `floor`
/// (ankle's, toe's), released over `release_frames`; and the point-frames
/// pinned. With `guide` (per point, per frame) a pin moves over the ground
/// as its guide moves from the contact's first frame, and its height
/// moves as its guide's (see [`super::foot_lock_following`]). Each frame's corrections
/// are those of the positions `realize` gives, so a rule change fades from
/// where the foot really was (a stretched leg's ankle short of its pin),
/// not from where it was wanted.
fn corrections(
    points: &[Vec<[f64; 3]>; 2],
    on: &PointContacts,
    floor: [f64; 2],
    release_frames: f64,
    guide: Option<&[Vec<[f64; 3]>; 2]>,
    realize: &mut Realize<'_>,
) -> ([Vec<Vector3<f64>>; 2], usize) {
    let n = points[0].len();
    let orig = |p: usize, f: usize| Vector3::from(points[p][f]);
    let lowest_ahead = [0, 1].map(|p| lowest_ahead_in_contact(&points[p], on.point(p)));
    let mut c: [Vec<Vector3<f64>>; 2] = [Vec::with_capacity(n), Vec::with_capacity(n)];
    let mut state = [0, 1].map(|_| PointState {
        rule: Rule::Free,
        pin: Vector3::zeros(),
        offset: Vector3::zeros(),
        offset_velocity: Vector3::zeros(),
        since: 0,
    });
    let mut pinned = 0;
    for f in 0..n {
        let touching = [on.ankle[f], on.toe[f]];
        let rules = [0, 1].map(|p| match (touching[p], touching[1 - p]) {
            (true, _) => Rule::Pinned,
            (false, true) => Rule::Follow,
            (false, false) => Rule::Free,
        });
        // A point that follows reads the other point's correction of this
        // frame: that point goes first.
        let order = if rules[0] == Rule::Follow {
            [1, 0]
        } else {
            [0, 1]
        };
        for p in order {
            let other = 1 - p;
            let rule = rules[p];
            // The rule's own correction at frame `g` (<= f).
            let wanted = |c: &[Vec<Vector3<f64>>; 2],
                          pin: &Vector3<f64>,
                          since: usize,
                          g: usize| match (rule, guide) {
                (Rule::Pinned, Some(path)) => {
                    let mut w = pin + Vector3::from(path[p][g])
                        - Vector3::from(path[p][since])
                        - orig(p, g);
                    w.y = pin.y + path[p][g][1] - path[p][since][1] - orig(p, g).y;
                    w
                }
                // The pin holds the point's ground position and keeps it
                // from sinking; a point rising in contact for good (the
                // heel rolling off) keeps its own height, so lift-off does
                // not have to catch it up, while a rise it comes back down
                // from (a bob) is held at the lowest height still ahead.
                (Rule::Pinned, None) => {
                    let mut w = pin - orig(p, g);
                    w.y = pin.y.max(lowest_ahead[p][g]) - orig(p, g).y;
                    w
                }
                (Rule::Follow, _) => c[other][g],
                (Rule::Free, _) => Vector3::zeros(),
            };
            if f == 0 || rule != state[p].rule {
                // Where the realized path was heading: its last correction
                // and velocity carried one frame on.
                let last = f.checked_sub(1).map_or_else(Vector3::zeros, |g| c[p][g]);
                let velocity = if f >= 2 {
                    c[p][f - 1] - c[p][f - 2]
                } else {
                    Vector3::zeros()
                };
                let heading = last + velocity;
                let s = &mut state[p];
                let previous = std::mem::replace(&mut s.rule, rule);
                s.since = f;
                if rule == Rule::Pinned {
                    s.pin = orig(p, f) + heading;
                    if guide.is_none() && previous == Rule::Follow {
                        // The foot already stands on its other point: this
                        // one strikes where the foot put it, not where the
                        // clip's own turn of the foot about that point would
                        // carry it this frame. (A guided pin moves as its
                        // guide does, that turn included.)
                        let at = orig(p, f - 1) + c[p][f - 1];
                        s.pin.x = at.x;
                        s.pin.z = at.z;
                    }
                    s.pin.y = s.pin.y.max(floor[p]);
                    s.offset = Vector3::zeros();
                    s.offset_velocity = Vector3::zeros();
                } else {
                    let now = wanted(&c, &s.pin, s.since, f);
                    let before = f
                        .checked_sub(1)
                        .map_or(now, |g| wanted(&c, &s.pin, s.since, g));
                    s.offset = heading - now;
                    s.offset_velocity = velocity - (now - before);
                }
            }
            let s = &state[p];
            let fade = fading(
                &s.offset,
                &s.offset_velocity,
                (f - s.since) as f64,
                release_frames,
            );
            let value = wanted(&c, &s.pin, s.since, f) + fade;
            c[p].push(value);
            if rule == Rule::Pinned {
                pinned += 1;
            }
        }
        // A pinned toe anchors the foot.
        keep_foot_length(&mut c, f, orig(0, f), orig(1, f), rules[1] == Rule::Pinned);
        let (ankle0, toe0) = (orig(0, f), orig(1, f));
        let [ankle, toe] = realize(f, ankle0 + c[0][f], toe0 + c[1][f]);
        c[0][f] = ankle - ankle0;
        c[1][f] = toe - toe0;
    }
    (c, pinned)
}

/// One foot as the lock reads it: its ankle and toe (`points[0]`,
/// `points[1]`, world, clip units, per frame), their contacts in the clip,
/// floors (ankle's, toe's) and, for pins that follow, their guides.
struct Foot<'a> {
    points: &'a [Vec<[f64; 3]>; 2],
    contacts: &'a PointContacts,
    floor: [f64; 2],
    guide: Option<&'a [Vec<[f64; 3]>; 2]>,
}

/// How the output's contacts are detected (as the measures detect them).
struct OutputDetection<'a> {
    frame_time: f64,
    thresholds: &'a Thresholds,
    options: &'a ContactOptions,
}

/// What [`settled_corrections`] gives: the foot's points as realized
/// (world, clip units), the frames pinned and their count, and what
/// `realize` said of each frame in the last pass.
struct Settled<S> {
    points: [Vec<[f64; 3]>; 2],
    pinned: PointContacts,
    pinned_frames: usize,
    solved: Vec<S>,
}

/// [`corrections`] on the clip's contacts (and a toe down under a heel in
/// contact), then again on the stances the output's own detector joins
/// across frames left as captured, until it joins none
/// (`CONTACT_PASSES` at most). `realize` is as in [`corrections`] and says
/// something of each frame (`S`: the leg's IK) that the last pass keeps.
fn settled_corrections<S>(
    foot: &Foot<'_>,
    detection: &OutputDetection<'_>,
    release_frames: f64,
    realize: &mut RealizeSaying<'_, S>,
) -> Settled<S> {
    let toe_top = foot.floor[1] + TOE_DOWN * detection.thresholds.height;
    let mut on = toe_down_on_pinned_heel(&foot.points[1], foot.contacts, toe_top);
    let mut pass = 1;
    loop {
        let mut solved = Vec::with_capacity(foot.points[0].len());
        let mut realize_pass = |f: usize, ankle: Vector3<f64>, toe: Vector3<f64>| {
            let (reached, said) = realize(f, ankle, toe);
            solved.push(said);
            reached
        };
        let (c, pinned_frames) = corrections(
            foot.points,
            &on,
            foot.floor,
            release_frames,
            foot.guide,
            &mut realize_pass,
        );
        let points = [0, 1].map(|p| {
            foot.points[p]
                .iter()
                .zip(&c[p])
                .map(|(q, d)| [q[0] + d.x, q[1] + d.y, q[2] + d.z])
                .collect::<Vec<_>>()
        });
        // The output is measured by its own contacts. Where its detector
        // joins a stance across frames moving too fast to be contacts (a
        // released toe scuffing along the floor until it slows, a heel
        // striking a hair slower than in the clip and rolling forward
        // onto its pinned stance), those frames would slide as captured:
        // the joined stance is pinned whole. A released point starting
        // from rest (its next frames slow, but contacts of their own) is
        // not held longer.
        let joined = joined_contacts(
            &points,
            foot.floor,
            detection.frame_time,
            detection.thresholds,
            detection.options,
        );
        let grown = toe_down_on_pinned_heel(&foot.points[1], &on.or(&joined), toe_top);
        if grown == on || pass == CONTACT_PASSES {
            return Settled {
                points,
                pinned: on,
                pinned_frames,
                solved,
            };
        }
        on = grown;
        pass += 1;
    }
}

/// What the IK makes of one leg-frame: the leg's rotations and the foot's
/// turn about the ankle.
struct LegSolution {
    ik: TwoBoneSolution,
    foot_turn: UnitQuaternion<f64>,
}

/// The positions one leg-frame's foot reaches for a wanted `ankle` and
/// `toe` (world, clip units): both kept over their floors, the foot turned
/// about the ankle toward the toe (lifted whole when the toe would still
/// be under its floor), the ankle where the leg's IK puts it, the toe
/// rigidly after it. `None` when the wanted positions are the clip's own
/// (the leg is left as it is).
fn solve_leg(
    lp: &LegPose,
    ankle0: Vector3<f64>,
    toe0: Vector3<f64>,
    mut ankle: Vector3<f64>,
    mut toe: Vector3<f64>,
    floor: [f64; 2],
    shortest_turn: bool,
) -> Option<(LegSolution, [Vector3<f64>; 2])> {
    ankle.y = ankle.y.max(floor[0]);
    toe.y = toe.y.max(floor[1]);
    if ankle == ankle0 && toe == toe0 {
        return None;
    }
    let foot = toe0 - ankle0;
    let foot_turn = UnitQuaternion::rotation_between(&foot, &(toe - ankle))
        .unwrap_or_else(UnitQuaternion::identity);
    // A toe still under its floor (the foot cannot reach its target's
    // height by turning) lifts the whole foot.
    let toe_end = ankle + foot_turn * foot;
    if toe_end.y < floor[1] {
        ankle.y += floor[1] - toe_end.y;
    }
    let mut ik = two_bone_ik(
        lp.hip_at,
        lp.knee_at,
        lp.ankle_at,
        ankle,
        lp.knee * Vector3::x(),
        SOFT_REACH,
    );
    if shortest_turn {
        ik = super::follow::turned_as_one_piece(lp.hip_at, lp.knee_at, lp.ankle_at, ik);
    }
    let reached = [ik.ankle, ik.ankle + foot_turn * foot];
    Some((LegSolution { ik, foot_turn }, reached))
}

/// `bvh` with its stance feet pinned. Contacts are detected against
/// `floors` (the clip's own when `None`: pass one floor for several clips
/// joined or blended, or an edit's input floor); no toe ends below them.
/// `cycle_frames` is the cycle length for the per-cycle plant measure.
pub fn foot_lock(
    bvh: &Bvh,
    spec: &FeetSpec,
    floors: Option<&Floors>,
    cycle_frames: Option<f64>,
    o: &FootLockOptions,
) -> Result<(Bvh, FootLockReport), ContactError> {
    let locked = lock_feet(bvh, spec, floors, cycle_frames, o, None)?;
    Ok((locked.bvh, locked.report))
}

/// Where each foot point goes, per frame: `[side][point][frame]` (side 0
/// left, 1 right; point 0 ankle, 1 toe; world, clip units).
pub type FootPaths = [[Vec<[f64; 3]>; 2]; 2];

/// What [`lock_feet`] gives: the locked clip and its report, the locked
/// clip's foot tracks as the IK placed them (no second kinematics pass) and
/// the contacts it detected in the clip as it came in.
pub(super) struct LockedFeet {
    pub bvh: Bvh,
    pub report: FootLockReport,
    pub placed: FootTracks,
    pub input_contacts: Contacts,
}

/// [`foot_lock`], pins following `paths` when given.
pub(super) fn lock_feet(
    bvh: &Bvh,
    spec: &FeetSpec,
    floors: Option<&Floors>,
    cycle_frames: Option<f64>,
    o: &FootLockOptions,
    paths: Option<&FootPaths>,
) -> Result<LockedFeet, ContactError> {
    o.validate()?;
    let mut poses: [Vec<LegPose>; 2] = [Vec::new(), Vec::new()];
    let tracks = foot_tracks_visiting(bvh, spec, |_, legs, pose| {
        for (s, leg) in legs.iter().enumerate() {
            poses[s].push(leg_pose(bvh, leg, pose));
        }
    })?;
    let floors = floors
        .copied()
        .unwrap_or_else(|| Floors::common(&[&tracks], o.contact.floor_percentile));
    let before = ground_report_of(
        &tracks,
        &o.contact,
        Some(&floors),
        Some(&floors),
        cycle_frames,
    )?;
    let offsets = bvh.channel_offsets();
    let release_frames = o.release_s / bvh.frame_time;
    let mut out = bvh.clone();
    let mut after: FootTracks = tracks.clone();
    let mut pinned_frames = 0;
    let mut pinned_flags = [0, 1].map(|_| PointContacts {
        ankle: Vec::new(),
        toe: Vec::new(),
    });
    let mut unreachable_frames = 0;
    let mut largest_correction: f64 = 0.0;
    for (s, leg) in tracks.legs.iter().enumerate() {
        let [hip_slot, knee_slot, ankle_slot] =
            [leg.hip, leg.knee, leg.ankle].map(|j| euler_slot(bvh, &offsets, j));
        let (hip_slot, knee_slot, ankle_slot) = (hip_slot?, knee_slot?, ankle_slot?);
        let floor = [floors.ankle[s], floors.toe[s]];
        let mut realize = |f: usize, ankle: Vector3<f64>, toe: Vector3<f64>| {
            let ankle0 = Vector3::from(tracks.points[s][0][f]);
            let toe0 = Vector3::from(tracks.points[s][1][f]);
            match solve_leg(
                &poses[s][f],
                ankle0,
                toe0,
                ankle,
                toe,
                floor,
                paths.is_some(),
            ) {
                Some((solution, reached)) => (reached, Some(solution)),
                None => ([ankle0, toe0], None),
            }
        };
        let Settled {
            points,
            pinned: pinned_at,
            pinned_frames: pinned,
            solved,
        } = settled_corrections(
            &Foot {
                points: &tracks.points[s],
                contacts: &before.contacts.feet[s],
                floor,
                guide: paths.map(|g| &g[s]),
            },
            &OutputDetection {
                frame_time: bvh.frame_time,
                thresholds: &before.thresholds,
                options: &o.contact,
            },
            release_frames,
            &mut realize,
        );
        pinned_frames += pinned;
        pinned_flags[s] = pinned_at;
        after.points[s] = points;
        for (f, (lp, solution)) in poses[s].iter().zip(&solved).enumerate() {
            let Some(LegSolution { ik, foot_turn }) = solution else {
                continue;
            };
            if !ik.reached {
                unreachable_frames += 1;
            }
            let hip_w = ik.hip_turn.to_rotation_matrix().into_inner() * lp.hip;
            let knee_w = (ik.hip_turn * ik.knee_bend)
                .to_rotation_matrix()
                .into_inner()
                * lp.knee;
            let ankle_w = foot_turn.to_rotation_matrix().into_inner() * lp.ankle;
            let row = out.frame_mut(f);
            write_rotation(row, hip_slot, lp.parent.transpose() * hip_w);
            write_rotation(row, knee_slot, hip_w.transpose() * knee_w);
            write_rotation(row, ankle_slot, knee_w.transpose() * ankle_w);
            let ankle0 = Vector3::from(tracks.points[s][0][f]);
            largest_correction = largest_correction.max((ik.ankle - ankle0).norm());
        }
    }
    let measured = ground_report_of(
        &after,
        &o.contact,
        Some(&floors),
        Some(&floors),
        cycle_frames,
    )?;
    Ok(LockedFeet {
        bvh: out,
        report: FootLockReport {
            floors,
            before: before.measures,
            after: measured.measures,
            pinned_frames,
            pinned: pinned_flags,
            unreachable_frames,
            largest_correction,
        },
        placed: after,
        input_contacts: before.contacts,
    })
}

#[cfg(test)]
mod tests;
