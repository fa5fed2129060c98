//! The viewport and its overlays (explosion rings, compare deltas, the picked bone, and the
//! tool's preview and the bodies in flight from `preview`).

use super::SandboxUi;
use crate::render::View;
use crate::render::renderer::world_bounds_m;
use crate::sandbox::tools::Tool;
use crate::sandbox::view::{
    BONE_DOT, BONE_RING, DELTA_DOT, HOVER_MARKER, STROKE, nearest_bone, pick, project, ray_through,
};
use dentlab_systems::prelude::*;
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::Vec3;

impl SandboxUi {
    pub(super) fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        texture: Option<egui::TextureId>,
        compare_texture: Option<egui::TextureId>,
    ) -> Vec2 {
        let avail = ui.available_size().max(Vec2::splat(16.0));
        let (rect, response) = ui.allocate_exact_size(avail, Sense::click_and_drag());
        let side =
            self.compare.as_ref().is_some_and(|c| c.side_by_side) && compare_texture.is_some();
        let view_rect = if side {
            Rect::from_min_size(rect.min, Vec2::new(rect.width() * 0.5, rect.height()))
        } else {
            rect
        };
        let painter = ui.painter_at(rect);
        let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
        match texture {
            Some(t) => {
                painter.image(t, view_rect, uv, Color32::WHITE);
            }
            None => {
                painter.rect_filled(rect, 0.0, Color32::from_gray(30));
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "no GPU picture",
                    egui::FontId::proportional(16.0),
                    Color32::GRAY,
                );
            }
        }
        self.layout.pictures = vec![view_rect];
        if side && let Some(t) = compare_texture {
            let r = Rect::from_min_size(Pos2::new(rect.center().x, rect.min.y), view_rect.size());
            self.layout.pictures.push(r);
            painter.image(t, r, uv, Color32::WHITE);
            painter.text(
                view_rect.left_top() + Vec2::splat(8.0),
                egui::Align2::LEFT_TOP,
                "A",
                egui::FontId::proportional(20.0),
                Color32::WHITE,
            );
            painter.text(
                r.left_top() + Vec2::splat(8.0),
                egui::Align2::LEFT_TOP,
                "B",
                egui::FontId::proportional(20.0),
                Color32::WHITE,
            );
        }
        let size = glam::Vec2::new(view_rect.width(), view_rect.height());
        let cam = self.orbit.camera();
        // Camera: left drag orbits, right or middle drag (or Shift+left) pans, wheel zooms.
        let shift = ui.input(|i| i.modifiers.shift);
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (shift && response.dragged_by(egui::PointerButton::Primary))
        {
            self.orbit.pan(egui_to_glam(response.drag_delta()), size.y);
        } else if response.dragged_by(egui::PointerButton::Primary) {
            self.orbit.orbit(egui_to_glam(response.drag_delta()));
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                #[allow(clippy::disallowed_methods)] // camera only
                let factor = 0.998f32.powf(scroll);
                self.orbit.zoom_factor(factor);
            }
        }
        let to_local = |p: Pos2| glam::Vec2::new(p.x - view_rect.min.x, p.y - view_rect.min.y);
        let hover_pos = response.hover_pos().filter(|p| view_rect.contains(*p));
        self.hover = hover_pos.and_then(|p| {
            pick(&mut self.session.built.sim.world, ray_through(&cam, to_local(p), size))
        });
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
            && view_rect.contains(p)
            // Where the pointer is hovering, the hover's hit is the click's (the same ray into
            // the same world).
            && let Some(hit) = if hover_pos == Some(p) {
                self.hover
            } else {
                pick(&mut self.session.built.sim.world, ray_through(&cam, to_local(p), size))
            }
        {
            self.click(&hit);
        }
        // Overlays, projected with the renderer's camera.
        let to_screen = |p: Vec3| {
            project(&cam, p, size).map(|q| Pos2::new(q.x + view_rect.min.x, q.y + view_rect.min.y))
        };
        // Markers and strokes sized in metres as they project, clamped to a readable range
        // of pixels (see `sandbox::view`): they follow the zoom.
        let px = |g: crate::render::camera::GizmoSize, p: Vec3| g.pixels_at(&cam, p, size.y);
        // The hovered grid's metres (the hit's, the preview's) and the inspected grid's, drawn
        // where the grid sits.
        let world = &mut self.session.built.sim.world;
        let hp = self.hover.map(|h| crate::world::placement_of(world, h.grid)).unwrap_or_default();
        let ip =
            self.inspected.map(|(g, _)| crate::world::placement_of(world, g)).unwrap_or_default();
        let hover_to_screen = |p: Vec3| to_screen(hp.to_world(p));
        let px_h = |g: crate::render::camera::GizmoSize, p: Vec3| px(g, hp.to_world(p));
        if let Some(h) = self.hover {
            let c = (h.cell.as_vec3() + Vec3::splat(0.5)) * 0.25;
            if let Some(s) = hover_to_screen(c) {
                let stroke = Stroke::new(px_h(STROKE, c) + 0.5, Color32::YELLOW);
                painter.circle_stroke(s, px_h(HOVER_MARKER, c), stroke);
            }
            if self.tool == Tool::Explosion {
                // The rings round the centre in world metres (a sphere is a sphere in any
                // grid's metres).
                let f = &self.params.explosion_falloff;
                let r = self.params.explosion_radius;
                let width = px_h(STROKE, h.point);
                let (centre, normal) = (hp.to_world(h.point), hp.direction_to_world(h.normal));
                for (frac, level) in iso_rings(f, r) {
                    let w = if level == 0.0 { width + 0.5 } else { width };
                    let stroke = Stroke::new(w, heat(level));
                    ring(&painter, &to_screen, centre, normal, r * frac, stroke);
                }
            }
            if self.tool == Tool::Inspect {
                let b = nearest_bone(h.point).as_vec3();
                if let Some(s) = hover_to_screen(b) {
                    let stroke = Stroke::new(px_h(STROKE, b) + 1.0, Color32::LIGHT_BLUE);
                    painter.circle_stroke(s, px_h(BONE_RING, b), stroke);
                }
            }
        }
        self.preview_ui(&painter, &to_screen, &hover_to_screen);
        if let Some((_, b)) = self.inspected
            && let Some(s) = to_screen(ip.to_world(b.as_vec3()))
        {
            painter.circle_filled(s, px(BONE_DOT, ip.to_world(b.as_vec3())), Color32::LIGHT_BLUE);
        }
        if let Some(c) = &self.compare
            && !c.side_by_side
        {
            let max = c.deltas.first().map_or(0.0, |d| d.1).max(1e-4);
            painter.text(
                view_rect.left_top() + Vec2::splat(8.0),
                egui::Align2::LEFT_TOP,
                format!("|A − B| per bone: blue 0 to red {max:.3} m"),
                egui::FontId::proportional(14.0),
                Color32::WHITE,
            );
            for (p, d) in c.deltas.iter().take(4000) {
                if *d <= 1e-6 {
                    break;
                }
                if let Some(s) = to_screen(*p) {
                    painter.circle_filled(s, px(DELTA_DOT, *p), heat(d / max));
                }
            }
        }
        ui.ctx().request_repaint_after(std::time::Duration::from_millis(if self.session.playing {
            0
        } else {
            250
        }));
        egui::Vec2::new(size.x, size.y)
    }
}

