//! The sandbox camera (orbit, pan, zoom, framing) and picking: a ray from the camera through
//! the cursor to the first occupied cell, by the core's cell traversal.
//!
//! Rendering and input only: nothing here reaches simulated state, so the trigonometry may use
//! std's `sin`/`cos` (allowed locally).

use crate::render::Camera;
use crate::render::camera::DEFAULT_FOV_DEG;
use crate::render::camera::GizmoSize;
use bevy_ecs::prelude::*;
use dentlab_components::grid::{BlockGrid, GridId};
use dentlab_components::placement::GridPlacement;
use dentlab_systems::traverse::for_each_cell;
use glam::{IVec3, Vec2, Vec3};

/// An orbit camera around a target: yaw about z, pitch above the horizon, distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point orbited, grid metres.
    pub target: Vec3,
    /// Radians about +z, from +x.
    pub yaw: f32,
    /// Radians above the horizontal (clamped short of the poles).
    pub pitch: f32,
    /// Eye to target, metres.
    pub distance: f32,
    /// Vertical field of view in degrees.
    pub fov_deg: f32,
}

const PITCH_LIMIT: f32 = 1.55;

impl OrbitCamera {
    /// The orbit that sees what `cam` sees.
    pub fn from_camera(cam: &Camera) -> Self {
        let d = cam.eye - cam.target;
        let distance = d.length().max(0.1);
        let flat = Vec2::new(d.x, d.y).length();
        #[allow(clippy::disallowed_methods)] // camera only, never simulated state
        let (yaw, pitch) = (d.y.atan2(d.x), d.z.atan2(flat));
        Self {
            target: cam.target,
            yaw,
            pitch: pitch.clamp(-PITCH_LIMIT, PITCH_LIMIT),
            distance,
            fov_deg: if cam.fov_deg > 0.0 { cam.fov_deg } else { DEFAULT_FOV_DEG },
        }
    }

    /// Frames the box `lo..hi` from the current direction.
    pub fn frame(&mut self, lo: Vec3, hi: Vec3) {
        let framed = Self::from_camera(&Camera::framing(lo, hi));
        self.target = framed.target;
        self.distance = framed.distance;
    }

    /// Frames the box `lo..hi` from the current direction in a picture of aspect `aspect`
    /// (width / height): its bounding sphere fits the narrower of the two fields of view, so
    /// a tall or narrow picture (one half of side-by-side compare) shows the whole box too.
    pub fn frame_in(&mut self, lo: Vec3, hi: Vec3, aspect: f32) {
        let radius = ((hi - lo).length() * 0.5).max(0.5);
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        #[allow(clippy::disallowed_methods)] // camera only
        let half = {
            let v = (self.fov_deg.to_radians() * 0.5).clamp(0.01, 1.5);
            v.min((v.tan() * aspect).atan())
        };
        self.target = (lo + hi) * 0.5;
        #[allow(clippy::disallowed_methods)] // camera only
        let distance = radius / half.sin() * 1.02;
        self.distance = distance;
    }

    /// Unit vector from the target to the eye.
    pub fn back(&self) -> Vec3 {
        #[allow(clippy::disallowed_methods)] // camera only
        let (sy, cy, sp, cp) = (self.yaw.sin(), self.yaw.cos(), self.pitch.sin(), self.pitch.cos());
        Vec3::new(cp * cy, cp * sy, sp)
    }

    /// The look-at camera the renderer takes.
    pub fn camera(&self) -> Camera {
        Camera {
            eye: self.target + self.back() * self.distance,
            target: self.target,
            fov_deg: self.fov_deg,
        }
    }

    /// Orbits by a drag of `delta` pixels.
    pub fn orbit(&mut self, delta: Vec2) {
        self.yaw -= delta.x * 0.008;
        self.pitch = (self.pitch + delta.y * 0.008).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Pans by a drag of `delta` pixels in a view `height` pixels tall (the target follows the
    /// cursor).
    pub fn pan(&mut self, delta: Vec2, height: f32) {
        let back = self.back();
        let right = Vec3::Z.cross(back).normalize_or(Vec3::X);
        let up = back.cross(right);
        #[allow(clippy::disallowed_methods)] // camera only
        let metres_per_px =
            2.0 * self.distance * (self.fov_deg.to_radians() * 0.5).tan() / height.max(1.0);
        self.target += (-right * delta.x + up * delta.y) * metres_per_px;
    }

    /// Zooms by `steps` (positive: closer).
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powi(steps.round() as i32)).clamp(0.5, 5000.0);
    }

