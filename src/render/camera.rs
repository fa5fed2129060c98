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
}
