#![doc = include_str!("../README.md")]

pub mod block_events;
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

/// Whether this build of the simulation may use AVX2 instructions (`-C target-cpu=x86-64-v3`
/// turns it on). Its results must not depend on it: the golden replays are checked under both.
pub const BUILT_WITH_AVX2: bool = cfg!(target_feature = "avx2");
/// Whether this build may use fused multiply-add instructions. Rust never fuses `a * b + c` on
/// its own, and the crates' `clippy.toml` bans the helpers that fuse when it is on.
pub const BUILT_WITH_FMA: bool = cfg!(target_feature = "fma");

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
