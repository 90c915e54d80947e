//! Oracle tests of the motion model and the synthetic walker, one file per
//! subject: the walker, angles (unwrapping, twins, branch alignment),
//! resampling, forward kinematics, and real clips (with `MOTIONSMITH_DATA`).

// Clips are indexed by frame and channel together throughout.
#![allow(clippy::needless_range_loop)]

use motionsmith::domain::bvh::{Bvh, Channel, Joint};
use motionsmith::domain::motion;
use motionsmith::domain::synth::{WalkerParams, walker};

#[allow(dead_code)]
#[path = "../common/mod.rs"]
mod common;

mod angles;
mod fk;
mod planted;
mod real;
mod resample;
mod walker;

fn angle_diff(a: f64, b: f64) -> f64 {
    motion::wrap_degrees(a - b).abs()
}

fn walk(params: WalkerParams) -> Bvh {
    walker(&params).expect("valid walker parameters")
}

const ZXY6: [Channel; 6] = Channel::POSITION_THEN_ZXY_ROTATION;

fn joint(name: &str, parent: Option<usize>, offset: [f64; 3], channels: &[Channel]) -> Joint {
    Joint {
        name: name.to_string(),
        parent,
        offset,
        channels: channels.to_vec(),
        end_site: None,
    }
}

/// A one-joint clip whose channels are the given columns.
fn clip_from(columns: &[Vec<f64>]) -> Bvh {
    let layout = Bvh {
        joints: vec![joint("Hips", None, [0.0; 3], &ZXY6)],
        frame_time: 1.0 / 30.0,
        frames: 0,
        values: Vec::new(),
    };
    layout.with_columns(columns)
}
