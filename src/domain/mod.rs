//! The pure domain library: plain data in, plain data or a typed error out.
//! Nothing here does I/O, touches a clock or global state, or knows about
//! HTTP; every function is deterministic.

pub mod bvh;
pub mod motion;
pub mod rng;
pub mod pca;
pub mod evaluate;
pub mod interpolate;
pub mod features;
pub mod synth;
pub mod cycle;
