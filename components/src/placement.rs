//! Where a grid sits in the world: a translation and one of the 24 rotations that take axes to
//! axes. A grid's blocks, bones and events are in its own metres; the placement takes them to
//! world metres and back with sign changes, swaps and one addition or subtraction a
//! coordinate, so the same inputs give the same bits everywhere.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// An axis direction: where a grid axis points in the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Direction {
    /// +x.
    PlusX,
    /// −x.
    MinusX,
    /// +y.
    PlusY,
    /// −y.
    MinusY,
    /// +z.
    PlusZ,
    /// −z.
    MinusZ,
}

impl Direction {
    /// Every direction, +x first.
    pub const ALL: [Direction; 6] = [
        Direction::PlusX,
        Direction::MinusX,
        Direction::PlusY,
        Direction::MinusY,
        Direction::PlusZ,
        Direction::MinusZ,
    ];

    /// The axis (0, 1, 2) and whether it points the negative way.
    pub const fn axis_sign(self) -> (usize, bool) {
        match self {
            Direction::PlusX => (0, false),
            Direction::MinusX => (0, true),
            Direction::PlusY => (1, false),
            Direction::MinusY => (1, true),
            Direction::PlusZ => (2, false),
            Direction::MinusZ => (2, true),
        }
    }

    /// The direction along `axis` (0, 1, 2), negative when `negative`.
    pub const fn from_axis_sign(axis: usize, negative: bool) -> Direction {
        match (axis, negative) {
            (0, false) => Direction::PlusX,
            (0, true) => Direction::MinusX,
            (1, false) => Direction::PlusY,
            (1, true) => Direction::MinusY,
            (2, false) => Direction::PlusZ,
            _ => Direction::MinusZ,
        }
    }

    /// The opposite direction.
    pub const fn opposite(self) -> Direction {
        let (a, n) = self.axis_sign();
        Direction::from_axis_sign(a, !n)
    }

    /// As a unit vector.
    pub fn vector(self) -> Vec3 {
        let (a, n) = self.axis_sign();
        let mut v = Vec3::ZERO;
        v[a] = if n { -1.0 } else { 1.0 };
        v
    }
}

/// One of the 24 rotations that take the axes onto the axes: where the grid's x, y and z axes
/// point in the world. Never a mirror (z is x × y), so a rotated ship is the same ship.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct AxisRotation {
    /// The world directions of the grid's x, y and z axes.
    axes: [Direction; 3],
}

impl Default for AxisRotation {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// `a × b` for two perpendicular directions.
const fn cross(a: Direction, b: Direction) -> Direction {
    let (i, ni) = a.axis_sign();
    let (j, nj) = b.axis_sign();
    let k = 3 - i - j;
    // (i, j, k) an even permutation of (0, 1, 2): e_i × e_j = +e_k.
    let even = (i + 1) % 3 == j;
    Direction::from_axis_sign(k, (ni != nj) == even)
}

impl AxisRotation {
    /// No rotation.
    pub const IDENTITY: AxisRotation =
        AxisRotation { axes: [Direction::PlusX, Direction::PlusY, Direction::PlusZ] };

    /// The rotation that points the grid's x axis along `x` and its y axis along `y` (z along
    /// `x × y`); `None` when they are not perpendicular.
    pub const fn from_axes(x: Direction, y: Direction) -> Option<AxisRotation> {
        if x.axis_sign().0 == y.axis_sign().0 {
            return None;
        }
        Some(AxisRotation { axes: [x, y, cross(x, y)] })
    }

    /// All 24, the identity first.
    pub fn all() -> Vec<AxisRotation> {
        let mut out = vec![Self::IDENTITY];
        for x in Direction::ALL {
            for y in Direction::ALL {
                if let Some(r) = Self::from_axes(x, y)
                    && r != Self::IDENTITY
                {
                    out.push(r);
                }
            }
        }
        out
    }

    /// The world direction of the grid's x axis.
    pub fn x(self) -> Direction {
        self.axes[0]
    }

    /// The world direction of the grid's y axis.
    pub fn y(self) -> Direction {
        self.axes[1]
    }

    /// The world direction of the grid's z axis.
    pub fn z(self) -> Direction {
        self.axes[2]
    }

    /// Whether this is the identity.
    pub fn is_identity(self) -> bool {
        self == Self::IDENTITY
    }

    /// A grid vector in world axes (exact: a swap and sign changes).
    pub fn apply(self, v: Vec3) -> Vec3 {
        let mut out = Vec3::ZERO;
        for (i, d) in self.axes.iter().enumerate() {
            let (a, n) = d.axis_sign();
            out[a] = if n { -v[i] } else { v[i] };
        }
        out
    }

    /// A world vector in grid axes: the inverse of [`Self::apply`] (exact).
    pub fn apply_inverse(self, v: Vec3) -> Vec3 {
        let mut out = Vec3::ZERO;
        for (i, d) in self.axes.iter().enumerate() {
            let (a, n) = d.axis_sign();
            out[i] = if n { -v[a] } else { v[a] };
        }
        out
    }

    /// The inverse rotation.
    pub fn inverse(self) -> AxisRotation {
        let mut axes = [Direction::PlusX; 3];
        for (i, d) in self.axes.iter().enumerate() {
            let (a, n) = d.axis_sign();
            axes[a] = Direction::from_axis_sign(i, n);
        }
        AxisRotation { axes }
    }

