//! The product path: when the system splits into independent coordinate blocks
//! ([`crate::blocks`]), one stepper per block (planar, Minkowski or lifted), the sets recombined in the original
//! coordinate order.

use super::driver::single_stepper;
use super::{FamilySettings, PreMethod, PreStep, StepHooks};
use crate::blocks::{split_blocks, Blocks};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use stmpc_geometry::HPolytope;

/// The product path: one stepper per block, sets recombined in the original order.
pub(super) struct ProductStep {
    blocks: Blocks,
    steppers: Vec<Box<dyn PreStep>>,
    current: Vec<HPolytope>,
}

impl ProductStep {
    pub(super) fn new(sys: &LtiSystem, t0: &HPolytope, settings: &FamilySettings) -> Result<Self> {
        let blocks = split_blocks(sys, Some(t0)).ok_or(EngineError::InvalidCount {
            what: "product path: system does not split; n",
            value: sys.n(),
            reason: "not applicable",
        })?;
        let mut steppers: Vec<Box<dyn PreStep>> = Vec::new();
        let mut current = Vec::new();
        for k in 0..blocks.len() {
            let sub = blocks.subsystem(sys, k)?;
            current.push(blocks.restrict(t0, k)?);
            steppers.push(single_stepper(
                &sub,
                PreMethod::Auto,
                &settings.numerics.tol,
                settings.planar_reference,
            )?);
        }
        Ok(ProductStep {
            blocks,
            steppers,
            current,
        })
    }
}

impl PreStep for ProductStep {
    fn step(&mut self, _prev: &HPolytope, l: usize) -> Result<(HPolytope, HPolytope)> {
        let mut tildes = Vec::with_capacity(self.steppers.len());
        let mut nexts = Vec::with_capacity(self.steppers.len());
        for (st, cur) in self.steppers.iter_mut().zip(&self.current) {
            let (t, n) = st.step(cur, l)?;
            tildes.push(t);
            nexts.push(n);
        }
        let targets = self.blocks.combine(&tildes)?;
        let next = self.blocks.combine(&nexts)?;
        self.current = nexts;
        Ok((targets, next))
    }

    fn set_hooks(&mut self, hooks: StepHooks) {
        self.steppers
            .iter_mut()
            .for_each(|s| s.set_hooks(hooks.clone()));
    }

    fn out_of_time(&self) -> bool {
        self.steppers.iter().any(|s| s.out_of_time())
    }
}
