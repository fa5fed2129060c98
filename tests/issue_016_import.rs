//! Importing Space Engineers blueprints (issue 16): the game's y-up axes become dentlab's z-up
//! ones by a rotation (an asymmetric ship keeps its handedness), Large cubes become 2.5 m
//! blocks and Small 0.5 m, grids are placed where the blueprint puts them (rotations snapped
//! to the 24 axis ones, others reported), multi-cube blocks become their cubes turned by
//! their orientation, unknown subtypes the fallback kind, overlaps keep the first block, and
//! the report counts all of it. Every expected value is written out by hand.

use dentlab::import::{ImportedShip, SubtypeCount, import_file};
use dentlab::scenario::{BlockSpec, GridSpec, PlacementSpec};
use dentlab_components::Direction;
use dentlab_components::config::SimulationConfiguration;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blueprints").join(name)
}

fn import(name: &str) -> ImportedShip {
    import_file(&fixture(name), None, &SimulationConfiguration::standard(), 0)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Each block of a grid as (kind, size in metres, minimum cell), in order.
fn blocks(g: &GridSpec) -> Vec<(String, f32, (i32, i32, i32))> {
    g.blocks
        .iter()
        .map(|b| match b {
            BlockSpec::Block { kind, size, at } => (kind.clone(), size.metres(), *at),
            other => panic!("an import makes single blocks, not {other:?}"),
        })
        .collect()
}

fn b(kind: &str, size: f32, at: (i32, i32, i32)) -> (String, f32, (i32, i32, i32)) {
    (kind.to_string(), size, at)
}

#[test]
fn an_l_of_blocks_is_rotated_into_dentlab_axes_never_mirrored() {
    let ship = import("l_shape.sbc");
    assert_eq!(ship.grids.len(), 1);
    // Game cube (x, y, z) → dentlab cube (x, −z − 1, y), times 10 cells (2.5 m):
    //   (0, 0, 0) → (0, −1, 0) → cells (0, −10, 0)
    //   (1, 0, 0) → (1, −1, 0) → (10, −10, 0)      the game's right stays +x
    //   (0, 1, 0) → (0, −1, 1) → (0, −10, 10)      the game's up becomes +z
    //   (0, 0, −1) → (0, 0, 0) → (0, 0, 0)         the game's forward becomes +y
    // A mirror (say y not negated) would put the forward block at y −20, behind.
    assert_eq!(
        blocks(&ship.grids[0]),
        vec![
            b("light_armor", 2.5, (0, -10, 0)),
            b("light_armor", 2.5, (10, -10, 0)),
            b("light_armor", 2.5, (0, -10, 10)),
            b("heavy_armor", 2.5, (0, 0, 0)),
        ]
    );
    // Handedness: right × forward = up in both; here (1,0,0) × (0,1,0) = (0,0,1), the
    // directions from the corner block (0,−1,0) to its three neighbours.
    assert_eq!(ship.grids[0].placement, None);
    let r = &ship.report;
    assert_eq!((r.blocks_read, r.blocks_imported, r.cubes), (4, 4, 4));
    // x 0..2 cubes, y −1..1, z 0..2: 0..5 m, −2.5..2.5 m, 0..5 m.
    assert_eq!(r.bounds_m, Some(([0.0, -2.5, 0.0], [5.0, 2.5, 5.0])));
    // Only standard kinds used: the configuration gains none.
    assert!(r.kinds_added.is_empty());
    assert_eq!(ship.config, SimulationConfiguration::standard());
}

#[test]
fn a_small_grid_makes_half_metre_blocks_and_a_slope_is_an_approximated_cube() {
    let ship = import("small_grid.sbc");
    // (1, 2, 3) → (1, −4, 2) → ×2 cells: (2, −8, 4); the slope (0, 0, 0) → (0, −1, 0) → (0, −2, 0).
    assert_eq!(
        blocks(&ship.grids[0]),
        vec![b("light_armor", 0.5, (2, -8, 4)), b("light_armor", 0.5, (0, -2, 0))]
    );
    assert_eq!(
        ship.report.approximated,
        vec![SubtypeCount { subtype: "SmallBlockArmorSlope".into(), blocks: 1 }]
    );
    assert!(ship.report.to_string().contains("1 × SmallBlockArmorSlope"));
}

#[test]
fn two_grids_sit_where_the_blueprint_puts_them_relative_to_the_first() {
    let ship = import("two_grids.sbc");
    assert_eq!(ship.grids.len(), 2);
    assert_eq!((ship.grids[0].id, ship.grids[1].id), (0, 1));
    // The first grid defines the world: no placement.
    assert_eq!(ship.grids[0].placement, None);
    // The second: 5 m along the game's x from the first (dentlab (5, 0, 0)); its forward is
    // the game's +x and up +y, so its right is forward × up = (0, 0, 1) (game), dentlab
    // (0, −1, 0): its x axis is MinusY; its forward (game +x) is dentlab +x: its y axis is
    // PlusX. Translation = (5, 0, 0) + the first grid's half cube (1.25, −1.25, 1.25) − the
    // rotated half cube of the small grid: R(0.25, −0.25, 0.25) = 0.25·(0,−1,0) −
    // 0.25·(1,0,0) + 0.25·(0,0,1) = (−0.25, −0.25, 0.25); (6.25 + 0.25, −1.25 + 0.25,
    // 1.25 − 0.25) = (6.5, −1.0, 1.0).
    assert_eq!(
        ship.grids[1].placement,
        Some(PlacementSpec { at: (6.5, -1.0, 1.0), x: Direction::MinusY, y: Direction::PlusX })
    );
    assert_eq!(blocks(&ship.grids[1]), vec![b("light_armor", 0.5, (0, -2, 0))]);
    assert!(ship.report.grids.iter().all(|g| g.snapped));
    // The small cube's centre: local (0.25, −0.25, 0.25) → world (−0.25, −0.25, 0.25) +
    // (6.5, −1, 1) = (6.25, −1.25, 1.25) = the first grid's cube centre (1.25, −1.25, 1.25)
    // plus 5 m along x, as in the game.
    let p = ship.grids[1].placement.unwrap().placement().unwrap();
    assert_eq!(p.to_world(glam::Vec3::new(0.25, -0.25, 0.25)), glam::Vec3::new(6.25, -1.25, 1.25));
}

#[test]
fn a_grid_turned_off_the_axes_is_placed_unrotated_and_reported() {
    let ship = import("skewed.sbc");
    // Forward (0.5, 0, −0.866): 30° about up, not within 5° of an axis.
    assert!(ship.report.grids[0].snapped);
    assert!(!ship.report.grids[1].snapped);
    // Unrotated at (10, 0, 0) + (1.25, −1.25, 1.25) − (1.25, −1.25, 1.25) = (10, 0, 0).
    assert_eq!(
        ship.grids[1].placement,
        Some(PlacementSpec { at: (10.0, 0.0, 0.0), x: Direction::PlusX, y: Direction::PlusY })
    );
    assert!(ship.report.to_string().contains("not within 5° of an axis rotation"));
}

#[test]
fn a_multi_cube_block_becomes_its_cubes_turned_by_its_orientation() {
    let ship = import("multi_cube.sbc");
    // LargeBlockSmallThrust is (1, 1, 2) cubes in the default map.
    // 1. Forward/Up: footprint (1, 1, 2) from (0,0,0): game cubes (0,0,0), (0,0,1) →
    //    dentlab (0,−1,0), (0,−2,0) → cells (0,−10,0), (0,−20,0).
    // 2. Forward=Up, Up=Backward: its z (−forward) is the game's −y, its y (up) the game's
    //    +z: footprint (1, 2, 1) from (3,0,0): (3,0,0), (3,1,0) → (3,−1,0), (3,−1,1) →
    //    (30,−10,0), (30,−10,10).
    // 3. Forward=Left, Up=Up: its z along the game's x: footprint (2, 1, 1) from (6,0,0):
    //    (6,0,0), (7,0,0) → (6,−1,0), (7,−1,0) → (60,−10,0), (70,−10,0).
    assert_eq!(
        blocks(&ship.grids[0]),
        vec![
            b("rigid", 2.5, (0, -10, 0)),
            b("rigid", 2.5, (0, -20, 0)),
            b("rigid", 2.5, (30, -10, 0)),
            b("rigid", 2.5, (30, -10, 10)),
            b("rigid", 2.5, (60, -10, 0)),
            b("rigid", 2.5, (70, -10, 0)),
        ]
    );
    let r = &ship.report;
    assert_eq!((r.blocks_read, r.blocks_imported, r.cubes), (3, 3, 6));
    assert_eq!(r.split.len(), 1);
    assert_eq!(
        (r.split[0].subtype.as_str(), r.split[0].blocks, r.split[0].cubes_each),
        ("LargeBlockSmallThrust", 3, 2)
    );
    // The rigid kind came from the map, at 2.5 m only (no small block used it).
    assert_eq!(r.kinds_added, vec!["rigid (2.5 m)".to_string()]);
    let rigid = ship.config.block_kind("rigid", dentlab_components::BlockSize::TwoAndHalf).unwrap();
    assert_eq!(ship.config.block(rigid).effective_multiplier(), 0.0);
}

#[test]
fn unknown_subtypes_become_one_cube_of_the_fallback_kind_and_are_counted() {
    let ship = import("unknown.sbc");
    assert_eq!(
        blocks(&ship.grids[0]),
        vec![
            b("unknown", 2.5, (0, -10, 0)),
            b("unknown", 2.5, (10, -10, 0)),
            // A battery is known: the rigid kind.
            b("rigid", 2.5, (20, -10, 0)),
        ]
    );
    assert_eq!(
        ship.report.unknown,
        vec![SubtypeCount { subtype: "ModdedFancyBlock".into(), blocks: 2 }]
    );
}

#[test]
fn overlapping_blocks_keep_the_first_in_the_file_and_drop_the_later() {
    let ship = import("overlap.sbc");
    // The armour cube at (0,0,0) first; the thruster from (0,0,−1) covers (0,0,−1) and
    // (0,0,0): dropped whole; the second cube at (0,0,0): dropped; the cube at (0,0,1) stays.
    assert_eq!(
        blocks(&ship.grids[0]),
        vec![b("light_armor", 2.5, (0, -10, 0)), b("light_armor", 2.5, (0, -20, 0))]
    );
    let r = &ship.report;
    assert_eq!((r.blocks_read, r.blocks_imported), (4, 2));
    assert_eq!(
        r.overlaps,
        vec![
            SubtypeCount { subtype: "LargeBlockArmorBlock".into(), blocks: 1 },
            SubtypeCount { subtype: "LargeBlockSmallThrust".into(), blocks: 1 },
        ]
    );
    assert!(r.to_string().contains("the first block in the file kept"));
}

#[test]
fn absent_min_orientation_subtype_and_grid_size_take_the_games_defaults() {
    let ship = import("defaults.sbc");
    // No GridSizeEnum: Large. No Min: (0,0,0) → cells (0,−10,0); no subtype: the fallback.
    assert_eq!(
        blocks(&ship.grids[0]),
        vec![b("unknown", 2.5, (0, -10, 0)), b("light_armor", 2.5, (10, -10, 0))]
    );
    assert_eq!(ship.report.display_name, "Tom & Jerry's <ship>");
    assert_eq!(ship.report.unknown, vec![SubtypeCount { subtype: "(none)".into(), blocks: 1 }]);
}

#[test]
fn first_id_numbers_the_grids_from_it() {
    let ship =
        import_file(&fixture("two_grids.sbc"), None, &SimulationConfiguration::standard(), 7)
            .unwrap();
    assert_eq!(ship.grids.iter().map(|g| g.id).collect::<Vec<_>>(), vec![7, 8]);
}

#[test]
fn a_map_file_replaces_the_default() {
    let dir = std::env::temp_dir().join(format!("dentlab-i16-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("map.ron");
    std::fs::write(
        &map,
        r#"(rules: [(subtype: "LargeBlockArmor*", kind: "heavy_armor")], fallback: "light_armor")"#,
    )
    .unwrap();
    let ship =
        import_file(&fixture("l_shape.sbc"), Some(&map), &SimulationConfiguration::standard(), 0)
            .unwrap();
    let kinds: Vec<String> = blocks(&ship.grids[0]).into_iter().map(|b| b.0).collect();
    // The three light cubes match the rule; LargeHeavyBlockArmorBlock does not: the fallback.
    assert_eq!(kinds, vec!["heavy_armor", "heavy_armor", "heavy_armor", "light_armor"]);
    assert_eq!(ship.report.unknown.len(), 1);
    std::fs::remove_dir_all(&dir).ok();
}
