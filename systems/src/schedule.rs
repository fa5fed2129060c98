//! The fixed-step tick: one single-threaded schedule, systems in the order of spec §8.

use crate::block_events::{EventStats, block_event_system};
use crate::constraints::{AppliedBoneLimits, ConstraintStats, bone_constraint_system};
use crate::destruction::destruction_system;
use crate::explosion::{ExplosionStats, explosion_system};
use crate::impact::{ImpactStats, impact_system};
use crate::projectile::{ProjectileHits, ProjectileStats, projectile_system};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{
    LogLevel, ScheduleBuildSettings, ScheduleConfigs, ScheduleLabel, SingleThreadedExecutor,
};
use bevy_ecs::system::ScheduleSystem;
use dentlab_components::prelude::*;
use glam::IVec3;

/// The label of the tick schedule.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SimulationTickSchedule;

/// The phases of a tick, run in this order (spec §8).
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TickSystems {
    /// Scripted and user events.
    Events,
    /// Projectiles move and hit.
    Projectiles,
    /// Explosions.
    Explosions,
    /// Light impacts.
    Impacts,
    /// Destruction patterns of every block destroyed this tick.
    Destruction,
    /// `MaxBoneOffset` clamp is per event; here the no-inversion pass.
    Constraints,
    /// Tick counter.
    Advance,
}

impl TickSystems {
    /// All phases in run order.
    pub const ORDER: [TickSystems; 7] = [
        Self::Events,
        Self::Projectiles,
        Self::Explosions,
        Self::Impacts,
        Self::Destruction,
        Self::Constraints,
        Self::Advance,
    ];
}

fn advance_tick_system(mut tick: ResMut<SimulationTick>) {
    tick.0 += 1;
}

/// Which system goes in which phase; the order of this list does not matter.
fn phase_systems() -> Vec<(TickSystems, ScheduleConfigs<ScheduleSystem>)> {
    vec![
        (TickSystems::Events, block_event_system.into_configs()),
        (TickSystems::Projectiles, projectile_system.into_configs()),
        (TickSystems::Explosions, explosion_system.into_configs()),
        (TickSystems::Impacts, impact_system.into_configs()),
        (TickSystems::Destruction, destruction_system.into_configs()),
        (TickSystems::Constraints, bone_constraint_system.into_configs()),
        (TickSystems::Advance, advance_tick_system.into_configs()),
    ]
}

/// Builds the tick schedule, adding systems in the order given by `insertion` (a permutation
/// of the phase systems; `None` is the natural order). The result never depends on it: the
/// phases are chained, and the schedule refuses to build if two systems with conflicting
/// access are left unordered.
pub fn build_schedule_with_insertion(insertion: Option<&[usize]>) -> Schedule {
    let mut schedule = Schedule::new(SimulationTickSchedule);
    schedule.set_executor(SingleThreadedExecutor::new());
    schedule.set_build_settings(ScheduleBuildSettings {
        ambiguity_detection: LogLevel::Error,
        ..Default::default()
    });
    schedule.configure_sets(
        (
            TickSystems::Events,
            TickSystems::Projectiles,
            TickSystems::Explosions,
            TickSystems::Impacts,
            TickSystems::Destruction,
            TickSystems::Constraints,
            TickSystems::Advance,
        )
            .chain(),
    );
    let mut systems: Vec<Option<_>> = phase_systems().into_iter().map(Some).collect();
    let order: Vec<usize> = match insertion {
        Some(o) => o.to_vec(),
        None => (0..systems.len()).collect(),
    };
    for i in order {
        if let Some((set, sys)) = systems[i].take() {
            schedule.add_systems(sys.in_set(set));
        }
    }
    schedule
}

/// Number of systems [`build_schedule_with_insertion`] can permute.
pub fn phase_system_count() -> usize {
    phase_systems().len()
}

/// The tick schedule.
pub fn build_schedule() -> Schedule {
    build_schedule_with_insertion(None)
}

