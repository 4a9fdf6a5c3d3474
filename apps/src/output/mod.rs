//! What the studies write: figures, text reports, crash-safe family files, and names
//! made safe for the terminal, and the waiting figure comparing traffic-manager rules.

pub mod checkpoint;
pub mod family_figure;
pub mod family_npz;
pub mod fleet_files;
pub mod grid_files;
pub mod ieee39_files;
pub mod names;
pub mod plot;
pub mod raster;
pub mod report;
pub mod waiting_figure;