    /// Zooms smoothly by a factor (e.g. from scroll points).
    pub fn zoom_factor(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(0.5, 5000.0);
    }
}

/// The hovered cell's marker: a circle half a cell (0.125 m) across its radius, as it
/// projects, between 4 and 24 px.
pub const HOVER_MARKER: GizmoSize = GizmoSize { world_m: 0.125, min_px: 4.0, max_px: 24.0 };

/// The ring round the bone the Inspect tool would pick: 0.15 of a bone spacing (1 m), between
/// 5 and 22 px.
pub const BONE_RING: GizmoSize = GizmoSize { world_m: 0.15, min_px: 5.0, max_px: 22.0 };

/// The dot on the bone inspected: 0.1 m, between 3 and 14 px.
pub const BONE_DOT: GizmoSize = GizmoSize { world_m: 0.1, min_px: 3.0, max_px: 14.0 };

/// A/B's per-bone dots: 0.2 of a bone spacing, so neighbours 1 m apart never overlap while
/// they are drawn to scale; between 1.5 and 10 px.
pub const DELTA_DOT: GizmoSize = GizmoSize { world_m: 0.2, min_px: 1.5, max_px: 10.0 };

/// Strokes of the overlays (the explosion's rings, the markers' outlines): 3 cm, between 1
/// and 3 px.
pub const STROKE: GizmoSize = GizmoSize { world_m: 0.03, min_px: 1.0, max_px: 3.0 };

/// A ray in world metres (or, turned by a grid's placement, in that grid's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Start (on the near plane).
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
}

impl Ray {
    /// The same ray in the metres of a grid placed at `p` (a placement keeps lengths, so
    /// distances along it are the world ray's).
    pub fn to_grid(&self, p: &GridPlacement) -> Ray {
        Ray { origin: p.to_grid(self.origin), dir: p.direction_to_grid(self.dir) }
    }
}

/// The ray through pixel `px` of a `size` picture seen by `cam` (world metres).
pub fn ray_through(cam: &Camera, px: Vec2, size: Vec2) -> Ray {
    let aspect = size.x / size.y.max(1.0);
    let inv = cam.view_proj(aspect).inverse();
    let ndc = Vec2::new(px.x / size.x * 2.0 - 1.0, 1.0 - px.y / size.y * 2.0);
    let near = inv.project_point3(ndc.extend(0.0));
    let far = inv.project_point3(ndc.extend(1.0));
    Ray { origin: near, dir: (far - near).normalize_or(Vec3::X) }
}

/// Where a ray meets a grid: the grid and, in its own metres, the cell, point and normal (so
/// every tool's events are the grid's own).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The grid.
    pub grid: GridId,
    /// The occupied cell entered first.
    pub cell: IVec3,
    /// The point on its face, grid metres.
    pub point: Vec3,
    /// Outward normal of that face (towards the camera), grid axes.
    pub normal: Vec3,
    /// Distance along the ray, metres.
    pub distance: f32,
}

/// How far a pick looks.
pub const PICK_RANGE_M: f32 = 2000.0;

/// The first occupied cell along `ray` (world metres) in any grid of `world`: the ray turned
/// into each grid's own metres by its placement, the core's exact DDA there, the nearest hit.
pub fn pick(world: &mut World, ray: Ray) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut q = world.query::<(&GridId, &BlockGrid, Option<&GridPlacement>)>();
    for (id, grid, placement) in q.iter(world) {
        if grid.is_empty() {
            continue;
        }
        let ray = placement.map_or(ray, |p| ray.to_grid(p));
        let to = ray.origin + ray.dir * PICK_RANGE_M;
        let mut found = None;
        let mut steps = 0u32;
        for_each_cell(ray.origin, to, |c| {
            steps += 1;
            if grid.is_occupied(c.cell) {
                found = Some(c);
                return false;
            }
            steps < 40_000
        });
        if let Some(c) = found {
            let distance = c.t * PICK_RANGE_M;
            // The nearest; at the same distance the lower grid id, whatever the query's order.
            if best.is_none_or(|b| (distance, id.0) < (b.distance, b.grid.0)) {
                let normal = if c.normal == Vec3::ZERO { -ray.dir } else { c.normal };
                best = Some(Hit {
                    grid: *id,
                    cell: c.cell,
                    point: ray.origin + ray.dir * distance,
                    normal,
                    distance,
                });
            }
        }
    }
    best
}

