//! Integration tests of the HTTP service, through the router without a
//! socket (`tower::ServiceExt::oneshot`).

#[allow(dead_code)]
#[path = "../common/mod.rs"]
mod common;
mod cycle;
mod edit;
mod gait;
mod ground;
mod health;
mod helpers;
mod inspect;
mod limits;
mod malformed;
mod metrics;
mod openapi;
mod plots;
mod retarget;
mod synth;
mod variations;
