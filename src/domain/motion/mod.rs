//! The motion model over a parsed clip: typed channels, angle unwrapping and
//! branch alignment, resampling, Euler <-> quaternion conversion in each
//! joint's own channel order, and forward kinematics.
//!
//! All angles are degrees; time is measured in frames unless a name says
//! seconds.
//!
//! ```
//! use motionsmith::domain::motion::{self, ResampleMethod};
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let clip = walker(&WalkerParams { heading_deg: 180.0, ..Default::default() }).unwrap();
//! // The root yaw crosses +-180 in the file; as a signal it is continuous.
//! let cols = motion::continuous_euler(&clip);
//! let yaw = motion::find_channel(&clip, "Hips", motionsmith::domain::bvh::Channel::Y_ROTATION).unwrap();
//! assert!(cols[yaw].windows(2).all(|w| (w[1] - w[0]).abs() < 20.0));
//! let half = motion::resample(&clip, 60, ResampleMethod::Slerp).unwrap();
//! assert_eq!(half.frames, 60);
//! let world = motion::world_positions(&half);
//! assert_eq!(world[0].len(), 22);
//! ```

pub mod align;
pub mod channels;
mod error;
pub mod fk;
pub mod resample;
pub mod rotation;

pub use align::{
    align_branch, align_clips, align_to_means, continuous_euler, mean, rotation_triples,
};

pub use channels::{
    channel_label, clip_from_columns, find_channel, is_rotation_channel, motion_root,
    position_channels, rewrap_columns, root_position_channels, root_rotation_channels,
    rotation_channels, unwrapped_columns,
};
pub use error::MotionError;
pub use fk::{end_site_positions, frame_pose, world_positions};
pub use resample::{ResampleMethod, resample, resample_cycle};

/// Unwraps an angle series in place (degrees): adds multiples of 360 so that
/// no step between neighbouring frames exceeds 180 degrees in magnitude.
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
