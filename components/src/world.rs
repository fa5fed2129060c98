//! Building a world: grids and blocks as entities, kept in step with each grid's occupancy.

use crate::block::{Block, BlockKindId, GridMember, Integrity};
use crate::bones::BoneStorage;
use crate::config::SimulationConfiguration;
use crate::events::{
    DestructionLog, DestructionQueue, ExplosionQueue, FixedStep, ImpactQueue, PendingEvents,
    ScenarioSeed, SimulationTick, SpawnCounter,
};
use crate::grid::{BlockGrid, GridId, PlaceError};
use bevy_ecs::prelude::*;
use glam::IVec3;

/// A world with the simulation's resources: configuration, seed, tick, queues.
pub fn new_world(config: SimulationConfiguration, seed: u64) -> World {
    let mut world = World::new();
    world.insert_resource(config);
    world.insert_resource(ScenarioSeed(seed));
    world.insert_resource(SimulationTick(0));
    world.insert_resource(PendingEvents::default());
    world.insert_resource(DestructionQueue::default());
    world.insert_resource(DestructionLog::default());
    world.insert_resource(ExplosionQueue::default());
    world.insert_resource(ImpactQueue::default());
    world.insert_resource(FixedStep::default());
    world.insert_resource(SpawnCounter::default());
    world
}

/// Spawns an empty grid: its occupancy and bone storage.
pub fn spawn_grid(world: &mut World, id: GridId) -> Entity {
    world.spawn((id, BlockGrid::new(), BoneStorage::new())).id()
}

/// The entity of the grid with this id.
pub fn find_grid(world: &mut World, id: GridId) -> Option<Entity> {
    world.query::<(Entity, &GridId)>().iter(world).find(|(_, g)| **g == id).map(|(e, _)| e)
}

/// Spawns a block of kind `kind` (its size and integrity from the configuration) at `min`.
/// Overlapping another block is an error and changes nothing.
pub fn spawn_block(
    world: &mut World,
    grid: Entity,
    min: IVec3,
    kind: BlockKindId,
) -> Result<Entity, PlaceError> {
    let config = world.resource::<SimulationConfiguration>();
    let def = config.block(kind).clone();
    let multipliers = config.kind_multipliers();
    let block = Block { min, size: def.size, kind };
    world.get::<BlockGrid>(grid).expect("grid entity has a BlockGrid").check_free(&block)?;
    let e = world.spawn((block, Integrity(def.integrity), GridMember(grid))).id();
    let mut g = world.entity_mut(grid);
    let placed = g.get_mut::<BoneStorage>().expect("grid has bones").ensure_block(&block);
    let placed = placed.map_err(PlaceError::from).and_then(|_| {
        let mut grid = g.get_mut::<BlockGrid>().expect("grid");
        grid.set_kind_multipliers(&multipliers);
        grid.insert(e, block)
    });
    if let Err(err) = placed {
        world.despawn(e);
        return Err(err);
    }
    Ok(e)
}
