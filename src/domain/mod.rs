//! The pure domain library: plain data in, plain data or a typed error out.
//! Nothing here does I/O, touches a clock or global state, or knows about
//! HTTP; every function is deterministic.

pub mod bvh;
pub mod contact;
pub mod cycle;
pub mod edit;
pub mod evaluate;
pub mod gait;
pub mod gltf;
pub mod humanoid;
pub mod interrupt;
pub mod mirror;
pub mod motion;
pub mod pca;
pub mod plot;
pub mod retarget;
pub mod rng;
pub mod synth;
