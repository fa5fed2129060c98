//! The sandbox on placed grids: a pick casts the world ray into each grid's own metres and keeps
//! the grid's id and its own cell, point and normal; a click on a rotated, translated grid
//! destroys the block under the cursor; the Explosion tool near two grids dents both (one event
//! per grid, each in its own metres); a journal of a placed session keeps the placement and
//! replays to its hashes.

use dentlab::render::Camera;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::{Tool, ToolAction, ToolParams, act_in};
use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::view::{OrbitCamera, Ray, pick, project};
use dentlab::scenario::parse_scenario;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec2, Vec3};
use std::path::Path;

mod sandbox_support;
use sandbox_support::{click_at, harness};

/// Grid 0: a 1 m block at the origin. Grid 1: nine 1 m blocks (3 × 3 × 1, grid metres
/// 0..3 × 0..3 × 0..1) turned a quarter about z (its x along world +y, its y along world −x)
/// and moved to (20, 5, 0): world x 17..20, y 5..8, z 0..1.
const TWO: &str = r#"(
    name: "placed sandbox",
    grids: [
        (id: 0, blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
        (id: 1, placement: (at: (20.0, 5.0, 0.0), x: PlusY, y: MinusX),
            blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (3, 3, 1))]),
    ],
    ticks: 100,
)"#;

fn session() -> Session {
    Session::new(parse_scenario(Path::new("placed.ron"), TWO).unwrap(), None, None).unwrap()
}

/// The events the Explosion tool makes with radius `radius_m` at `point` of `cell` of `grid`
/// (its top face, the normal up), seen from `eye`.
fn explode(
    s: &mut Session,
    radius_m: f32,
    grid: u32,
    cell: IVec3,
    point: Vec3,
    eye: Vec3,
) -> Vec<SimEvent> {
    let config = s.config().clone();
    let mut p = ToolParams::from_config(&config);
    p.explosion_radius = radius_m;
    let hit = dentlab::sandbox::view::Hit {
        grid: GridId(grid),
        cell,
        point,
        normal: Vec3::Z,
        distance: 10.0,
    };
    match act_in(Tool::Explosion, &p, &hit, eye, &config, &mut s.built.sim.world) {
        ToolAction::Events(events) => events,
        _ => panic!("an explosion"),
    }
}

/// The world point (19.6, 5.6, 1.0) on grid 1's top: (−0.4, 0.6, 1.0) from its origin; in its
/// axes (x = world y, y = −world x, z): (0.6, 0.4, 1.0), in cell (2, 1, 3) (0.25 m cells; the
/// top layer of the 1 m blocks is z cell 3), of the block whose minimum cell is (0, 0, 0).
const TARGET: Vec3 = Vec3::new(19.6, 5.6, 1.0);

#[test]
fn a_pick_on_a_placed_grid_gives_its_own_cell_point_and_normal() {
    let mut s = session();
    // Straight down onto the target from 10 m above.
    let ray = Ray { origin: TARGET + Vec3::new(0.0, 0.0, 10.0), dir: -Vec3::Z };
    let hit = pick(&mut s.built.sim.world, ray).expect("a hit");
    assert_eq!((hit.grid, hit.cell), (GridId(1), IVec3::new(2, 1, 3)));
    assert!((hit.point - Vec3::new(0.6, 0.4, 1.0)).length() < 1e-4, "{}", hit.point);
    assert_eq!(hit.normal, Vec3::Z);
    assert!((hit.distance - 10.0).abs() < 1e-4);
}

#[test]
fn a_click_on_a_rotated_translated_grid_destroys_the_block_under_the_cursor() {
    let mut ui = SandboxUi::new(session(), None);
    ui.tool = Tool::Destroy;
    // From above and a little south of the target: nothing lies between (grid 1's top is at
    // z = 1 and the ray only comes down to it there).
    ui.orbit = OrbitCamera::from_camera(&Camera {
        eye: TARGET + Vec3::new(0.0, -2.0, 10.0),
        target: TARGET,
        fov_deg: 45.0,
    });
    let mut h = harness(ui);
    h.run_steps(2);
    let rect = h.state().layout.pictures[0];
    let size = Vec2::new(rect.width(), rect.height());
    let px = project(&h.state().orbit.camera(), TARGET, size).expect("in front");
    let at = egui::pos2(rect.min.x + px.x, rect.min.y + px.y);
    h.input_mut().events.push(egui::Event::PointerMoved(at));
    h.run_steps(1);
    let hover = h.state().hover.expect("grid 1 under the cursor");
    assert_eq!((hover.grid, hover.cell), (GridId(1), IVec3::new(2, 1, 3)));
    click_at(&mut h, at);
    let s = &mut h.state_mut().session;
    assert_eq!(s.tick(), 1, "the click ran its tick");
    assert!(
        matches!(
            &s.recorded[0].events[..],
            [SimEvent::Block(BlockEvent { grid: GridId(1), cell, action: BlockAction::DestroyByDamage })]
                if *cell == IVec3::new(2, 1, 3)
        ),
        "{:?}",
        s.recorded[0].events
    );
    // The block at minimum cell (0, 0, 0) of grid 1 is gone; its eight neighbours stay.
    let e = s.grid_entity(GridId(1)).unwrap();
    let grid = s.built.sim.world.get::<BlockGrid>(e).unwrap();
    assert!(grid.block_at(IVec3::new(2, 1, 3)).is_none());
    assert!(grid.block_at(IVec3::new(4, 0, 0)).is_some());
}

