//! motionsmith: analysis and editing of human motion capture clips (BVH).
//!
//! The layers, each depending only on those before it:
//!
//! - [`domain`]: the pure library (parsing, cycles, editing, PCA gait
//!   features, plots): no I/O, no HTTP, no clocks.
//! - [`ops`]: one function per operation, with its request and answer
//!   types, their validation and the [`ops::problem::Problem`] of each
//!   domain error; shared by both front ends below.
//! - [`api`]: the HTTP service (axum): extraction, routing, layers and
//!   rendering of the ops' answers and problems.
//! - [`cli`]: the command line: its arguments, the offline subcommands'
//!   files and printing.
//!
//! [`config`] holds the server's settings and [`cache`] the trained models
//! kept between requests, [`store`] the optional shared model store behind
//! the cache; none of them knows the front ends.

pub mod api;
pub mod cache;
pub mod cli;
pub mod config;
pub mod domain;
pub mod ops;
pub mod store;