/// The bone (1 m lattice point) nearest a point in grid metres.
pub fn nearest_bone(point: Vec3) -> IVec3 {
    (point + Vec3::splat(0.5)).floor().as_ivec3()
}

/// Projects a point to pixels of a `size` picture; `None` behind the camera.
pub fn project(cam: &Camera, p: Vec3, size: Vec2) -> Option<Vec2> {
    let clip = cam.view_proj(size.x / size.y.max(1.0)) * p.extend(1.0);
    if clip.w <= 1e-4 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some(Vec2::new((ndc.x + 1.0) * 0.5 * size.x, (1.0 - ndc.y) * 0.5 * size.y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_round_trips_a_camera_and_the_centre_ray_hits_the_target() {
        let cam = Camera {
            eye: Vec3::new(-5.0, -8.0, 6.0),
            target: Vec3::new(1.0, 2.0, 0.5),
            fov_deg: 45.0,
        };
        let o = OrbitCamera::from_camera(&cam);
        let back = o.camera();
        assert!((back.eye - cam.eye).length() < 1e-3, "{back:?}");
        let size = Vec2::new(640.0, 360.0);
        let r = ray_through(&cam, size * 0.5, size);
        let to_target = (cam.target - r.origin).normalize();
        assert!(r.dir.dot(to_target) > 0.9999);
        let px = project(&cam, cam.target, size).unwrap();
        assert!((px - size * 0.5).length() < 0.5);
    }

    #[test]
    fn the_hover_marker_follows_the_zoom_within_its_clamp() {
        // Looking along +y at a cell 0.25 m across, 720 px tall, 45°: a metre spans
        // 869.1 / d px at depth d, so half a cell (the marker's radius) is 108.6 / d px.
        let mut o = OrbitCamera {
            target: Vec3::ZERO,
            yaw: -std::f32::consts::FRAC_PI_2,
            pitch: 0.0,
            distance: 10.0,
            fov_deg: 45.0,
        };
        let px = |o: &OrbitCamera| HOVER_MARKER.pixels_at(&o.camera(), Vec3::ZERO, 720.0);
        assert!((px(&o) - 10.86).abs() < 0.02, "{}", px(&o));
        o.distance = 20.0;
        assert!((px(&o) - 5.43).abs() < 0.02, "{}", px(&o));
        // Zoomed all the way in (0.5 m) or far out (400 m): the clamp, 24 px and 4 px.
        o.distance = 0.5;
        assert_eq!(px(&o), 24.0);
        o.distance = 400.0;
        assert_eq!(px(&o), 4.0);
        // Strokes stay between 1 and 3 px.
        o.distance = 0.5;
        assert_eq!(STROKE.pixels_at(&o.camera(), Vec3::ZERO, 720.0), 3.0);
        o.distance = 400.0;
        assert_eq!(STROKE.pixels_at(&o.camera(), Vec3::ZERO, 720.0), 1.0);
    }

    #[test]
    fn framing_a_narrow_picture_keeps_the_whole_box_inside_it() {
        let (lo, hi) = (Vec3::ZERO, Vec3::new(30.0, 10.0, 8.0));
        let mut o =
            OrbitCamera { target: Vec3::ZERO, yaw: -2.2, pitch: 0.5, distance: 5.0, fov_deg: 45.0 };
        // One half of a 770 × 850 viewport.
        let size = Vec2::new(385.0, 850.0);
        o.frame_in(lo, hi, size.x / size.y);
        let cam = o.camera();
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let p = project(&cam, c, size).expect("in front");
            assert!(p.x >= 0.0 && p.x <= size.x && p.y >= 0.0 && p.y <= size.y, "{c} at {p}");
        }
    }

    #[test]
    fn pan_and_zoom_move_the_right_way() {
        let mut o =
            OrbitCamera { target: Vec3::ZERO, yaw: 0.0, pitch: 0.3, distance: 10.0, fov_deg: 45.0 };
        o.zoom(1.0);
        assert!(o.distance < 10.0);
        let before = o.target;
        o.pan(Vec2::new(100.0, 0.0), 720.0);
        assert!(o.target != before);
        o.orbit(Vec2::new(0.0, 1e6));
        assert!(o.pitch <= PITCH_LIMIT);
    }
}
