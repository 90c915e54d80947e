//! motionsmith: analysis and editing of human motion capture clips (BVH),
//! as a pure domain library ([`domain`]) behind an HTTP service ([`api`]).

pub mod api;
pub mod cache;
pub mod cli;
pub mod config;
pub mod domain;
