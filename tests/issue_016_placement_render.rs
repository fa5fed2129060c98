//! The renderer draws every grid where its placement puts it: two slabs, the second turned a
//! quarter about z and moved 10 m along x, each seen at its own place (and nothing where the
//! second would be unturned); a grid placed at the identity draws the same bytes as one without
//! a placement; the framing box is the placed one.
//!
//! Render tests: they skip loudly without a wgpu adapter (`DENTLAB_REQUIRE_ADAPTER=1` makes
//! that a failure).

mod render_support;

use dentlab::render::renderer::world_bounds_m;
use dentlab::render::{Camera, View, gpu_or_skip};
use dentlab::sandbox::view::project;
use glam::{Vec2, Vec3};
use render_support::*;

/// Grid 0: a 4 × 2 × 1 m slab of 1 m blocks at the origin (x 0..4, y 0..2). Grid 1: the same
/// slab with `placement`.
fn two(placement: &str) -> String {
    format!(
        r#"(name: "two slabs", seed: 1,
            grids: [
                (id: 0, blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (4, 2, 1))]),
                (id: 1, {placement} blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (4, 2, 1))]),
            ],
            ticks: 1)"#
    )
}

/// Grid 1 turned (its x along world +y, its y along −x) and moved to (10, 0, 0): its slab's
/// grid box 0..4 × 0..2 × 0..1 lies at world x 8..10, y 0..4, z 0..1.
const TURNED: &str = "placement: (at: (10.0, 0.0, 0.0), x: PlusY, y: MinusX),";

const SIZE: (u32, u32) = (320, 240);

fn camera() -> Camera {
    Camera { eye: Vec3::new(5.0, -6.0, 25.0), target: Vec3::new(5.0, 2.0, 0.0), fov_deg: 45.0 }
}

#[test]
fn two_placed_grids_are_drawn_where_they_sit() {
    let Some(gpu) = gpu_or_skip("two_placed_grids_are_drawn_where_they_sit") else { return };
    let (mut built, config) = scene(&two(TURNED));
    let mut r = renderer(gpu, &config);
    let cam = camera();
    let img = shot(&mut r, &mut built, &cam, View::Shaded, SIZE);
    let size = Vec2::new(SIZE.0 as f32, SIZE.1 as f32);
    let at = |p: Vec3| {
        let q = project(&cam, p, size).expect("in front");
        *img.get_pixel(q.x as u32, q.y as u32)
    };
    let bg = image::Rgba(background());
    let is_bg = |p: Vec3| diff(&at(p), &bg) <= 2;
    // Tops (z = 1) in the middle of each slab, and places where nothing is.
    let drawn = [
        ("grid 0", Vec3::new(2.0, 1.0, 1.0)),
        ("grid 1, turned: its long side along y", Vec3::new(9.0, 3.5, 1.0)),
        ("grid 1 near its origin", Vec3::new(9.5, 0.5, 1.0)),
    ];
    let empty = [
        ("between the two", Vec3::new(6.0, 1.0, 1.0)),
        ("where grid 1 would lie unturned", Vec3::new(12.5, 1.0, 1.0)),
        ("grid 0 would not reach y 3.5", Vec3::new(2.0, 3.5, 1.0)),
    ];
    for (what, p) in drawn {
        assert!(!is_bg(p), "{what}: background at {p} ({:?})", keep(&img, "placed.png"));
    }
    for (what, p) in empty {
        assert!(is_bg(p), "{what}: drawn at {p} ({:?})", keep(&img, "placed.png"));
    }
}

#[test]
fn a_grid_placed_at_the_identity_draws_the_same_bytes_as_one_without() {
    let Some(gpu) =
        gpu_or_skip("a_grid_placed_at_the_identity_draws_the_same_bytes_as_one_without")
    else {
        return;
    };
    let cam = camera();
    let (mut a, config) = scene(&two(""));
    let (mut b, _) = scene(&two("placement: (at: (0.0, 0.0, 0.0), x: PlusX, y: PlusY),"));
    let mut r = renderer(gpu, &config);
    let pa = shot(&mut r, &mut a, &cam, View::Shaded, SIZE);
    r.forget();
    let pb = shot(&mut r, &mut b, &cam, View::Shaded, SIZE);
    assert!(pa == pb, "the identity placement changed the picture");
}

#[test]
fn the_framing_box_is_the_placed_grids_box() {
    let (mut built, _) = scene(&two(TURNED));
    // Grid 0: 0..4 × 0..2 × 0..1; grid 1 placed: 8..10 × 0..4 × 0..1.
    assert_eq!(world_bounds_m(&mut built.sim.world), Some((Vec3::ZERO, Vec3::new(10.0, 4.0, 1.0))));
}
