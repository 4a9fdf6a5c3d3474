//! A wall-clock deadline for the long computations: redundancy removal
//! ([`crate::ops::minimize::minimized_until`]), vertex enumeration
//! ([`crate::ops::vertices::enumerate_until`]) and the double description's rebuild
//! ([`crate::DdPolytope::prune_or_rebuild_until`]). They check it between their rounds of
//! LPs or cuts and stop with [`crate::GeometryError::Interrupted`], leaving their input
//! as it was.

use crate::{GeometryError, Result};
use std::time::Instant;

/// When a long computation must stop (`Deadline::NONE`: never).
///
/// ```
/// use stmpc_geometry::Deadline;
/// use std::time::{Duration, Instant};
/// assert!(!Deadline::NONE.passed());
/// assert!(Deadline::at(Instant::now()).passed());
/// assert!(!Deadline::at(Instant::now() + Duration::from_secs(60)).passed());
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Deadline(Option<Instant>);

impl Deadline {
    /// No deadline.
    pub const NONE: Deadline = Deadline(None);

    /// Stop at `t`.
    pub fn at(t: Instant) -> Self {
        Deadline(Some(t))
    }

    /// Whether the deadline has passed.
    pub fn passed(&self) -> bool {
        self.0.is_some_and(|t| Instant::now() >= t)
    }

    /// [`GeometryError::Interrupted`] naming `what` once the deadline has passed.
    pub(crate) fn check(&self, what: &'static str) -> Result<()> {
        if self.passed() {
            return Err(GeometryError::Interrupted { what });
        }
        Ok(())
    }
}

impl From<Option<Instant>> for Deadline {
    fn from(t: Option<Instant>) -> Self {
        Deadline(t)
    }
}
