//! Sets of labelled synthetic walkers: the training data of the gait tests.
//!
//! Each planted attribute has two values, and each value may carry style
//! shifts. The attributes cross: attribute `k` takes its first value on
//! walkers whose index has bit `k` clear, so walker 0 has every first value,
//! walker 1 flips the first attribute, walker 2 the second, and so on. Apart
//! from the planted shifts, every walker varies on its own (period,
//! amplitude, phase, small constant offsets), drawn from one seeded stream,
//! so a set is the same on every machine.

use std::collections::BTreeMap;

use super::{SkeletonKind, StyleShift, SynthError, WalkerParams, check, skeleton, walker};
use crate::domain::bvh::{Axis, Bvh};
use crate::domain::motion::rotation_channels;
use crate::domain::rng::SplitMix64;

/// Most attributes a set can plant: walker indices carry one bit each.
pub const MAX_ATTRIBUTES: usize = 16;

/// One value of a planted attribute: its label and the style shifts
/// (degrees) the walkers with that value get.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantedValue {
    pub label: String,
    pub shifts: Vec<StyleShift>,
}

/// A two-valued label planted in a set of walkers.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantedAttribute {
    /// The label's name, as in a labels table (`gender`).
    pub name: String,
    /// The value of the walkers whose index has this attribute's bit clear.
    pub first: PlantedValue,
    /// The value of the others.
    pub second: PlantedValue,
}

impl PlantedAttribute {
    /// `first` carries `shifts` (degrees), `second` carries none.
    pub fn new(name: &str, first: &str, shifts: Vec<StyleShift>, second: &str) -> Self {
        PlantedAttribute {
            name: name.to_string(),
            first: PlantedValue {
                label: first.to_string(),
                shifts,
            },
            second: PlantedValue {
                label: second.to_string(),
                shifts: Vec::new(),
            },
        }
    }

    /// The second value carries `shifts` (degrees) too.
    pub fn with_second_shifts(mut self, shifts: Vec<StyleShift>) -> Self {
        self.second.shifts = shifts;
        self
    }

    /// `gender`: `female` holds both upper arms `arm_deg` degrees out from
    /// the body (UpperArm_L.Zrotation `+arm_deg`, UpperArm_R.Zrotation
    /// `-arm_deg`); `male` is unshifted.
    pub fn gender(arm_deg: f64) -> Self {
        let arms = vec![
            StyleShift::new("UpperArm_L", Axis::Z, arm_deg),
            StyleShift::new("UpperArm_R", Axis::Z, -arm_deg),
        ];
        PlantedAttribute::new("gender", "female", arms, "male")
    }

    /// `age`: `old` leans the spine forward `spine_deg` degrees
    /// (Spine.Xrotation) and bends the right knee `knee_deg` degrees more
    /// (LowerLeg_R.Xrotation); `young` is unshifted.
    pub fn age(spine_deg: f64, knee_deg: f64) -> Self {
        let shifts = vec![
            StyleShift::new("Spine", Axis::X, spine_deg),
            StyleShift::new("LowerLeg_R", Axis::X, knee_deg),
        ];
        PlantedAttribute::new("age", "old", shifts, "young")
    }
}

/// How each walker of a set differs from the base parameters. A spread of
/// zero draws no random number, so adding a spread changes the draws that
/// follow it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WalkerVariation {
    /// Seed of the variation draws (the frame noise of walker `i` is seeded
    /// with `base.seed + i` instead).
    pub seed: u64,
    /// Each walker's constant offsets: on every listed channel it adds
    /// `degrees * z` degrees, `z` standard normal, drawn per walker in list
    /// order (so `degrees` is a standard deviation).
    pub offsets: Vec<StyleShift>,
    /// Period in frames: `base.period_frames + period_spread_frames * u`,
    /// `u` uniform in [0, 1) per walker.
    pub period_spread_frames: f64,
    /// Amplitude scale: `base.amplitude_scale + amplitude_spread * u`.
    pub amplitude_spread: f64,
    /// Stride phase in cycles: `base.phase + phase_spread_cycles * u`.
    pub phase_spread_cycles: f64,
}

/// Parameters of [`labelled_walkers`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledWalkers {
    /// What every walker shares (skeleton, frames, fps, noise, ...); its
    /// `styles` apply to every walker, before the per-walker offsets and
    /// the planted shifts.
    pub base: WalkerParams,
    /// The planted labels, crossed over the walker index (module docs).
    pub attributes: Vec<PlantedAttribute>,
    pub variation: WalkerVariation,
}

