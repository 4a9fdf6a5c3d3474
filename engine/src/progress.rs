//! What a design reports while it runs: one progress channel, [`Progress`], for the
//! terminal set, each set of the family and the parts of each step.
//!
//! Every method is called on the thread that started the computation
//! ([`crate::design::Design::build_with`], [`crate::design::Prepared::build_with`],
//! [`crate::family::controllable_family`]), so an implementation needs no locking: a
//! progress bar, a checkpoint writer or a counter in a closure. The reports of the parts
//! of a step ([`Progress::stage`]) come from the workers that compute the step; they are
//! carried over to the calling thread while the step runs when [`Progress::wants_stages`]
//! says so (the calling thread then waits for them instead of working on the step).
//!
//! ```
//! use stmpc_engine::design::Design;
//! use stmpc_engine::family::{FamilyProgress, FamilySettings};
//! use stmpc_engine::progress::{Progress, StageProgress};
//! use stmpc_engine::terminal::TerminalSet;
//! use stmpc_engine::thesis::grid_generator;
//!
//! #[derive(Default)]
//! struct Log {
//!     terminal_rows: usize,
//!     sets: Vec<usize>,
//!     stages: usize,
//! }
//! impl Progress for Log {
//!     fn terminal(&mut self, t0: &TerminalSet) -> bool {
//!         self.terminal_rows = t0.set.n_rows();
//!         true
//!     }
//!     fn set(&mut self, p: &FamilyProgress<'_>) -> bool {
//!         self.sets.push(p.index);
//!         true
//!     }
//!     fn stage(&mut self, _p: &StageProgress) {
//!         self.stages += 1;
//!     }
//!     fn wants_stages(&self) -> bool {
//!         true
//!     }
//! }
//! let mut log = Log::default();
//! let d = Design::new(grid_generator(0.1)?).family(FamilySettings::fixed(3)).build_with(&mut log)?;
//! assert!(log.terminal_rows > 0 && log.stages > 0);
//! assert_eq!(log.sets, [1, 2, 3]);
//! // a closure over the sets is a progress too; returning false stops the family
//! let d = Design::new(grid_generator(0.1)?)
//!     .family(FamilySettings::fixed(10))
//!     .build_with(&mut |p: &FamilyProgress<'_>| p.index < 2)?;
//! assert_eq!(d.summary.last_index, 2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::family::FamilyProgress;
use crate::terminal::TerminalSet;
use std::sync::mpsc;
use std::sync::Arc;

/// What a long stage of the recursion is doing, for progress displays
/// ([`Progress::stage`]): reported between the parts of a step (the Pontryagin
/// difference, the segment sums, each cut by a row of `X`, the redundancy removal, the
/// inner approximation, the volume estimate), so that no stage is silent for long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageProgress {
    /// The index `l` of the set being computed.
    pub index: usize,
    /// The stage, in words (`"Tˡ⁻¹ ⊖ D"`, `"∩ X"`, `"inner approximation"`, …).
    pub stage: &'static str,
    /// Parts of the stage done.
    pub done: usize,
    /// Parts in all (`0` when not known in advance).
    pub total: usize,
}

/// The reports of a design (module docs); every method has a default that ignores the
/// report and goes on.
pub trait Progress {
    /// `T⁰` exists and passed the requirements (e.g. to checkpoint it); `false` stops the
    /// design ([`crate::EngineError::DesignStopped`]).
    fn terminal(&mut self, _t0: &TerminalSet) -> bool {
        true
    }

    /// `Tˡ` was computed; `false` stops the family after it (the family keeps its sets).
    fn set(&mut self, _p: &FamilyProgress<'_>) -> bool {
        true
    }

    /// A part of the step computing `T^index` is done (only when
    /// [`Progress::wants_stages`]).
    fn stage(&mut self, _p: &StageProgress) {}

    /// Whether [`Progress::stage`] is to be called (default `false`: the steps then run
    /// on the calling thread, without carrying reports over).
    fn wants_stages(&self) -> bool {
        false
    }
}

/// No progress reporting.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

/// A closure over the sets (`|p: &FamilyProgress| -> bool`) is a progress: it receives
/// [`Progress::set`].
impl<F: FnMut(&FamilyProgress<'_>) -> bool> Progress for F {
    fn set(&mut self, p: &FamilyProgress<'_>) -> bool {
        self(p)
    }
}

/// The internal form of [`Progress::stage`] handed to the workers of a step: a report
/// sent to the calling thread.
pub(crate) type StageHook = Arc<dyn Fn(&StageProgress) + Send + Sync>;

/// Carries the stage reports of the workers over to the calling thread
/// ([`Progress::wants_stages`]).
pub(crate) struct StageFeed {
    tx: mpsc::Sender<Option<StageProgress>>,
    rx: mpsc::Receiver<Option<StageProgress>>,
}

impl StageFeed {
    /// A feed, if `progress` wants the stages.
    pub(crate) fn new(progress: &dyn Progress) -> Option<Self> {
        progress.wants_stages().then(|| {
            let (tx, rx) = mpsc::channel();
            StageFeed { tx, rx }
        })
    }

    /// The hook the workers report to.
    pub(crate) fn hook(&self) -> StageHook {
        let tx = self.tx.clone();
        Arc::new(move |p: &StageProgress| {
            // the receiver lives as long as the computation: a failed send has no one to tell
            let _ = tx.send(Some(*p));
        })
    }

    /// Runs `op` on a scoped thread while this thread passes its stage reports to
    /// `progress`, until `op` has returned (or panicked: the panic is resumed here).
    pub(crate) fn run<R: Send>(
        &self,
        progress: &mut dyn Progress,
        op: impl FnOnce() -> R + Send,
    ) -> R {
        /// Ends the feed's loop when the step's thread finishes, also on unwind.
        struct Done(mpsc::Sender<Option<StageProgress>>);
        impl Drop for Done {
            fn drop(&mut self) {
                let _ = self.0.send(None);
            }
        }
        std::thread::scope(|s| {
            let done = Done(self.tx.clone());
            let worker = s.spawn(move || {
                let _done = done;
                op()
            });
            while let Ok(Some(p)) = self.rx.recv() {
                progress.stage(&p);
            }
            match worker.join() {
                Ok(r) => r,
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    }
}
