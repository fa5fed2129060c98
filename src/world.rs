//! Grids in one world: where each grid's box lies in world metres, and an explosion given in
//! world metres turned into one explosion per grid it reaches, each in that grid's own metres.
//!
//! The simulation stays per grid ([`SimEvent`]s name one grid and carry grid metres); a grid's
//! [`GridPlacement`] (absent: the identity) takes its metres to the world's and back exactly
//! (sign changes, swaps and one addition a coordinate), so the same world event gives the same
//! grid events everywhere.

use bevy_ecs::prelude::*;
use dentlab_components::grid::{BlockGrid, GridId};
use dentlab_components::placement::GridPlacement;
use dentlab_systems::prelude::*;
use glam::Vec3;

/// Metres a cell spans.
const CELL_M: f32 = 0.25;

/// Every grid of `world` in [`GridId`] order, with its entity and placement (the identity for a
/// grid without one): at most [`dentlab_components::limits::MAX_GRIDS`] of them.
pub fn placed_grids(world: &mut World) -> Vec<(GridId, Entity, GridPlacement)> {
    let mut q = world.query::<(Entity, &GridId, Option<&GridPlacement>)>();
    let mut out: Vec<(GridId, Entity, GridPlacement)> =
        q.iter(world).map(|(e, id, p)| (*id, e, p.copied().unwrap_or_default())).collect();
    out.sort_by_key(|g| g.0);
    out
}

/// The placement of grid `id` (the identity for a grid without one or no such grid).
pub fn placement_of(world: &mut World, id: GridId) -> GridPlacement {
    let mut q = world.query::<(&GridId, Option<&GridPlacement>)>();
    q.iter(world).find(|(g, _)| **g == id).and_then(|(_, p)| p.copied()).unwrap_or_default()
}

/// A box in a grid's metres (`lo..hi`), in world metres: the box the placement turns it into
/// (an axis rotation takes a box to a box).
pub fn placed_box(p: &GridPlacement, lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
    let (a, b) = (p.to_world(lo), p.to_world(hi));
    (a.min(b), a.max(b))
}

/// A grid's block box in its own metres: the box of every cell its blocks have covered
/// ([`BlockGrid::cell_bounds`]: removals do not shrink it), `None` before its first block.
pub fn grid_box_m(grid: &BlockGrid) -> Option<(Vec3, Vec3)> {
    let (lo, hi) = grid.cell_bounds()?;
    Some((lo.as_vec3() * CELL_M, (hi + 1).as_vec3() * CELL_M))
}

/// Distance from `p` to the box `lo..hi` (0 inside it).
fn box_distance(p: Vec3, lo: Vec3, hi: Vec3) -> f32 {
    (p.clamp(lo, hi) - p).length()
}

/// An explosion at `centre_world_m` (world metres) with `blast`'s radius, damage, intensity and
/// falloff (its `grid` and `centre_m` are not used): one [`SimEvent::Explosion`] per grid
/// whose placed block box ([`grid_box_m`], in world metres) comes within the radius, in
/// [`GridId`] order, each centred at the point in that grid's metres. Work: one box test per
/// grid (at most [`dentlab_components::limits::MAX_GRIDS`]).
pub fn world_explosion(
    world: &mut World,
    centre_world_m: Vec3,
    blast: &Explosion,
) -> Vec<SimEvent> {
    let grids = placed_grids(world);
    let mut out = Vec::new();
    for (id, e, p) in grids {
        let Some((lo, hi)) = world.get::<BlockGrid>(e).and_then(grid_box_m) else {
            continue;
        };
        let (lo, hi) = placed_box(&p, lo, hi);
        if box_distance(centre_world_m, lo, hi) > blast.radius_m {
            continue;
        }
        out.push(SimEvent::Explosion(Explosion {
            grid: id,
            centre_m: p.to_grid(centre_world_m),
            ..blast.clone()
        }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_to_a_box_is_zero_inside_and_to_the_nearest_face_outside() {
        let (lo, hi) = (Vec3::ZERO, Vec3::splat(2.0));
        assert_eq!(box_distance(Vec3::splat(1.0), lo, hi), 0.0);
        // 3 m beyond the x = 2 face.
        assert_eq!(box_distance(Vec3::new(5.0, 1.0, 1.0), lo, hi), 3.0);
        // Off a corner by (3, 4, 0): 5 m.
        assert_eq!(box_distance(Vec3::new(5.0, 6.0, 1.0), lo, hi), 5.0);
    }
}
