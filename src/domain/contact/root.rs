//! Root motion for engines: taking the horizontal travel out of a clip.
//!
//! The travel is the motion root's horizontal path smoothed over one cycle
//! (a centred box of one stride, applied as `I - (I - B)^5`, which keeps
//! the slow changes of speed in the travel): what is left, the sway of the hips over
//! the stance foot and the surge within each step, stays in the clip. The
//! sway is part of the walk's style and of its balance (the body moves over
//! the planted foot); an engine that moves the character by the reported
//! velocity wants the steady travel, not a velocity that wobbles twice a
//! stride. Past the clip's ends the path is continued by one cycle's
//! travel, so the sway stays up to the first and last frame (a clip shorter
//! than two cycles has the box shrunk to fit instead).
//!
//! ```
//! use motionsmith::domain::contact::in_place;
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let walk = walker(&WalkerParams { frames: 128, ..WalkerParams::default() }).unwrap();
//! let (treadmill, travel) = in_place(&walk, Some(32.0));
//! assert_eq!(treadmill.frames, 128);
//! assert_eq!(travel.velocity.len(), 128);
//! ```

use crate::domain::bvh::{Axis, Bvh};
use crate::domain::cycle::{CycleOptions, find_cycle};
use crate::domain::interrupt::Never;
use crate::domain::motion::root_position_channels;

/// Box passes of the travel smoothing (see `in_place`).
const TRAVEL_PASSES: usize = 5;

/// Whether the clip keeps its horizontal travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RootMotion {
    /// The root travels as captured.
    #[default]
    Keep,
    /// The horizontal travel is taken out (a treadmill walk); the travel
    /// comes back as a velocity per frame.
    InPlace,
}

/// The horizontal travel taken out of a clip.
#[derive(Debug, Clone, PartialEq)]
pub struct RootVelocity {
    /// Per frame, the removed travel's horizontal velocity `[x, z]` (clip
    /// units per second): summing `velocity[f] * frame_time` over frames
    /// `0..k` gives the travel removed between frame 0 and frame `k`. The
    /// last frame repeats the one before it.
    pub velocity: Vec<[f64; 2]>,
    /// The box the travel was smoothed with (frames): the cycle given or
    /// found, else one second.
    pub window_frames: f64,
}

/// The centred box mean of `x` over `window` frames (real: the end samples
/// count by their overlap). Beyond the ends the series goes on one cycle
/// (`window` rounded) over, shifted by that cycle's travel, so a steady
/// walk keeps its sway up to the first and last frame; a clip shorter than
/// two cycles has the box shrunk to fit instead.
fn box_mean(x: &[f64], window: f64) -> Vec<f64> {
    let n = x.len();
    let period = window.round() as usize;
    let repeats = period >= 1 && n > 2 * period;
    // x[g] for g outside 0..n: the same phase one cycle in, moved back by
    // the travel over that first (or last) cycle.
    let at = |g: isize| -> f64 {
        if g < 0 {
            let k = (g + period as isize) as usize;
            x[k] - (x[period] - x[0])
        } else if g as usize >= n {
            let k = g as usize - period;
            x[k] + (x[n - 1] - x[n - 1 - period])
        } else {
            x[g as usize]
        }
    };
    (0..n)
        .map(|f| {
            let half = if repeats {
                (0.5 * window).min(period as f64 - 0.5)
            } else {
                // At most the distance to the nearer end, plus half a
                // sample so the end frame itself counts whole.
                (0.5 * window).min(f.min(n - 1 - f) as f64 + 0.5).max(0.5)
            };
            let reach = (half - 0.5).ceil() as isize;
            let (mut sum, mut weight) = (0.0, 0.0);
            for k in -reach..=reach {
                let w = ((k as f64 + 0.5).min(half) - (k as f64 - 0.5).max(-half)).max(0.0);
                sum += w * at(f as isize + k);
                weight += w;
            }
            if weight > 0.0 { sum / weight } else { x[f] }
        })
        .collect()
}

