//! When a long computation must stop: a wall-clock deadline and a stop request (a
//! cancel flag, a pending Ctrl-C), carried by the [`crate::Context`] of redundancy removal
//! ([`crate::ops::minimize::minimized`]), vertex enumeration
//! ([`crate::ops::vertices::enumerate`]), the facets of a zonotope
//! ([`crate::Zonotope::to_hpolytope`]), and given to the double description's rebuild
//! ([`crate::DdPolytope::prune_or_rebuild`]) and to containment margins
//! ([`crate::ops::containment::containment_margin`]). They check it between their rounds of LPs
//! or cuts and stop with [`crate::GeometryError::Interrupted`], leaving their input as
//! it was.

use crate::{GeometryError, Result};
use std::cell::RefCell;
use std::sync::Arc;
use std::time::Instant;

thread_local! {
    /// The deadline of [`Deadline::within`] on this thread, polled by the dense simplex.
    static LP_DEADLINE: RefCell<Option<Deadline>> = const { RefCell::new(None) };
}

/// Restores the previous deadline of [`Deadline::within`] when dropped (also on unwind).
struct Restore(Option<Deadline>);

impl Drop for Restore {
    fn drop(&mut self) {
        let prev = self.0.take();
        LP_DEADLINE.with(|c| *c.borrow_mut() = prev);
    }
}

/// Whether the deadline of [`Deadline::within`] on this thread has passed (`false`,
/// at the cost of a thread-local read, outside [`Deadline::within`]).
pub(crate) fn lp_deadline_passed() -> bool {
    LP_DEADLINE.with(|c| c.borrow().as_ref().is_some_and(Deadline::passed))
}

/// A stop request polled by the long computations: `true` stops them. It is called from
/// worker threads, between rounds of work (so it should be cheap, or limit its own rate).
pub type StopCheck = Arc<dyn Fn() -> bool + Send + Sync>;

/// When a long computation must stop (`Deadline::NONE`: never): at an instant, or when
/// its [`StopCheck`] says so, whichever comes first.
///
/// ```
/// use stmpc_geometry::Deadline;
/// use std::sync::atomic::{AtomicBool, Ordering};
/// use std::sync::Arc;
/// use std::time::{Duration, Instant};
/// assert!(!Deadline::NONE.passed());
/// assert!(Deadline::at(Instant::now()).passed());
/// let later = Deadline::at(Instant::now() + Duration::from_secs(60));
/// assert!(!later.passed());
/// // a cancel flag stops it before its time
/// let flag = Arc::new(AtomicBool::new(false));
/// let f = Arc::clone(&flag);
/// let d = later.with_stop(Some(Arc::new(move || f.load(Ordering::Relaxed))));
/// assert!(!d.passed());
/// flag.store(true, Ordering::Relaxed);
/// assert!(d.passed() && d.stop_requested() && !d.time_passed());
/// ```
#[derive(Clone, Default)]
pub struct Deadline {
    at: Option<Instant>,
    stop: Option<StopCheck>,
}

impl Deadline {
    /// No deadline.
    pub const NONE: Deadline = Deadline {
        at: None,
        stop: None,
    };

    /// Stop at `t`.
    pub fn at(t: Instant) -> Self {
        Deadline {
            at: Some(t),
            stop: None,
        }
    }

    /// The same deadline, also stopping when `stop` returns `true`.
    pub fn with_stop(mut self, stop: Option<StopCheck>) -> Self {
        self.stop = stop;
        self
    }

    /// The instant, if there is one.
    pub fn instant(&self) -> Option<Instant> {
        self.at
    }

    /// The stop request, if there is one.
    pub fn stop_check(&self) -> Option<&StopCheck> {
        self.stop.as_ref()
    }

    /// Whether the instant has passed (the stop request not consulted).
    pub fn time_passed(&self) -> bool {
        self.at.is_some_and(|t| Instant::now() >= t)
    }

    /// Whether the stop request says stop (the instant not consulted).
    pub fn stop_requested(&self) -> bool {
        self.stop.as_ref().is_some_and(|f| f())
    }

    /// Whether the computation must stop: the instant has passed or a stop was
    /// requested.
    pub fn passed(&self) -> bool {
        self.time_passed() || self.stop_requested()
    }

    /// Runs `f` with this deadline polled inside the LPs it solves on this thread as well
    /// (the dense simplex checks it before every pivot and stops with
    /// [`GeometryError::Interrupted`]): for the single long LPs of a computation over
    /// very many rows (a Chebyshev centre over 3·10⁵ rows in 4-D takes half a second, a
    /// pivot about 10 ms).
    pub fn within<R>(&self, f: impl FnOnce() -> R) -> R {
        if self.at.is_none() && self.stop.is_none() {
            return f();
        }
        let prev = LP_DEADLINE.with(|c| c.replace(Some(self.clone())));
        let _restore = Restore(prev);
        f()
    }

    /// [`GeometryError::Interrupted`] naming `what` once the deadline has passed.
    ///
    /// # Errors
    /// [`GeometryError::Interrupted`].
    pub fn check(&self, what: &'static str) -> Result<()> {
        if self.passed() {
            return Err(GeometryError::Interrupted { what });
        }
        Ok(())
    }
}

impl std::fmt::Debug for Deadline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Deadline")
            .field("at", &self.at)
            .field("stop", &self.stop.is_some())
            .finish()
    }
}

impl From<Option<Instant>> for Deadline {
    fn from(t: Option<Instant>) -> Self {
        Deadline { at: t, stop: None }
    }
}
