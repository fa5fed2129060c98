#![doc = include_str!("../README.md")]

pub mod block_events;
pub mod calibration;
pub mod constraints;
pub mod destruction;
pub mod radial;
pub mod rng;
pub mod schedule;

pub use schedule::{
    Simulation, SimulationError, SimulationTickSchedule, TickSystems, build_schedule,
};

/// Everything an app usually needs.
pub mod prelude {
    pub use crate::block_events::EventStats;
    pub use crate::constraints::ConstraintStats;
    pub use crate::schedule::{
        Simulation, SimulationError, SimulationTickSchedule, TickSystems, build_schedule,
    };
    pub use dentlab_components::prelude::*;
}
