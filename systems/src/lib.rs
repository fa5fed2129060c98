#![doc = include_str!("../README.md")]

pub mod block_events;
pub mod calibration;
pub mod constraints;
pub mod damage;
pub mod destruction;
pub mod explosion;
pub mod impact;
pub mod projectile;
pub mod radial;
pub mod repair;
pub mod rng;
pub mod schedule;
pub mod traverse;

pub use schedule::{
    Simulation, SimulationError, SimulationTickSchedule, TickSystems, build_schedule,
};

/// Everything an app usually needs.
pub mod prelude {
    pub use crate::block_events::EventStats;
    pub use crate::constraints::ConstraintStats;
    pub use crate::explosion::ExplosionStats;
    pub use crate::impact::ImpactStats;
    pub use crate::projectile::{ProjectileHit, ProjectileHits, ProjectileStats};
    pub use crate::schedule::{
        Simulation, SimulationError, SimulationTickSchedule, TickSystems, build_schedule,
    };
    pub use dentlab_components::prelude::*;
}
