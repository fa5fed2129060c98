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

/// Spawns many blocks in `grid`: [`spawn_block`] for each `(min, kind)` in order (the same
/// entities, in the same order, the same occupancy and bone storage), with the entities
/// spawned in one batch and the occupancy filled chunk by chunk ([`BlockGrid::insert_many`]).
///
/// All or nothing: when a block would be refused one by one, returns its index in `blocks`
/// and the error [`spawn_block`] would give for it, having spawned nothing and left the
/// grid's occupancy as it was. (Should the bone storage refuse a block the occupancy took,
/// which its coarser chunks make all but impossible, the blocks are taken out again: the
/// occupancy's generation moves on, and the storage keeps the chunks of the blocks before.)
///
/// # Errors
/// The first block, in the order of `blocks`, that [`spawn_block`] would refuse (an overlap,
/// or a grid that cannot grow that far).
pub fn spawn_blocks(
    world: &mut World,
    grid: Entity,
    blocks: &[(IVec3, BlockKindId)],
) -> Result<Vec<Entity>, (usize, PlaceError)> {
    let config = world.resource::<SimulationConfiguration>();
    let multipliers = config.kind_multipliers();
    let placed: Vec<(Block, Integrity)> = blocks
        .iter()
        .map(|&(min, kind)| {
            let def = config.block(kind);
            (Block { min, size: def.size, kind }, Integrity(def.integrity))
        })
        .collect();
    let entities: Vec<Entity> =
        world.spawn_batch(placed.iter().map(|&(b, i)| (b, i, GridMember(grid)))).collect();
    let pairs: Vec<(Entity, Block)> =
        entities.iter().zip(&placed).map(|(&e, &(b, _))| (e, b)).collect();
    let mut g = world.entity_mut(grid);
    let mut occupancy = g.get_mut::<BlockGrid>().expect("grid");
    occupancy.set_kind_multipliers(&multipliers);
    let mut refused = occupancy.insert_many(&pairs).err();
    if refused.is_none() {
        let mut bones = g.get_mut::<BoneStorage>().expect("grid has bones");
        let stored = (pairs.iter().enumerate())
            .find_map(|(i, (_, b))| bones.ensure_block(b).err().map(|x| (i, PlaceError::from(x))));
        if stored.is_some() {
            let mut occupancy = g.get_mut::<BlockGrid>().expect("grid");
            for (_, b) in &pairs {
                occupancy.remove(b.min);
            }
            refused = stored;
        }
    }
    match refused {
        None => Ok(entities),
        Some(e) => {
            for &x in &entities {
                world.despawn(x);
            }
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::BlockSize;

    /// The blocks of a world (entity, block, integrity, grid) in entity order, and its grid's
    /// bone chunks.
    fn contents(world: &mut World, grid: Entity) -> (Vec<String>, Vec<IVec3>, u64) {
        let mut q = world.query::<(Entity, &Block, &Integrity, &GridMember)>();
        let mut blocks: Vec<_> = q.iter(world).map(|(e, b, i, m)| (e, *b, i.0, m.0)).collect();
        blocks.sort_by_key(|b| b.0);
        let blocks = blocks.into_iter().map(|b| format!("{b:?}")).collect();
        let chunks = world.get::<BoneStorage>(grid).unwrap().chunk_coords().to_vec();
        (blocks, chunks, world.get::<BlockGrid>(grid).unwrap().generation())
    }

    #[test]
    fn spawn_blocks_builds_the_world_spawn_block_builds_one_by_one() {
        let config = SimulationConfiguration::standard();
        let light = config.block_kind("light_armor", BlockSize::One).unwrap();
        let heavy = config.block_kind("heavy_armor", BlockSize::TwoAndHalf).unwrap();
        let list =
            [(IVec3::new(40, 0, 0), light), (IVec3::ZERO, heavy), (IVec3::new(-4, 0, 0), light)];
        let mut one = new_world(config.clone(), 1);
        let g1 = spawn_grid(&mut one, GridId(1));
        for &(min, kind) in &list {
            spawn_block(&mut one, g1, min, kind).unwrap();
        }
        let mut bulk = new_world(config, 1);
        let g2 = spawn_grid(&mut bulk, GridId(1));
        let entities = spawn_blocks(&mut bulk, g2, &list).unwrap();
        assert_eq!(entities.len(), 3);
        let (blocks, chunks, generation) = contents(&mut bulk, g2);
        assert_eq!((blocks.clone(), chunks.clone(), generation), contents(&mut one, g1));
        assert_eq!(generation, 3);
        // The heavy 2.5 m block: integrity 4000 (its type's, at 2.5 m).
        let e = entities[1];
        assert_eq!(bulk.get::<Integrity>(e).unwrap().0, 4000.0);
        assert_eq!(bulk.get::<BlockGrid>(g2).unwrap().block_at(IVec3::splat(9)).unwrap().0, e);
        // Bone chunks: blocks at cells -4..=13 and 40..=43 on x are bones -1..=4 and 10..=11:
        // chunks x = -1 and 0 for the first two, 1 for the third, in the order they were met.
        assert_eq!(chunks, vec![IVec3::new(1, 0, 0), IVec3::ZERO, IVec3::new(-1, 0, 0)]);
    }

    #[test]
    fn spawn_blocks_refuses_an_overlap_and_spawns_nothing() {
        let config = SimulationConfiguration::standard();
        let light = config.block_kind("light_armor", BlockSize::One).unwrap();
        let mut w = new_world(config, 1);
        let g = spawn_grid(&mut w, GridId(1));
        let list = [(IVec3::ZERO, light), (IVec3::new(40, 0, 0), light), (IVec3::ONE, light)];
        let (i, err) = spawn_blocks(&mut w, g, &list).unwrap_err();
        assert_eq!(i, 2);
        assert!(matches!(err, PlaceError::Overlap { other_min, .. } if other_min == IVec3::ZERO));
        assert_eq!(contents(&mut w, g), (vec![], vec![], 0));
        assert!(w.get::<BlockGrid>(g).unwrap().is_empty());
    }
}
