//! A blueprint as a scenario (issue 16): `dentlab import` writes a scenario that loads and
//! runs; a scenario may name a blueprint in `grids` (`Blueprint(file: ..., map: ...,
//! first_id: ...)`, paths relative to the scenario file), expanded into its grids when the
//! scenario loads, with ids in file order from `first_id`; grids written the old way parse as
//! before, and errors in either keep their `line:column` (a blueprint's own errors name the
//! blueprint file and the entry).

use dentlab::scenario::{BlockSpec, ScenarioError, parse_scenario};
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blueprints")
}

/// Parses `text` as if it were a scenario file beside the fixtures.
fn parse(text: &str) -> Result<dentlab::scenario::LoadedScenario, ScenarioError> {
    parse_scenario(&fixtures().join("scenario.ron"), text)
}

#[test]
fn a_blueprint_entry_expands_into_its_grids_with_ids_from_first_id() {
    let loaded = parse(
        r#"(
    name: "mixed",
    grids: [
        (id: 0, blocks: [Block(kind: "light_armor", size: 2.5, at: (100, 0, 0))]),
        Blueprint(file: "two_grids.sbc", first_id: 5),
    ],
    ticks: 1,
)"#,
    )
    .unwrap();
    let g = &loaded.scenario.grids;
    assert_eq!(g.iter().map(|g| g.id).collect::<Vec<_>>(), vec![0, 5, 6]);
    assert!(g.iter().all(|g| g.blueprint.is_none()));
    // two_grids.sbc's second grid, placed as tests/issue_016_import.rs works out by hand.
    assert_eq!(g[2].placement.map(|p| p.at), Some((6.5, -1.0, 1.0)));
    assert_eq!(
        g[1].blocks,
        vec![BlockSpec::Block {
            kind: "light_armor".into(),
            size: dentlab_components::BlockSize::TwoAndHalf,
            at: (0, -10, 0)
        }]
    );
}

#[test]
fn a_blueprint_entry_takes_a_map_relative_to_the_scenario_and_adds_its_kinds() {
    let loaded = parse(
        r#"(name: "thrusters", grids: [Blueprint(file: "multi_cube.sbc", map: "../../../assets/blueprint_map.ron")], ticks: 1)"#,
    )
    .unwrap();
    assert_eq!(loaded.scenario.grids[0].blocks.len(), 6);
    // The default map's rigid kind joined the configuration, after the standard blocks.
    let rigid = loaded.config.block_kind("rigid", dentlab_components::BlockSize::TwoAndHalf);
    assert_eq!(
        rigid.map(|k| k.0 as usize),
        Some(dentlab_components::default_block_definitions().len())
    );
}

#[test]
fn a_blueprints_own_error_names_the_blueprint_file_and_the_entry() {
    match parse(r#"(name: "bad", grids: [Blueprint(file: "bad_min_missing.sbc")], ticks: 1)"#) {
        Err(ScenarioError::Syntax { path, line, column, message }) => {
            assert!(path.ends_with("bad_min_missing.sbc"));
            assert_eq!((line, column), (8, 3));
            assert!(message.contains("the Blueprint of grids[0]"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_blueprint_file_is_an_io_error_naming_the_entry() {
    match parse(r#"(name: "bad", grids: [Blueprint(file: "no_such.sbc")], ticks: 1)"#) {
        Err(ScenarioError::Io { path, message }) => {
            assert!(path.ends_with("no_such.sbc"));
            assert!(message.contains("the Blueprint of grids[0]"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_grids_fields_and_a_blueprints_do_not_mix_and_the_error_has_its_line_and_column() {
    let text = "(\n    name: \"mixed\",\n    grids: [Blueprint(file: \"l_shape.sbc\", blocks: [])],\n    ticks: 1,\n)";
    match parse(text) {
        Err(ScenarioError::Syntax { line, column, message, .. }) => {
            // Line 3; `blocks` starts at column 44.
            assert_eq!(line, 3);
            assert!(column >= 44, "column {column}");
            assert!(message.contains("blocks"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn grids_written_the_old_way_parse_as_before_and_their_errors_keep_line_and_column() {
    let ok = parse(
        r#"(name: "ok", grids: [(id: 3, placement: (at: (1.0, 0.0, 0.0), x: PlusY, y: MinusX), blocks: [])], ticks: 1)"#,
    )
    .unwrap();
    assert_eq!(ok.scenario.grids[0].id, 3);
    assert!(ok.scenario.grids[0].placement.is_some());
    // An unknown field of a grid: line 2, where the field is.
    match parse("(name: \"x\", ticks: 1,\n  grids: [(id: 0, blokcs: [])])") {
        Err(ScenarioError::Syntax { line, message, .. }) => {
            assert_eq!(line, 2);
            assert!(message.contains("blokcs"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // A grid without blocks.
    assert!(matches!(
        parse("(name: \"x\", ticks: 1, grids: [(id: 0)])"),
        Err(ScenarioError::Syntax { .. })
    ));
    // A wrong value inside a block keeps its position (line 3).
    match parse(
        "(name: \"x\", ticks: 1, grids: [(id: 0, blocks: [\n\n  Block(kind: \"light_armor\", size: 0.3, at: (0, 0, 0))])])",
    ) {
        Err(ScenarioError::Syntax { line, .. }) => assert_eq!(line, 3),
        other => panic!("{other:?}"),
    }
}

#[test]
fn dentlab_import_writes_a_scenario_that_runs_and_says_where_it_came_from() {
    let dir = std::env::temp_dir().join(format!("dentlab-i16-scn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("thrusters.ron");
    let o = Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .arg("import")
        .arg(fixtures().join("multi_cube.sbc"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("3 read, 3 imported as 6 dentlab blocks"), "{stdout}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("// Written by `dentlab import`"));
    assert!(text.contains("multi_cube.sbc") && text.contains("2 cubes each"));
    let run = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&out).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_of_a_blueprint_scenario_records_a_replay_that_reproduces_without_the_blueprint() {
    let dir = std::env::temp_dir().join(format!("dentlab-i16-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let replay = dir.join("corvette.replay");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/imported_corvette.ron");
    let rec = Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .arg("run")
        .arg(&scenario)
        .arg("--record")
        .arg(&replay)
        .output()
        .unwrap();
    assert!(rec.status.success(), "{}", String::from_utf8_lossy(&rec.stderr));
    // The replay carries the expanded grids and the added kinds inline: it plays from
    // anywhere, the blueprint not beside it.
    let text = std::fs::read_to_string(&replay).unwrap();
    assert!(!text.contains("Blueprint("));
    let play =
        Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&replay).output().unwrap();
    let out = String::from_utf8_lossy(&play.stdout);
    assert!(play.status.success() && out.contains("reproduces every recorded hash"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_blueprint_loads_as_a_scenario_with_its_report_for_the_sandbox() {
    let (loaded, report) =
        dentlab::import::load_blueprint_scenario(&fixtures().join("two_grids.sbc"), None).unwrap();
    assert_eq!(loaded.scenario.grids.len(), 2);
    assert_eq!(loaded.scenario.name, "Two grids");
    assert_eq!(report.grids.len(), 2);
    let built = dentlab::scenario::build_simulation(&loaded, None).unwrap();
    drop(built);
}
