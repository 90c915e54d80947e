//! Angle series (degrees): wrapping into the file convention, the two ways
//! of unwrapping one series, unwrapping a joint's Euler triples with twin
//! flips removed, and the range that tells a still channel from a moving
//! one.
//!
//! ```
//! use motionsmith::domain::motion::{unwrap_degrees, unwrap_removing_twins, wrap_degrees};
//! let mut yaw = vec![170.0, -175.0, -160.0];
//! unwrap_degrees(&mut yaw);
//! assert_eq!(yaw, vec![170.0, 185.0, 200.0]);
//! assert_eq!(wrap_degrees(200.0), -160.0);
//! // Frame 1 is written as the twin of (10, 5, 20) plus one: it comes back.
//! let mut knee = vec![[10.0, 5.0, 20.0], [-169.0, 175.0, -159.0]];
//! unwrap_removing_twins(&mut knee, None);
//! assert!((knee[1][0] - 11.0).abs() < 1e-9 && (knee[1][1] - 5.0).abs() < 1e-9);
//! ```

use super::rotation::nearest_equivalent;

/// Largest range (degrees) of a channel that counts as still: quaternion
/// round trips leave ~1e-14 degrees of noise on channels that do not move.
pub const STILL_RANGE_DEG: f64 = 1e-9;

/// Wraps an angle (degrees) into the BVH file convention (-180, 180].
pub fn wrap_degrees(angle: f64) -> f64 {
    let mut a = angle % 360.0;
    if a <= -180.0 {
        a += 360.0;
    } else if a > 180.0 {
        a -= 360.0;
    }
    a
}

/// Unwraps an angle series in place (degrees): adds multiples of 360 so that
/// no step between neighbouring frames exceeds 180 degrees in magnitude.
/// Each sample moves by a whole number of turns from its own value.
pub fn unwrap_degrees(series: &mut [f64]) {
    let mut shift = 0.0;
    for i in 1..series.len() {
        let raw = series[i] + shift;
        let step = raw - series[i - 1];
        let turns = (step / 360.0).round();
        shift -= turns * 360.0;
        series[i] = raw - turns * 360.0;
    }
}

/// Unwraps an angle series in place (degrees) by adding up its steps, each
/// wrapped into (-180, 180]: unlike [`unwrap_degrees`] a step of exactly 180
/// stays +180 and rounding accumulates along the series. Cycle extraction
/// reads its signals this way.
pub fn unwrap_degrees_stepwise(series: &mut [f64]) {
    for i in 1..series.len() {
        series[i] = series[i - 1] + wrap_degrees(series[i] - series[i - 1]);
    }
}

/// Makes a joint's per-frame Euler triples (degrees) continuous in place:
/// each frame takes, among its triple, the twin and their 360-degree
/// shifts, the one nearest the previous frame's. Frame 0 is brought near
/// `first_near` when given, else kept as it is.
pub fn unwrap_removing_twins(triples: &mut [[f64; 3]], first_near: Option<[f64; 3]>) {
    let mut prev = first_near;
    for t in triples.iter_mut() {
        if let Some(p) = prev {
            *t = nearest_equivalent(*t, p);
        }
        prev = Some(*t);
    }
}

/// Range (max - min) of a series, in its units; 0 for an empty one.
pub fn range(series: &[f64]) -> f64 {
    let (lo, hi) = series
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if hi >= lo { hi - lo } else { 0.0 }
}