/// Adds the resources the systems read besides those of [`new_world`].
pub fn init_system_resources(world: &mut World) {
    world.init_resource::<EventStats>();
    world.init_resource::<ConstraintStats>();
    // The limits the bones start under: a configuration swapped in later that tightens them
    // makes the constraint pass re-establish spec §2 over every stored bone.
    let limits = world.get_resource::<SimulationConfiguration>().map(AppliedBoneLimits::of);
    world.insert_resource(limits.unwrap_or_default());
    world.init_resource::<ExplosionStats>();
    world.init_resource::<ProjectileStats>();
    world.init_resource::<ProjectileHits>();
    world.init_resource::<ImpactStats>();
}

/// Errors building a simulation's grid.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// No block definition has this name and size.
    #[error("no block type {0:?} at {1}")]
    UnknownBlock(String, BlockSize),
    /// The block could not be placed.
    #[error(transparent)]
    Place(#[from] PlaceError),
}

/// A world, its schedule, and the tick loop.
pub struct Simulation {
    /// The ECS world: grids, blocks, resources.
    pub world: World,
    /// The tick schedule.
    pub schedule: Schedule,
}

impl Simulation {
    /// A simulation over a new world with `config` and `seed`.
    pub fn new(config: SimulationConfiguration, seed: u64) -> Self {
        let mut world = new_world(config, seed);
        init_system_resources(&mut world);
        Self { world, schedule: build_schedule() }
    }

    /// Adds an empty grid.
    pub fn spawn_grid(&mut self, id: GridId) -> Entity {
        spawn_grid(&mut self.world, id)
    }

    /// Places a block of type `name` at `size` with minimum cell `min`.
    pub fn place(
        &mut self,
        grid: Entity,
        name: &str,
        size: BlockSize,
        min: IVec3,
    ) -> Result<Entity, SimulationError> {
        let kind = self
            .world
            .resource::<SimulationConfiguration>()
            .block_kind(name, size)
            .ok_or_else(|| SimulationError::UnknownBlock(name.to_string(), size))?;
        Ok(spawn_block(&mut self.world, grid, min, kind)?)
    }

    /// Places many blocks of already resolved kinds at once ([`spawn_blocks`]: the same world
    /// as placing them one by one, in order); all or nothing, with the index of the first
    /// block refused.
    ///
    /// # Errors
    /// The first block that would not fit, with its index in `blocks`.
    pub fn place_many(
        &mut self,
        grid: Entity,
        blocks: &[(IVec3, BlockKindId)],
    ) -> Result<Vec<Entity>, (usize, SimulationError)> {
        spawn_blocks(&mut self.world, grid, blocks).map_err(|(i, e)| (i, e.into()))
    }

    /// The bones of a grid.
    pub fn bones(&self, grid: Entity) -> &BoneStorage {
        self.world.get::<BoneStorage>(grid).expect("grid entity")
    }

    /// The occupancy of a grid.
    pub fn grid(&self, grid: Entity) -> &BlockGrid {
        self.world.get::<BlockGrid>(grid).expect("grid entity")
    }

    /// Queues an event for the next tick.
    pub fn push_event(&mut self, event: impl Into<SimEvent>) {
        self.world.resource_mut::<PendingEvents>().0.push(event.into());
    }

    /// Runs one tick.
    pub fn step(&mut self) {
        self.schedule.run(&mut self.world);
        // The world logs every despawned body's removed components until its trackers are
        // cleared (an app does it every frame); without this a long run's memory grows by
        // some 16 bytes per body that ever stopped. Nothing reads those logs.
        self.world.clear_trackers();
    }

    /// Ticks run so far.
    pub fn tick(&self) -> u64 {
        self.world.resource::<SimulationTick>().0
    }

    /// The canonical state hash ([`StateHashVersion::LATEST`]).
    pub fn state_hash(&mut self) -> u64 {
        state_hash(&mut self.world)
    }

    /// The canonical state hash under `version` (to check a file recorded under it).
    pub fn state_hash_v(&mut self, version: StateHashVersion) -> u64 {
        state_hash_v(&mut self.world, version)
    }
}
