//! The studies: each turns a validated scenario into numbers, CSV and figures.
//!
//! * [`design`]: scenario → controller, through [`stmpc_engine::design::Design`].
//! * [`grid`]: the single-generator study (section 3.3).
//! * [`ieee39`]: the 10-generator New England study.
//! * [`traffic`]: the fleet study (section 4.4): vehicles under local ST-MPC and the
//!   traffic manager; [`waiting`]: how long its vehicles waited, per rule.
//! * [`family`]: `stmpc family` and `stmpc certify`.
//! * [`scale`]: the scaling studies of `stmpc scale`.

pub mod design;
pub mod family;
pub mod grid;
pub mod ieee39;
pub mod scale;
pub mod traffic;
pub mod waiting;
