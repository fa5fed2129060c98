//! Events in world metres (`world: true`) on placed grids: a world explosion becomes one
//! explosion per grid whose placed block box comes within its radius, in grid-id order, each
//! centred at the point in that grid's metres, and dents every grid it reaches (and only
//! those); a world impact, shot or throw names its grid and is turned into that grid's metres.

use dentlab::scenario::{build_simulation, parse_scenario};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};
use std::path::Path;

/// Grid 0: one 1 m light-armour block at the origin (0..1 m). Grid 1: the same block, turned a
/// quarter about z (its x along world +y, its y along world −x) and moved to (10, 0, 0): its
/// grid box 0..1 m lies at world x 9..10, y 0..1, z 0..1.
fn two_grids(events: &str) -> String {
    format!(
        r#"(
    name: "two placed grids",
    grids: [
        (id: 0, blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
        (id: 1, placement: (at: (10.0, 0.0, 0.0), x: PlusY, y: MinusX),
            blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
    ],
    ticks: 2,
    events: [{events}],
)"#
    )
}

/// A world explosion at `at` of radius `r`: no damage (no block is destroyed), intensity 0.1,
/// linear falloff.
fn blast(at: (f32, f32, f32), r: f32) -> String {
    format!(
        "(tick: 0, event: Explosion(world: true, at: ({:?}, {:?}, {:?}), kind: \"warhead\", \
         radius_m: {r:?}, damage: 0.0, deformation_intensity: 0.1, falloff: Linear))",
        at.0, at.1, at.2
    )
}

fn built(text: &str) -> dentlab::scenario::BuiltScenario {
    let loaded = parse_scenario(Path::new("two.ron"), text).unwrap();
    build_simulation(&loaded, None).unwrap()
}

/// The offset of bone `b` of grid `grid`.
fn bone(sim: &mut Simulation, grid: u32, b: IVec3) -> Vec3 {
    let w = &mut sim.world;
    let mut q = w.query::<(&GridId, &BoneStorage)>();
    q.iter(w).find(|(id, _)| id.0 == grid).map(|(_, s)| s.get(b)).unwrap()
}

fn moved_bones(sim: &mut Simulation, grid: u32) -> usize {
    let w = &mut sim.world;
    let mut q = w.query::<(&GridId, &BoneStorage)>();
    let (_, s) = q.iter(w).find(|(id, _)| id.0 == grid).unwrap();
    s.iter_nonzero().count()
}

#[test]
fn a_world_explosion_between_two_grids_is_one_explosion_in_each_grids_metres() {
    let b = built(&two_grids(&blast((5.0, 0.5, 0.5), 6.0)));
    // Both boxes are 4 m from (5, 0.5, 0.5): grid 0's x = 1 face, grid 1's x = 9 face.
    // Grid 1's centre: (5, 0.5, 0.5) − (10, 0, 0) = (−5, 0.5, 0.5) in world axes; its x axis
    // is world +y (0.5), its y axis world −x (5), its z world z (0.5): (0.5, 5, 0.5).
    let centres: Vec<(u32, Vec3)> = b
        .timeline
        .iter()
        .map(|(tick, e)| match e {
            SimEvent::Explosion(x) => {
                assert_eq!(*tick, 0);
                assert_eq!((x.radius_m, x.damage, x.deformation_intensity), (6.0, 0.0, 0.1));
                (x.grid.0, x.centre_m)
            }
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(centres, vec![(0, Vec3::new(5.0, 0.5, 0.5)), (1, Vec3::new(0.5, 5.0, 0.5))]);
}

#[test]
fn a_blast_between_two_grids_dents_both_by_the_rule() {
    let mut b = built(&two_grids(&blast((5.0, 0.5, 0.5), 6.0)));
    b.run(1, |_, _| {});
    // Grid 0's bone (1, 0, 0): d = (1, 0, 0) − (5, 0.5, 0.5) = (−4, −0.5, −0.5), |d| = √16.5 =
    // 4.062019 m; linear falloff 1 − 4.062019 / 6 = 0.322997; pushed S·f·M = 0.1 · 0.322997 ·
    // 1 m = 0.0322997 m along d / |d| = (−0.984732, −0.123091, −0.123091):
    // (−0.0318066, −0.0039758, −0.0039758).
    let want = Vec3::new(-0.0318066, -0.0039758, -0.0039758);
    let got = bone(&mut b.sim, 0, IVec3::new(1, 0, 0));
    assert!((got - want).length() < 2e-6, "{got}");
    // Grid 1's bone (0, 1, 0) sits at world (10 − 1, 0, 0) = (9, 0, 0): the mirror of grid 0's
    // bone (1, 0, 0) across x = 5. Its world push is (+0.0318066, −0.0039758, −0.0039758);
    // in grid 1's axes (x = world y, y = −world x): (−0.0039758, −0.0318066, −0.0039758).
    let want = Vec3::new(-0.0039758, -0.0318066, -0.0039758);
    let got = bone(&mut b.sim, 1, IVec3::new(0, 1, 0));
    assert!((got - want).length() < 2e-6, "{got}");
    // All 8 bones of each block are within 6 m of the centre: every one moved.
    assert_eq!((moved_bones(&mut b.sim, 0), moved_bones(&mut b.sim, 1)), (8, 8));
}

#[test]
fn a_blast_out_of_reach_of_the_second_grid_dents_only_the_first() {
    // At (3, 0.5, 0.5), radius 4: grid 0's box is 2 m away, grid 1's (x = 9) 6 m.
    let mut b = built(&two_grids(&blast((3.0, 0.5, 0.5), 4.0)));
    assert_eq!(b.timeline.len(), 1, "{:?}", b.timeline);
    b.run(1, |_, _| {});
    assert!(moved_bones(&mut b.sim, 0) > 0);
    assert_eq!(moved_bones(&mut b.sim, 1), 0);
}

#[test]
fn a_blast_reaching_no_grid_makes_no_event() {
    let b = built(&two_grids(&blast((5.0, 50.0, 0.5), 6.0)));
    assert!(b.timeline.is_empty(), "{:?}", b.timeline);
}

#[test]
fn a_world_explosion_on_unplaced_grids_is_the_grid_explosion() {
    // Grid 0 is unplaced: the world event reaching only it is the scenario's grid event.
    let world = built(&two_grids(&blast((3.0, 0.5, 0.5), 4.0)));
    let local = built(&two_grids(
        "(tick: 0, event: Explosion(at: (3.0, 0.5, 0.5), kind: \"warhead\", radius_m: 4.0, \
         damage: 0.0, deformation_intensity: 0.1, falloff: Linear))",
    ));
    assert_eq!(world.timeline, local.timeline);
}

#[test]
fn a_world_impact_shot_and_throw_are_turned_into_their_grids_metres() {
    // On grid 1: the world point (9.5, 0.25, 1.0) is (−0.5, 0.25, 1.0) from its origin, in its
    // axes (x = world y, y = −world x, z): (0.25, 0.5, 1.0). The world normal +z stays +z; the
    // world direction −x is grid +y; the world velocity (0, 3, −4) is grid (3, 0, −4).
    let b = built(&two_grids(
        "(tick: 0, event: Impact(world: true, grid: 1, at: (9.5, 0.25, 1.0), \
         normal: (0.0, 0.0, 1.0), impulse: 500.0)),
         (tick: 0, event: Fire(world: true, grid: 1, from: (12.0, 0.5, 0.5), \
         direction: (-1.0, 0.0, 0.0), kind: \"small_caliber\")),
         (tick: 0, event: Throw(world: true, grid: 1, from: (9.5, -3.0, 5.0), \
         velocity: (0.0, 3.0, -4.0), mass_kg: 10.0, radius_m: 0.2))",
    ));
    let mut it = b.timeline.iter().map(|(_, e)| e);
    match it.next() {
        Some(SimEvent::Impact(i)) => {
            assert_eq!(
                (i.grid, i.point_m, i.normal),
                (GridId(1), Vec3::new(0.25, 0.5, 1.0), Vec3::Z)
            )
        }
        other => panic!("{other:?}"),
    }
    match it.next() {
        // (12, 0.5, 0.5) − (10, 0, 0) = (2, 0.5, 0.5): grid (0.5, −2, 0.5).
        Some(SimEvent::FireProjectile(f)) => assert_eq!(
            (f.grid, f.origin_m, f.direction),
            (GridId(1), Vec3::new(0.5, -2.0, 0.5), Vec3::Y)
        ),
        other => panic!("{other:?}"),
    }
    match it.next() {
        // (9.5, −3, 5) − (10, 0, 0) = (−0.5, −3, 5): grid (−3, 0.5, 5).
        Some(SimEvent::ThrowImpactor(t)) => assert_eq!(
            (t.grid, t.origin_m, t.velocity_mps),
            (GridId(1), Vec3::new(-3.0, 0.5, 5.0), Vec3::new(3.0, 0.0, -4.0))
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn world_false_is_not_written_and_world_true_round_trips() {
    use dentlab::scenario::ScenarioEvent;
    let text = two_grids(&blast((5.0, 0.5, 0.5), 6.0));
    let loaded = parse_scenario(Path::new("two.ron"), &text).unwrap();
    let e = &loaded.scenario.events[0].event;
    assert!(matches!(e, ScenarioEvent::Explosion { world: true, .. }), "{e:?}");
    let written = ron::to_string(e).unwrap();
    assert!(written.contains("world:true"), "{written}");
    let local = ScenarioEvent::Impact {
        grid: 0,
        at: (0.0, 0.0, 0.0),
        normal: (0.0, 0.0, 1.0),
        impulse: 1.0,
        world: false,
    };
    assert!(!ron::to_string(&local).unwrap().contains("world"));
}