    /// `self` after `first`: a vector turned by `first`, then by `self`.
    pub fn after(self, first: AxisRotation) -> AxisRotation {
        let turn = |d: Direction| {
            let (a, n) = d.axis_sign();
            let t = self.axes[a];
            if n { t.opposite() } else { t }
        };
        AxisRotation { axes: first.axes.map(turn) }
    }

    /// The 3 × 3 matrix (columns: the world directions of the grid axes).
    pub fn matrix(self) -> [[f32; 3]; 3] {
        self.axes.map(|d| d.vector().to_array())
    }

    /// The axis rotation nearest to a rotation given by the world directions of the grid's
    /// x and y axes (unit or not), when each is near an axis — the cosine of its angle to the
    /// axis at least `min_cos` (0.996: within 5°) — `None` otherwise (or when they round to
    /// the same axis).
    pub fn snap(x: Vec3, y: Vec3, min_cos: f32) -> Option<AxisRotation> {
        let near = |v: Vec3| -> Option<Direction> {
            let len = v.length();
            if !(len.is_finite() && len > 0.0) {
                return None;
            }
            let u = v / len;
            // The axis it is nearest; its component is the cosine of the angle to it.
            let a = (0..3).fold(0, |b, c| if u[c].abs() > u[b].abs() { c } else { b });
            (u[a].abs() >= min_cos).then(|| Direction::from_axis_sign(a, u[a] < 0.0))
        };
        Self::from_axes(near(x)?, near(y)?)
    }
}

/// Where a grid sits: its own metres to world metres are `rotation` then `translation_m`.
/// Absent on a grid, the grid sits at the origin unrotated (grid and world metres are one).
#[derive(bevy_ecs::component::Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct GridPlacement {
    /// Where the grid's origin is, world metres.
    pub translation_m: Vec3,
    /// How its axes lie in the world.
    pub rotation: AxisRotation,
}

impl GridPlacement {
    /// Whether it leaves grid metres as they are.
    pub fn is_identity(&self) -> bool {
        self.rotation.is_identity() && self.translation_m == Vec3::ZERO
    }

    /// A point in the grid's metres, in world metres.
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        self.rotation.apply(p) + self.translation_m
    }

    /// A point in world metres, in the grid's metres.
    pub fn to_grid(&self, p: Vec3) -> Vec3 {
        self.rotation.apply_inverse(p - self.translation_m)
    }

    /// A direction (velocity, normal) in the grid's axes, in world axes.
    pub fn direction_to_world(&self, v: Vec3) -> Vec3 {
        self.rotation.apply(v)
    }

    /// A direction in world axes, in the grid's axes.
    pub fn direction_to_grid(&self, v: Vec3) -> Vec3 {
        self.rotation.apply_inverse(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_24_rotations_and_none_is_a_mirror() {
        let all = AxisRotation::all();
        assert_eq!(all.len(), 24);
        let mut sorted = all.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 24, "all different");
        for r in all {
            let m = r.matrix();
            // det of the columns: x · (y × z) must be +1.
            let (x, y, z) = (Vec3::from(m[0]), Vec3::from(m[1]), Vec3::from(m[2]));
            assert_eq!(x.dot(y.cross(z)), 1.0, "{r:?}");
        }
    }

    #[test]
    fn a_quarter_turn_about_z_takes_x_to_y() {
        // Grid x along world +y, grid y along world −x: a quarter turn anticlockwise about z.
        let r = AxisRotation::from_axes(Direction::PlusY, Direction::MinusX).unwrap();
        assert_eq!(r.z(), Direction::PlusZ);
        assert_eq!(r.apply(Vec3::new(1.0, 2.0, 3.0)), Vec3::new(-2.0, 1.0, 3.0));
        assert_eq!(r.apply_inverse(Vec3::new(-2.0, 1.0, 3.0)), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(r.inverse().apply(Vec3::new(-2.0, 1.0, 3.0)), Vec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn parallel_axes_are_no_rotation() {
        assert_eq!(AxisRotation::from_axes(Direction::PlusX, Direction::MinusX), None);
    }

    #[test]
    fn composing_and_inverting_round_trip() {
        let v = Vec3::new(1.5, -2.25, 4.0);
        for a in AxisRotation::all() {
            assert_eq!(a.after(a.inverse()), AxisRotation::IDENTITY);
            for b in AxisRotation::all() {
                assert_eq!(a.after(b).apply(v), a.apply(b.apply(v)));
            }
        }
    }

    #[test]
    fn a_placement_takes_grid_points_to_the_world_and_back() {
        let p = GridPlacement {
            translation_m: Vec3::new(10.0, 0.0, -5.0),
            rotation: AxisRotation::from_axes(Direction::PlusY, Direction::MinusX).unwrap(),
        };
        // (1, 2, 3) turned: (−2, 1, 3); moved: (8, 1, −2).
        assert_eq!(p.to_world(Vec3::new(1.0, 2.0, 3.0)), Vec3::new(8.0, 1.0, -2.0));
        assert_eq!(p.to_grid(Vec3::new(8.0, 1.0, -2.0)), Vec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn snapping_takes_the_nearest_axes_within_the_tolerance() {
        // cos 5° ≈ 0.9962.
        let r =
            AxisRotation::snap(Vec3::new(0.01, 0.9999, 0.0), Vec3::new(-1.0, 0.0, 0.02), 0.9962);
        assert_eq!(r, AxisRotation::from_axes(Direction::PlusY, Direction::MinusX));
        // 45° off an axis (cos 0.707): no axis rotation is near.
        assert_eq!(AxisRotation::snap(Vec3::new(1.0, 1.0, 0.0), Vec3::Z, 0.9962), None);
    }
}
