//! The studies, scenario files and output of the `stmpc` command line, as a library.
//!
//! * [`scenario`]: the scenario files users write, validated with errors that name the
//!   field, and the resource limits they are checked against.
//! * [`studies`]: the seed's studies (grid, 10-generator network, fleet), `stmpc
//!   family`/`certify` and the scaling studies.
//! * [`output`]: figures, text reports, crash-safe family files.
//! * [`commands`]: one function per subcommand of the binary, which only parses the
//!   command line and dispatches.
//! * [`serve`]: `stmpc serve` and the clients of its server (`stmpc family --server`,
//!   `stmpc fleet --server`).

pub mod commands;
pub mod output;
pub mod scenario;
pub mod serve;
pub mod studies;
