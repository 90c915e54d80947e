//! Cooperative cancellation for long computations.
//!
//! The domain has no clock; a caller that wants a time budget, or to stop
//! when its client has gone, passes an [`Interrupt`] whose
//! [`Interrupt::interrupted`] the long loops poll between units of work
//! (one start frame of a cycle search, one clip of a training set). The
//! answer must not change the result of work that completes: a computation
//! either finishes exactly as without the interrupt or stops with
//! [`Interrupted`].
//!
//! The convention: each interruptible operation is one function whose last
//! parameter is `interrupt: &dyn Interrupt` (`cycle::find_cycle`,
//! `cycle::extract_cycle`, `gait::cycle_of`, `gait::train`, `gait::score`,
//! `gait::emphasize`); a caller without a budget passes [`Never`]. There
//! are no `foo` / `foo_with` pairs.
//!
//! ```
//! use motionsmith::domain::interrupt::{Interrupt, Never};
//! assert!(!Never.interrupted());
//! ```

use std::sync::atomic::{AtomicBool, Ordering};

/// Asked between units of work: `true` means stop as soon as possible.
pub trait Interrupt: Sync {
    /// Whether the computation should stop now.
    fn interrupted(&self) -> bool;
}

/// Never interrupts: the default for callers without a budget.
#[derive(Debug, Clone, Copy, Default)]
pub struct Never;

impl Interrupt for Never {
    fn interrupted(&self) -> bool {
        false
    }
}

/// A flag another thread sets (the caller owns the policy: deadline,
/// disconnect, shutdown).
impl Interrupt for AtomicBool {
    fn interrupted(&self) -> bool {
        self.load(Ordering::Relaxed)
    }
}

/// The computation was stopped by its [`Interrupt`] before it finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the computation was interrupted before it finished")]
pub struct Interrupted;

/// `Err(Interrupted)` when `interrupt` says stop.
pub fn check(interrupt: &dyn Interrupt) -> Result<(), Interrupted> {
    if interrupt.interrupted() {
        Err(Interrupted)
    } else {
        Ok(())
    }
}