#[test]
fn the_explosion_tool_between_two_grids_makes_one_explosion_in_each() {
    let mut s = session();
    // A click on grid 0's top at its middle, (0.5, 0.5, 1.0) (no placement: world metres too).
    let (cell, point, eye) =
        (IVec3::new(2, 2, 3), Vec3::new(0.5, 0.5, 1.0), Vec3::new(0.5, 0.5, 11.0));
    let events = explode(&mut s, 10.0, 0, cell, point, eye);
    // Grid 1's box (world x 17..20) is 16.5 m away from (0.5, 0.5, 1): out of a 10 m reach.
    assert_eq!(events.len(), 1, "{events:?}");
    let events = explode(&mut s, 20.0, 0, cell, point, eye);
    // Within 20 m: (0.5, 0.5, 1) − (20, 5, 0) = (−19.5, −4.5, 1) from grid 1's origin; in its
    // axes (−4.5, 19.5, 1).
    let centres: Vec<(GridId, Vec3)> = events
        .iter()
        .map(|e| match e {
            SimEvent::Explosion(x) => (x.grid, x.centre_m),
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(
        centres,
        vec![(GridId(0), Vec3::new(0.5, 0.5, 1.0)), (GridId(1), Vec3::new(-4.5, 19.5, 1.0))]
    );
    s.queue_action(events);
    s.step();
    for g in [0, 1] {
        let e = s.grid_entity(GridId(g)).unwrap();
        let bones = s.built.sim.world.get::<BoneStorage>(e).unwrap();
        assert!(bones.iter_nonzero().count() > 0, "grid {g} dented");
    }
}

#[test]
fn a_journal_of_a_placed_session_keeps_the_placement_and_replays_to_its_hashes() {
    use dentlab::replay::{Ending, Replay, check_replay, replay_scenario_text};
    let mut s = session();
    let events = explode(
        &mut s,
        20.0,
        0,
        IVec3::new(2, 2, 3),
        Vec3::new(0.5, 0.5, 1.0),
        Vec3::new(0.5, 0.5, 11.0),
    );
    s.queue_action(events);
    s.step();
    s.step();
    // What the journal starts with: the scenario, its grid 1 placement written out.
    let text = replay_scenario_text(&s.loaded);
    assert!(text.contains("placement"), "{text}");
    let scenario = parse_scenario(Path::new("journal.ron"), &text).unwrap();
    let g1 = scenario.scenario.grids.iter().find(|g| g.id == 1).unwrap();
    assert_eq!(g1.placement.and_then(|p| p.placement()), {
        let w = &mut s.built.sim.world;
        let e = w
            .query::<(bevy_ecs::entity::Entity, &GridId)>()
            .iter(w)
            .find(|(_, g)| g.0 == 1)
            .unwrap()
            .0;
        w.get::<dentlab_components::GridPlacement>(e).copied()
    });
    // Its ticks (two grid explosions at tick 1) replay to the session's hashes.
    let replay = Replay {
        scenario,
        ticks: s.recorded.clone(),
        version: 2,
        hash_version: dentlab::formats::STATE_HASH_VERSION,
        ending: Ending::Whole,
    };
    assert_eq!(replay.ticks[0].events.len(), 2);
    check_replay(&replay).expect("the journal replays to its hashes");
}

#[test]
fn the_explosion_tools_event_on_the_clicked_placed_grid_is_the_click_point_exactly() {
    let mut s = session();
    // Grid 1's point (0.1, 0.3, 1) is world (20 − 0.3, 5 + 0.1, 1) = (19.7, 5.1, 1): grid 0's
    // box (0..1 m) is √(18.7² + 4.1²) = 19.14 m away, within 25 m.
    // 0.1 m is no binary fraction: through world metres (20 + …) and back it would round.
    let events = explode(
        &mut s,
        25.0,
        1,
        IVec3::new(0, 1, 3),
        Vec3::new(0.1, 0.3, 1.0),
        Vec3::new(19.7, 5.1, 11.0),
    );
    let mine: Vec<Vec3> = events
        .iter()
        .filter_map(|e| match e {
            SimEvent::Explosion(x) if x.grid == GridId(1) => Some(x.centre_m),
            _ => None,
        })
        .collect();
    assert_eq!(mine, vec![Vec3::new(0.1, 0.3, 1.0)]);
    // Both grids, in grid-id order.
    let ids: Vec<u32> = events
        .iter()
        .map(|e| match e {
            SimEvent::Explosion(x) => x.grid.0,
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(ids, vec![0, 1]);
}