impl Default for LabelledWalkers {
    /// The gait endpoints' set: 130-frame walks at 30 fps with 0.2 degrees
    /// of noise, `gender` (arms 8 degrees out) crossed with `age` (spine 7,
    /// right knee 6 degrees); each walker's period is 30 to 34 frames, its
    /// amplitude scale 0.92 to 1.04, and its head turned by a constant of
    /// about 0.7 degrees.
    fn default() -> Self {
        LabelledWalkers {
            base: WalkerParams {
                period_frames: 30.0,
                frames: 130,
                amplitude_scale: 0.92,
                noise_deg: 0.2,
                seed: 500,
                ..WalkerParams::default()
            },
            attributes: vec![
                PlantedAttribute::gender(8.0),
                PlantedAttribute::age(7.0, 6.0),
            ],
            variation: WalkerVariation {
                seed: 5,
                offsets: vec![StyleShift::new("Head", Axis::Y, 0.7)],
                period_spread_frames: 4.0,
                amplitude_spread: 0.12,
                phase_spread_cycles: 0.0,
            },
        }
    }
}

/// One walker of a set: its clip and its labels (attribute name to value).
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledWalker {
    pub clip: Bvh,
    pub labels: BTreeMap<String, String>,
}

/// One style shift of `degrees` on every rotation channel of `kind`'s
/// skeleton, in [`rotation_channels`] order: with
/// [`WalkerVariation::offsets`], every channel gets its own offset.
pub fn every_rotation_channel(kind: SkeletonKind, degrees: f64) -> Vec<StyleShift> {
    let layout = skeleton(kind);
    let channels = layout.channel_layout();
    rotation_channels(&layout)
        .into_iter()
        .map(|c| {
            let (joint, channel) = channels[c];
            StyleShift {
                joint: layout.joints[joint].name.clone(),
                channel,
                degrees,
            }
        })
        .collect()
}

/// `count` walkers with planted labels (see the module docs for which
/// walker gets which value). Errors on parameters the walker refuses, on
/// a non-finite spread, on more than [`MAX_ATTRIBUTES`] attributes or on
/// two attributes of one name.
///
/// ```
/// use motionsmith::domain::synth::{LabelledWalkers, labelled_walkers};
/// let set = labelled_walkers(4, &LabelledWalkers::default()).unwrap();
/// assert_eq!(set[0].labels["gender"], "female");
/// assert_eq!(set[1].labels["gender"], "male");
/// assert_eq!(set[2].labels["age"], "young");
/// assert_eq!(set[3].clip.frames, 130);
/// ```
pub fn labelled_walkers(
    count: usize,
    spec: &LabelledWalkers,
) -> Result<Vec<LabelledWalker>, SynthError> {
    validate(spec)?;
    let v = &spec.variation;
    let mut rng = SplitMix64::new(v.seed);
    (0..count)
        .map(|i| {
            let mut styles = spec.base.styles.clone();
            styles.extend(v.offsets.iter().map(|s| StyleShift {
                degrees: s.degrees * rng.normal(),
                ..s.clone()
            }));
            let mut labels = BTreeMap::new();
            for (k, attribute) in spec.attributes.iter().enumerate() {
                let value = if (i >> k) & 1 == 0 {
                    &attribute.first
                } else {
                    &attribute.second
                };
                styles.extend(value.shifts.iter().cloned());
                labels.insert(attribute.name.clone(), value.label.clone());
            }
            let params = WalkerParams {
                // Drawn in this order: period, amplitude, phase.
                period_frames: varied(spec.base.period_frames, v.period_spread_frames, &mut rng),
                amplitude_scale: varied(spec.base.amplitude_scale, v.amplitude_spread, &mut rng),
                phase: varied(spec.base.phase, v.phase_spread_cycles, &mut rng),
                seed: spec.base.seed.wrapping_add(i as u64),
                styles,
                ..spec.base.clone()
            };
            Ok(LabelledWalker {
                clip: walker(&params)?,
                labels,
            })
        })
        .collect()
}

/// `base + spread * u` with `u` uniform in [0, 1); a zero spread draws
/// nothing, so a set without that variation keeps the stream of the rest.
fn varied(base: f64, spread: f64, rng: &mut SplitMix64) -> f64 {
    if spread == 0.0 {
        base
    } else {
        base + spread * rng.next_f64()
    }
}

fn validate(spec: &LabelledWalkers) -> Result<(), SynthError> {
    let v = &spec.variation;
    let spreads = [
        v.period_spread_frames,
        v.amplitude_spread,
        v.phase_spread_cycles,
    ];
    check(
        "variation",
        spreads.iter().all(|s| s.is_finite()) && v.offsets.iter().all(|s| s.degrees.is_finite()),
        "spreads and offsets must be finite",
    )?;
    check(
        "attributes",
        spec.attributes.len() <= MAX_ATTRIBUTES,
        &format!("at most {MAX_ATTRIBUTES} attributes"),
    )?;
    let mut names: Vec<&str> = spec.attributes.iter().map(|a| a.name.as_str()).collect();
    names.sort_unstable();
    check(
        "attributes",
        names.windows(2).all(|w| w[0] != w[1]),
        "attribute names must differ",
    )
}

#[cfg(test)]
mod tests;
