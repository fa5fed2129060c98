//! The gizmos view's lines: a cross at every bone of a block, an arrow for every offset.

use crate::render::camera::{Camera, GizmoSize};
use bevy_ecs::prelude::*;
use dentlab_components::bones::BoneStorage;
use dentlab_components::{BlockGrid, GridId, GridPlacement};
use glam::Vec3;

/// A gizmo line vertex.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LineVertex {
    /// Grid metres.
    pub position: [f32; 3],
    /// Linear RGBA.
    pub colour: [f32; 4],
}

/// The half-length of a bone's cross in the gizmos view: 6 cm (a bone spacing is 1 m) as it
/// projects, kept between 3 and 10 px so the crosses read zoomed out and do not crowd zoomed
/// in.
pub const GIZMO_CROSS: GizmoSize = GizmoSize { world_m: 0.06, min_px: 3.0, max_px: 10.0 };

/// The length of an offset arrow's head: 8 cm as it projects, between 4 and 12 px (and never
/// more than 30 % of the arrow).
pub const GIZMO_HEAD: GizmoSize = GizmoSize { world_m: 0.08, min_px: 4.0, max_px: 12.0 };

/// Gizmo lines as `camera` sees them in a picture `height_px` tall: a cross at every bone that
/// belongs to a block, and an arrow from rest to the offset position of every bone off rest.
/// Crosses and heads are sized by [`GIZMO_CROSS`] and [`GIZMO_HEAD`] at each bone's depth, so
/// they keep a readable size on screen whatever the zoom.
pub fn gizmo_lines(world: &mut World, camera: &Camera, height_px: f32) -> Vec<LineVertex> {
    let mut out = Vec::new();
    let mut q = world.query::<(&GridId, &BlockGrid, &BoneStorage, Option<&GridPlacement>)>();
    let mut grids: Vec<_> = q.iter(world).collect();
    grids.sort_by_key(|(id, _, _, _)| **id);
    let point = [0.02, 0.12, 0.45, 1.0];
    for (_, grid, bones, placed) in grids {
        // Drawn where the grid sits: rest positions and offsets turned into world metres.
        let placed = placed.copied().unwrap_or_default();
        for (b, v) in bones.iter_stored() {
            if grid.bone_owners(b) == 0 {
                continue;
            }
            let p = placed.to_world(dentlab_components::bones::bone_rest_position_m(b));
            let v = placed.direction_to_world(v);
            let r = GIZMO_CROSS.metres_at(camera, p, height_px);
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                out.push(LineVertex { position: (p - axis * r).to_array(), colour: point });
                out.push(LineVertex { position: (p + axis * r).to_array(), colour: point });
            }
            if v != Vec3::ZERO {
                let tip = p + v;
                out.push(LineVertex { position: p.to_array(), colour: [1.0, 0.85, 0.1, 1.0] });
                out.push(LineVertex { position: tip.to_array(), colour: [1.0, 0.15, 0.05, 1.0] });
                // A head: two short strokes back from the tip.
                let d = v.normalize();
                let side = if d.cross(Vec3::Z).length_squared() > 1e-4 {
                    d.cross(Vec3::Z).normalize()
                } else {
                    Vec3::X
                };
                let head = GIZMO_HEAD.metres_at(camera, tip, height_px);
                let back = tip - d * (v.length() * 0.3).min(head);
                for s in [side, -side] {
                    out.push(LineVertex {
                        position: tip.to_array(),
                        colour: [1.0, 0.15, 0.05, 1.0],
                    });
                    out.push(LineVertex {
                        position: (back + s * head * 0.5).to_array(),
                        colour: [1.0, 0.15, 0.05, 1.0],
                    });
                }
            }
        }
    }
    out
}
