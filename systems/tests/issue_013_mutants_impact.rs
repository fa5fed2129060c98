//! Issue 13, mutation testing: light impacts (systems/src/impact.rs). With the simulation
//! crates' tests alone, a mutant could look for the struck block too deep under the surface
//! (missing a 0.25 m plate) or report the later of two equally near contact cells, unseen.

use bevy_ecs::entity::Entity;
use dentlab_systems::impact::{ImpactStats, contact};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

fn one_plate() -> (Simulation, Entity) {
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, "light_armor", BlockSize::Quarter, IVec3::ZERO).unwrap();
    (sim, g)
}

#[test]
fn an_impact_on_a_quarter_metre_plate_finds_the_plate_just_under_its_surface() {
    // The plate is cell (0, 0, 0): 0..0.25 m on each axis. An impact on its top face (z =
    // 0.25 m, normal +z) looks for the block half a cell (0.125 m) inside: z = 0.125 m, the
    // plate. Impulse halfway between the cosmetic band's ends: a cosmetic dent.
    let (mut sim, _) = one_plate();
    let s = sim.world.resource::<SimulationConfiguration>().grid_impact_damage_settings.clone();
    let j = 0.5 * (s.min_cosmetic_deformation_impulse + s.max_cosmetic_deformation_impulse);
    sim.push_event(Impact {
        grid: GridId(0),
        point_m: Vec3::new(0.125, 0.125, 0.25),
        normal: Vec3::Z,
        impulse: j,
    });
    sim.step();
    let stats = *sim.world.resource::<ImpactStats>();
    assert_eq!((stats.ignored, stats.cosmetic, stats.damaging), (0, 1, 0), "{stats:?}");
}

#[test]
fn of_two_equally_near_contact_cells_the_first_in_z_y_x_order_is_reported() {
    // Cells (0, 0, 0) (x 0..0.25 m) and (2, 0, 0) (x 0.5..0.75 m); a sphere centred at
    // x = 0.375 m is 0.125 m from both (exact in f32). The contact is on cell (0, 0, 0)'s
    // +x face: the point (0.25, 0.125, 0.125).
    let (mut sim, g) = one_plate();
    sim.place(g, "light_armor", BlockSize::Quarter, IVec3::new(2, 0, 0)).unwrap();
    let (point, _) = contact(sim.grid(g), Vec3::new(0.375, 0.125, 0.125), 0.2).expect("contact");
    assert_eq!(point, Vec3::new(0.25, 0.125, 0.125));
}