/// The stride of `bvh` in frames, by the cycle search; one second when the
/// clip does not repeat.
fn stride_frames(bvh: &Bvh) -> f64 {
    match find_cycle(bvh, &CycleOptions::default(), &Never) {
        Ok(r) if r.period_frames >= 2 => r.period_frames as f64,
        _ => 1.0 / bvh.frame_time,
    }
}

/// `bvh` with the motion root's horizontal travel removed (see the module
/// docs), and the travel as a velocity per frame. `cycle_frames` is the
/// stride (frames) to smooth over; `None` finds it with the cycle search.
/// A clip without horizontal root channels, or with fewer than two frames,
/// comes back unchanged with zero velocities.
pub fn in_place(bvh: &Bvh, cycle_frames: Option<f64>) -> (Bvh, RootVelocity) {
    let n = bvh.frames;
    let layout = bvh.channel_layout();
    let channel = |axis: Axis| {
        root_position_channels(bvh)
            .into_iter()
            .find(|&c| layout[c].1.axis == axis)
    };
    let mut velocity = vec![[0.0, 0.0]; n];
    let mut out = bvh.clone();
    let window = match cycle_frames {
        Some(c) if c.is_finite() && c >= 1.0 => c,
        _ if n >= 2 => stride_frames(bvh),
        _ => 1.0,
    };
    if n >= 2 && bvh.frame_time > 0.0 {
        for (k, axis) in [(0, Axis::X), (1, Axis::Z)] {
            let Some(c) = channel(axis) else { continue };
            let x: Vec<f64> = (0..n).map(|f| bvh.value(f, c)).collect();
            // The travel is what is left after the residual (I - B)^k x is
            // taken off: a box of one cycle has no gain at the stride's own
            // frequency and its step's, so the sway stays whole in the
            // residual, while each pass takes more of the walk's slow
            // changes of speed out of it. Two passes left up to 1.46 cm of
            // drift in the treadmill clip of real walks, five leave 0.91.
            let mut residual = x.clone();
            for _ in 0..TRAVEL_PASSES {
                let mean = box_mean(&residual, window);
                for (r, m) in residual.iter_mut().zip(&mean) {
                    *r -= m;
                }
            }
            let travel: Vec<f64> = x.iter().zip(&residual).map(|(a, r)| a - r).collect();
            for f in 0..n {
                out.frame_mut(f)[c] = x[f] - (travel[f] - travel[0]);
                if f + 1 < n {
                    velocity[f][k] = (travel[f + 1] - travel[f]) / bvh.frame_time;
                }
            }
            velocity[n - 1][k] = velocity[n - 2][k];
        }
    }
    (
        out,
        RootVelocity {
            velocity,
            window_frames: window,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_box_keeps_a_straight_line_and_removes_a_cycle_of_sway() {
        let period = 32.0;
        let x: Vec<f64> = (0..160)
            .map(|f| {
                let t = f as f64;
                3.0 * t + 4.0 * (std::f64::consts::TAU * t / period).sin()
            })
            .collect();
        let m = box_mean(&x, period);
        // Away from the ends the sway is gone (up to the box's sampling of
        // a sine: well under a tenth of its amplitude) and the line stays.
        for (f, v) in m.iter().enumerate().take(140).skip(20) {
            assert!((v - 3.0 * f as f64).abs() < 0.1, "frame {f}: {v}");
        }
        // A steady walk is continued past its ends: the sway stays there too.
        assert!(m[0].abs() < 0.1 && (m[159] - 3.0 * 159.0).abs() < 0.1);
        let short = box_mean(&x[..40], period);
        assert_eq!((short[0], short[39]), (x[0], x[39]));
        let line: Vec<f64> = (0..50).map(|f| 7.0 - 0.25 * f as f64).collect();
        for (a, b) in box_mean(&line, 11.5).iter().zip(&line) {
            assert!((a - b).abs() < 1e-9);
        }
    }
}
