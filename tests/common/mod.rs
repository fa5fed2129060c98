//! Helpers shared by the integration tests.
#![allow(dead_code)]

use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// A configuration with the random pass off, so bone offsets are exactly the pattern's.
pub fn pattern_only() -> SimulationConfiguration {
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    cfg
}

/// A simulation with one grid (id 0); returns it and the grid entity.
pub fn sim_with_grid(
    cfg: SimulationConfiguration,
    seed: u64,
) -> (Simulation, bevy_ecs::entity::Entity) {
    let mut sim = Simulation::new(cfg, seed);
    let g = sim.spawn_grid(GridId(0));
    (sim, g)
}

/// Queues `action` on the block at `cell` of grid 0 and runs one tick.
pub fn act(sim: &mut Simulation, cell: IVec3, action: BlockAction) {
    sim.push_event(BlockEvent { grid: GridId(0), cell, action });
    sim.step();
}

/// Every non-zero bone of a grid, sorted by (z, y, x) of the bone index.
pub fn moved(sim: &Simulation, grid: bevy_ecs::entity::Entity) -> Vec<(IVec3, Vec3)> {
    let mut v: Vec<_> = sim.bones(grid).iter_nonzero().collect();
    v.sort_by_key(|(b, _)| (b.z, b.y, b.x));
    v
}

/// Fills the box `[lo, lo + n·count)` with blocks of `size`.
pub fn fill(
    sim: &mut Simulation,
    grid: bevy_ecs::entity::Entity,
    lo: IVec3,
    count: IVec3,
    size: BlockSize,
) {
    let n = size.cells();
    for z in 0..count.z {
        for y in 0..count.y {
            for x in 0..count.x {
                sim.place(grid, "light_armor", size, lo + IVec3::new(x, y, z) * n).unwrap();
            }
        }
    }
}
