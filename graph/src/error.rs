//! The crate's one error type.

use stmpc_engine::EngineError;
use stmpc_geometry::GeometryError;
use thiserror::Error;

/// Everything that can go wrong in `stmpc-graph`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GraphError {
    /// A geometric operation failed.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// An engine operation failed.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// Two vehicles share an id.
    #[error("vehicles[{second}]: id {id} is already used by vehicles[{first}]")]
    DuplicateVehicleId {
        /// The id.
        id: usize,
        /// Index of the first vehicle with it.
        first: usize,
        /// Index of the second.
        second: usize,
    },
    /// A vehicle refers to a class that does not exist.
    #[error("vehicles[{vehicle}]: class {class} does not exist ({classes} classes)")]
    UnknownClass {
        /// Vehicle index.
        vehicle: usize,
        /// Class index given.
        class: usize,
        /// Number of classes.
        classes: usize,
    },
    /// A class's position selector is invalid.
    #[error("classes[{class}]: position coordinates {coords:?} invalid for state dimension {n}")]
    BadSelector {
        /// Class index.
        class: usize,
        /// The selector.
        coords: [usize; 2],
        /// State dimension.
        n: usize,
    },
    /// A vehicle's initial state is outside its domain of attraction.
    #[error("vehicles[{vehicle}]: initial state is outside the domain of attraction at its first waypoint")]
    InitialOutsideDomain {
        /// Vehicle index.
        vehicle: usize,
    },
    /// Two vehicles' initial regions conflict (eq. (65) fails).
    #[error("vehicles[{a}] and vehicles[{b}]: initial regions are closer than d_min = {d_min}")]
    OverlappingInitialRegions {
        /// First vehicle index.
        a: usize,
        /// Second vehicle index.
        b: usize,
        /// The safety distance.
        d_min: f64,
    },
    /// A waypoint step is larger than the δ the family was grown for.
    #[error("vehicles[{vehicle}].waypoints[{index}]: step {step:.3} exceeds δ = {delta:.3} of class {class}")]
    WaypointStepTooLarge {
        /// Vehicle index.
        vehicle: usize,
        /// Waypoint index.
        index: usize,
        /// The step length.
        step: f64,
        /// The class's δ.
        delta: f64,
        /// The class.
        class: usize,
    },
    /// A setting is invalid.
    #[error("{what} = {value}: {reason}")]
    InvalidSetting {
        /// The setting.
        what: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// A region is degenerate (fewer than three distinct vertices).
    #[error("region of {what} has no area")]
    FlatRegion {
        /// What the region belongs to.
        what: String,
    },
    /// Verification found a conflict between two vehicles that cannot be stopped.
    #[error("vehicles {a} and {b} conflict although neither may be stopped (the previous step was not verified)")]
    UnresolvableConflict {
        /// First vehicle id.
        a: usize,
        /// Second vehicle id.
        b: usize,
    },
}

/// Shorthand for results in this crate.
pub type Result<T, E = GraphError> = std::result::Result<T, E>;
