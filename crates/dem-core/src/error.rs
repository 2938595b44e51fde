//! The one error type of the core. Every fallible public function returns it; the Python
//! layer turns each variant into an exception whose message is `Display` of the error.

use std::fmt;

/// What went wrong, with enough context to name the cause in one line.
#[derive(Clone, Debug, PartialEq)]
pub enum DemError {
    /// A parameter is out of its allowed range: `field` is the config name, `message` says why.
    InvalidParameter { field: String, message: String },
    /// Geometry that the model cannot use (non-convex or degenerate polygons, ...).
    Geometry(String),
    /// The simulation left the physical range (non-finite values, runaway motion).
    Diverged { step: u64, body: usize, message: String },
    /// A linear solve failed or its residual check did not pass.
    Solver(String),
    /// The fluid region's boundary walk did not close (a broken side topology): the fracture
    /// area and volume are not defined, so the run stops rather than carry them on.
    FluidRegion(String),
    /// Bad checkpoint data.
    Checkpoint(String),
}

impl DemError {
    pub fn param(field: &str, message: impl Into<String>) -> Self {
        DemError::InvalidParameter { field: field.to_string(), message: message.into() }
    }
}

impl fmt::Display for DemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DemError::InvalidParameter { field, message } => write!(f, "{field}: {message}"),
            DemError::Geometry(m) => write!(f, "geometry: {m}"),
            DemError::Diverged { step, body, message } => {
                write!(f, "simulation diverged at step {step} (polygon {body}): {message}")
            }
            DemError::Solver(m) => write!(f, "leak-off solver: {m}"),
            DemError::FluidRegion(m) => write!(f, "fluid region: {m}"),
            DemError::Checkpoint(m) => write!(f, "checkpoint: {m}"),
        }
    }
}

impl std::error::Error for DemError {}

/// Result with [`DemError`].
pub type Result<T> = std::result::Result<T, DemError>;
