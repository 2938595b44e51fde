//! The step: neighbour list, force stages, integrator, breaking, fluid, records.

pub mod calibration;
pub mod checkpoint;
pub mod contact_history;
pub mod forces;
pub mod integrate;
pub mod loading;
pub mod neighbors;
pub mod run_state;
pub mod simulation;
pub mod stop_rules;
pub mod timers;

pub use loading::RestMeasures;
pub use simulation::{BreakEvent, Phase, RunState, Simulation, StopReason};
