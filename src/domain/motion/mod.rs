//! The motion model over a parsed clip: typed channels, angle wrapping and
//! unwrapping, continuous Euler channels and branch alignment, linear
//! resampling, Euler <-> quaternion conversion in each joint's own channel
//! order, and forward kinematics.
//!
//! Each primitive exists once, here. Where two variants are needed they
//! stand side by side, named for what differs:
//! - one series: [`unwrap_degrees`] (whole turns per sample) and
//!   [`unwrap_degrees_stepwise`] (sums wrapped steps; cycle extraction);
//! - one joint's triples: [`unwrap_removing_twins`] (picks among the triple
//!   and its twin, exact);
//! - a whole clip: [`unwrapped_columns`] (plain unwrap, twin flips stay) and
//!   [`continuous_euler`] (through quaternions, no twin flips);
//! - resampling: [`resample_linear`] (open stretch) and
//!   [`resample_cycle_linear`] (one period with its drift; from any phase:
//!   [`resample_cycle_linear_from`]).
//!
//! All angles are degrees; time is measured in frames unless a name says
//! seconds.
//!
//! ```
//! use motionsmith::domain::motion::{self, resample_linear};
//! use motionsmith::domain::synth::{walker, WalkerParams};
//! let clip = walker(&WalkerParams { heading_deg: 180.0, ..Default::default() }).unwrap();
//! // The root yaw crosses +-180 in the file; as a signal it is continuous.
//! let cols = motion::continuous_euler(&clip);
//! let yaw = motion::find_channel(&clip, "Hips", motionsmith::domain::bvh::Channel::Y_ROTATION).unwrap();
//! assert!(cols[yaw].windows(2).all(|w| (w[1] - w[0]).abs() < 20.0));
//! let half = resample_linear(&cols[yaw], 60);
//! assert_eq!(half.len(), 60);
//! let world = motion::world_positions(&clip);
//! assert_eq!(world[0].len(), 22);
//! ```

pub mod align;
pub mod angles;
pub mod channels;
pub mod fk;
pub mod ik;
pub mod resample;
pub mod rotation;

pub use align::{align_to_pose, continuous_euler, rotation_triples};
pub use angles::{
    STILL_RANGE_DEG, range, unwrap_degrees, unwrap_degrees_stepwise, unwrap_removing_twins,
    wrap_degrees,
};
pub use channels::{
    channel_label, clip_from_columns, find_channel, is_rotation_channel, motion_root,
    moving_rotation_channels, position_channels, rewrap_columns, root_position_channels,
    root_rotation_channels, rotation_channels, unwrapped_columns,
};
pub use fk::{end_site_positions, frame_pose, local_translation, world_positions};
pub use resample::{resample_cycle_linear, resample_cycle_linear_from, resample_linear};
