//! The operations: what each endpoint and each offline subcommand does,
//! free of HTTP and of files' and terminals' concerns. Both
//! [`crate::api`] (HTTP) and [`crate::cli`] (offline) call the same
//! function here, so for the same input and options the CLI writes the
//! endpoint's bytes.
//!
//! Each module holds one operation or one family: its request and answer
//! types (serde, and utoipa derives that document them), their validation,
//! the mapping of its domain errors to a [`problem::Problem`], and one run
//! function taking the interrupt (`&dyn Interrupt`) last where the work
//! is long. The service passes its time budget; the CLI passes
//! [`crate::domain::interrupt::Never`].

pub mod analyze;
pub mod answer;
pub mod cycle;
pub mod edit;
pub mod gait;
pub mod ground;
pub mod inspect;
pub mod labels;
pub mod mirror;
pub mod models;
pub mod plots;
pub mod problem;
pub mod retarget;
pub mod synth;
pub mod variations;

use crate::domain::bvh::{self, Bvh, BvhLimits};
use problem::Problem;

/// Parses one BVH text of a request field with the given limits; name the
/// field with [`Problem::in_field`] when a request holds several clips.
pub fn parse_clip(text: &str, limits: &BvhLimits) -> Result<Bvh, Problem> {
    bvh::parse(text, limits).map_err(Problem::from)
}
