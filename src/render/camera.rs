//! The camera: a look-at with a vertical field of view; z is up.

use glam::{Mat4, Vec3, Vec4};

/// Where the camera is and what it looks at, in grid metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// The point at the centre of the picture.
    pub target: Vec3,
    /// Vertical field of view in degrees.
    pub fov_deg: f32,
}

/// Default vertical field of view.
pub const DEFAULT_FOV_DEG: f32 = 45.0;

impl Camera {
    /// Frames the box `lo..hi` (metres) from a three-quarter view: front left, above.
    pub fn framing(lo: Vec3, hi: Vec3) -> Self {
        let centre = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(0.5);
        let dir = Vec3::new(-0.62, -0.95, 0.68).normalize();
        let half = (DEFAULT_FOV_DEG * 0.5).to_radians();
        // The bounding sphere fits the smaller (vertical) field of view, with a margin.
        #[allow(clippy::disallowed_methods)] // rendering only: no simulated state here
        let dist = radius / half.sin() * 1.02;
        Self { eye: centre + dir * dist, target: centre, fov_deg: DEFAULT_FOV_DEG }
    }

    /// View-projection matrix for a picture of aspect `width / height`, depth 0..1 (wgpu).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let f = (self.target - self.eye).normalize_or(Vec3::X);
        let up = if f.cross(Vec3::Z).length_squared() < 1e-8 { Vec3::Y } else { Vec3::Z };
        let s = f.cross(up).normalize();
        let u = s.cross(f);
        let e = self.eye;
        let view = Mat4::from_cols(
            Vec4::new(s.x, u.x, -f.x, 0.0),
            Vec4::new(s.y, u.y, -f.y, 0.0),
            Vec4::new(s.z, u.z, -f.z, 0.0),
            Vec4::new(-s.dot(e), -u.dot(e), f.dot(e), 1.0),
        );
        let dist = (self.target - self.eye).length();
        let near = (dist * 0.01).max(0.02);
        let far = dist * 4.0 + 100.0;
        #[allow(clippy::disallowed_methods)] // rendering only
        let h = 1.0 / (self.fov_deg.to_radians() * 0.5).tan();
        let proj = Mat4::from_cols(
            Vec4::new(h / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, h, 0.0, 0.0),
            Vec4::new(0.0, 0.0, far / (near - far), -1.0),
            Vec4::new(0.0, 0.0, near * far / (near - far), 0.0),
        );
        proj * view
    }

    /// How many pixels one metre spans at `p` (across the line of sight, at `p`'s depth) in
    /// a picture `height_px` tall: what a gizmo sized in metres measures on screen there.
    pub fn pixels_per_metre(&self, p: Vec3, height_px: f32) -> f32 {
        let forward = (self.target - self.eye).normalize_or(Vec3::X);
        let depth = (p - self.eye).dot(forward).max(1e-3);
        #[allow(clippy::disallowed_methods)] // rendering only
        let half = (self.fov_deg.to_radians() * 0.5).tan().max(1e-4);
        height_px.max(1.0) / (2.0 * depth * half)
    }
}

/// How big a gizmo is drawn: a length in metres (a cell, a bone's spacing) as it projects,
/// kept between a smallest and a largest size in pixels, so markers grow and shrink with the
/// zoom and stay readable at either end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GizmoSize {
    /// The length in grid metres.
    pub world_m: f32,
    /// The smallest it is drawn, pixels.
    pub min_px: f32,
    /// The largest it is drawn, pixels.
    pub max_px: f32,
}

impl GizmoSize {
    /// The size in pixels at `px_per_m` pixels a metre: `world_m` projected, clamped.
    pub fn pixels(self, px_per_m: f32) -> f32 {
        (self.world_m * px_per_m).clamp(self.min_px, self.max_px)
    }

    /// The size in pixels at `p` seen by `camera` in a picture `height_px` tall.
    pub fn pixels_at(self, camera: &Camera, p: Vec3, height_px: f32) -> f32 {
        self.pixels(camera.pixels_per_metre(p, height_px))
    }

    /// The length in metres at `p` that draws [`Self::pixels_at`] (for gizmos built in
    /// world space, such as the renderer's line crosses).
    pub fn metres_at(self, camera: &Camera, p: Vec3, height_px: f32) -> f32 {
        let ppm = camera.pixels_per_metre(p, height_px);
        self.pixels(ppm) / ppm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_lands_in_the_middle_of_the_picture_and_in_depth_range() {
        let c = Camera::framing(Vec3::ZERO, Vec3::new(10.0, 4.0, 2.0));
        let p = c.view_proj(16.0 / 9.0) * c.target.extend(1.0);
        let ndc = p.truncate() / p.w;
        assert!(ndc.x.abs() < 1e-5 && ndc.y.abs() < 1e-5, "{ndc}");
        assert!(ndc.z > 0.0 && ndc.z < 1.0);
        // Up is up: a point above the target projects higher.
        let q = c.view_proj(1.0) * (c.target + Vec3::Z).extend(1.0);
        assert!(q.y / q.w > 0.0);
    }

    #[test]
    fn a_gizmo_follows_the_distance_within_its_clamp() {
        // 45° vertical field of view, 720 px tall: at depth d a metre spans
        // 720 / (2 d tan 22.5°) = 869.1 / d pixels.
        let at =
            |d: f32| Camera { eye: Vec3::new(0.0, -d, 0.0), target: Vec3::ZERO, fov_deg: 45.0 };
        let ppm = |d: f32| at(d).pixels_per_metre(Vec3::ZERO, 720.0);
        assert!((ppm(10.0) - 86.91).abs() < 0.05, "{}", ppm(10.0));
        assert!((ppm(20.0) - 43.46).abs() < 0.05, "{}", ppm(20.0));
        // A quarter-metre cell's half (0.125 m), drawn between 4 and 24 px.
        let g = GizmoSize { world_m: 0.125, min_px: 4.0, max_px: 24.0 };
        let p = |d: f32| g.pixels_at(&at(d), Vec3::ZERO, 720.0);
        // Inside the clamp it follows 1 / distance: 10.86 px at 10 m, half that at 20 m.
        assert!((p(10.0) - 10.86).abs() < 0.01, "{}", p(10.0));
        assert!((p(20.0) - 5.43).abs() < 0.01, "{}", p(20.0));
        // Zoomed far in or out it stops at the clamp: 24 px at 1 m, 4 px at 100 m.
        assert_eq!(p(1.0), 24.0);
        assert_eq!(p(100.0), 4.0);
        // In metres it is what draws those pixels.
        let m = g.metres_at(&at(100.0), Vec3::ZERO, 720.0);
        assert!((m * ppm(100.0) - 4.0).abs() < 1e-3, "{m}");
    }
}
