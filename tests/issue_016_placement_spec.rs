//! A grid's placement in a scenario (`placement: (at: …, x: …, y: …)`): parsed, refused with
//! its field path when its axes are not perpendicular or it lies beyond the cells' reach, and
//! put on the grid entity as a `GridPlacement` by `build_simulation`.

use dentlab::scenario::{ScenarioError, build_simulation, parse_scenario};
use dentlab_components::{AxisRotation, Direction, GridId, GridPlacement};
use glam::Vec3;
use std::path::Path;

fn scenario(placement: &str) -> String {
    format!(
        r#"(
    name: "placed",
    grids: [
        (id: 0, blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
        (id: 1, {placement} blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
    ],
    ticks: 1,
)"#
    )
}

fn issues(text: &str) -> Vec<String> {
    match parse_scenario(Path::new("placed.ron"), text) {
        Err(ScenarioError::Invalid { issues, .. }) => {
            issues.iter().map(|i| format!("{}: {}", i.path, i.message)).collect()
        }
        other => panic!("expected field issues, got {other:?}"),
    }
}

#[test]
fn a_placed_grid_gets_its_translation_and_rotation() {
    let text = scenario("placement: (at: (10.0, 0.0, -2.5), x: PlusY, y: MinusX),");
    let loaded = parse_scenario(Path::new("placed.ron"), &text).unwrap();
    let mut built = build_simulation(&loaded, None).unwrap();
    let world = &mut built.sim.world;
    let mut q = world.query::<(&GridId, Option<&GridPlacement>)>();
    let mut placed: Vec<(u32, Option<GridPlacement>)> =
        q.iter(world).map(|(id, p)| (id.0, p.copied())).collect();
    placed.sort_by_key(|(id, _)| *id);
    let turn = AxisRotation::from_axes(Direction::PlusY, Direction::MinusX).unwrap();
    assert_eq!(
        placed,
        vec![
            // No placement written: none on the entity (the grid's metres are the world's).
            (0, None),
            (1, Some(GridPlacement { translation_m: Vec3::new(10.0, 0.0, -2.5), rotation: turn })),
        ]
    );
}

#[test]
fn parallel_axes_are_refused_with_the_field_path() {
    let found = issues(&scenario("placement: (x: PlusZ, y: MinusZ),"));
    assert!(
        found
            .iter()
            .any(|i| i.starts_with("grids[1].placement.y: ") && i.contains("perpendicular")),
        "{found:?}"
    );
}

#[test]
fn a_placement_beyond_the_cells_reach_is_refused() {
    // Cells reach ±2²⁰ × 0.25 m = ±262,144 m.
    let found = issues(&scenario("placement: (at: (0.0, 300000.0, 0.0)),"));
    assert!(found.iter().any(|i| i.starts_with("grids[1].placement.at.1: ")), "{found:?}");
}
