//! What the renderer measures of a whole world: its bounds (to frame a camera on it) and its
//! largest bone offset (the heatmap's scale).

use bevy_ecs::prelude::*;
use dentlab_components::bones::BoneStorage;
use dentlab_components::{BlockGrid, GridPlacement};
use glam::Vec3;

/// The heatmap's full scale for a largest offset: that offset, at least 1 cm.
pub fn heat_scale(largest_m: f32) -> f32 {
    largest_m.max(0.01)
}

/// The largest bone offset of any grid of `world`, metres.
pub fn largest_offset(world: &mut World) -> f32 {
    let mut q = world.query::<&BoneStorage>();
    q.iter(world).flat_map(|b| b.iter_nonzero().map(|(_, v)| v.length())).fold(0.0, f32::max)
}

/// The bounding box of every grid's blocks, in world metres (each grid's box turned and moved
/// by its placement; `None` when there are none).
pub fn world_bounds_m(world: &mut World) -> Option<(Vec3, Vec3)> {
    let mut q = world.query::<(&BlockGrid, Option<&GridPlacement>)>();
    let mut acc: Option<(Vec3, Vec3)> = None;
    let cell = dentlab_components::CELL_SIZE_M;
    for (g, p) in q.iter(world) {
        if let Some((lo, hi)) = crate::render::mesh::grid_cell_bounds(g) {
            let (lo, hi) = (lo.as_vec3() * cell, hi.as_vec3() * cell);
            let (lo, hi) = match p {
                Some(p) => crate::world::placed_box(p, lo, hi),
                None => (lo, hi),
            };
            acc = Some(acc.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    }
    acc
}