impl SandboxUi {
    /// Frames the grids for the pictures the viewport shows (F): in side-by-side compare each
    /// half, at its own aspect (half the width), shows the whole of A's and B's grids; else
    /// the one picture shows A's. The aspect is the last frame's picture's.
    pub fn frame_pictures(&mut self) {
        let mut bounds = world_bounds_m(&mut self.session.built.sim.world);
        if let Some(c) = &mut self.compare
            && c.side_by_side
            && let Some(b) = &mut c.session
            && let Some((lo, hi)) = world_bounds_m(&mut b.built.sim.world)
        {
            bounds = Some(bounds.map_or((lo, hi), |(a, z)| (a.min(lo), z.max(hi))));
        }
        let Some((lo, hi)) = bounds else { return };
        let aspect = self
            .layout
            .pictures
            .first()
            .filter(|r| r.width() > 1.0 && r.height() > 1.0)
            .map_or(16.0 / 9.0, |r| r.width() / r.height());
        self.orbit.frame_in(lo, hi, aspect);
    }
}

pub(super) fn egui_to_glam(v: Vec2) -> glam::Vec2 {
    glam::Vec2::new(v.x, v.y)
}

pub(super) fn next_view(v: View) -> View {
    match v {
        View::Shaded => View::Heatmap,
        View::Heatmap => View::Gizmos,
        View::Gizmos => View::Wireframe,
        View::Wireframe => View::Cause,
        View::Cause => View::Shaded,
    }
}

/// Blue (0) to red (1).
pub(super) fn heat(t: f32) -> Color32 {
    let [r, g, b] = crate::render::legend::heat_colour(t.clamp(0.0, 1.0));
    Color32::from_rgb(r, g, b)
}

/// The explosion's rings: for strengths 80, 60, 40 and 20 % the fraction of the radius where
/// the falloff drops to it (bisection: falloffs never increase), then the edge (strength 0).
pub fn iso_rings(f: &Falloff, radius_m: f32) -> Vec<(f32, f32)> {
    let mut out = Vec::new();
    for level in [0.8f32, 0.6, 0.4, 0.2] {
        if f.eval(0.0, radius_m) < level {
            continue;
        }
        let (mut lo, mut hi) = (0.0f32, 1.0f32);
        for _ in 0..24 {
            let mid = (lo + hi) * 0.5;
            if f.eval(mid, radius_m) >= level {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        out.push((lo, level));
    }
    out.push((1.0, 0.0));
    out
}

/// A circle of `radius` about `centre` in the plane of `normal`, projected.
fn ring(
    painter: &egui::Painter,
    to_screen: &dyn Fn(Vec3) -> Option<Pos2>,
    centre: Vec3,
    normal: Vec3,
    radius: f32,
    stroke: Stroke,
) {
    let n = normal.normalize_or(Vec3::Z);
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let mut pts = Vec::new();
    for i in 0..=64 {
        let a = i as f32 / 64.0 * std::f32::consts::TAU;
        #[allow(clippy::disallowed_methods)] // drawing only
        let p = centre + (u * a.cos() + v * a.sin()) * radius;
        match to_screen(p) {
            Some(s) => pts.push(s),
            None => {
                if pts.len() > 1 {
                    painter.add(egui::Shape::line(std::mem::take(&mut pts), stroke));
                }
                pts.clear();
            }
        }
    }
    if pts.len() > 1 {
        painter.add(egui::Shape::line(pts, stroke));
    }
}
