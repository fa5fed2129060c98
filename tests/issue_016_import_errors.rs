//! Bad blueprints and maps (issue 16, point 5): not XML, not a blueprint, a missing or
//! non-numeric `Min` coordinate, an unknown `GridSizeEnum`, an unclosed element, a ship past
//! the scenario limits, a file over the size cap (refused by its length, unread), a document
//! type declaration (an entity bomb, an external entity: refused, never expanded or fetched),
//! an undeclared entity, and a map with a syntax error or an unknown kind. Each is a clear
//! error naming the file and `line:column`; `dentlab import` exits 2 and writes nothing.

use dentlab::import::import_file;
use dentlab::scenario::ScenarioError;
use dentlab_components::config::SimulationConfiguration;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blueprints").join(name)
}

/// The error importing `name` (with `map`, a fixture, if given): `(line, column, message)`.
fn syntax_error(name: &str, map: Option<&str>) -> (usize, usize, String) {
    let map = map.map(fixture);
    match import_file(&fixture(name), map.as_deref(), &SimulationConfiguration::standard(), 0) {
        Err(ScenarioError::Syntax { path, line, column, message }) => {
            assert!(path.ends_with(name) || map.is_some(), "{}", path.display());
            (line, column, message)
        }
        Err(other) => panic!("{name}: expected a line:column error, got {other}"),
        Ok(_) => panic!("{name}: imported"),
    }
}

fn temp_dir(what: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dentlab-i16-{what}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn text_that_is_not_xml_is_refused_at_its_first_character() {
    let (l, c, m) = syntax_error("bad_not_xml.sbc", None);
    assert_eq!((l, c), (1, 1));
    assert!(m.contains("not XML"), "{m}");
}

#[test]
fn xml_that_is_not_a_blueprint_names_its_root_element() {
    let (l, c, m) = syntax_error("bad_not_blueprint.sbc", None);
    // Line 2, `<MyObjectBuilder_Sector>`.
    assert_eq!((l, c), (2, 1));
    assert!(m.contains("not a ship blueprint") && m.contains("MyObjectBuilder_Sector"), "{m}");
    let (_, _, m) = syntax_error("bad_no_grids.sbc", None);
    assert!(m.contains("no CubeGrids/CubeGrid"), "{m}");
}

#[test]
fn a_missing_min_coordinate_is_refused_at_the_min_element() {
    // Line 8 is `  <Min x="1" y="2" />`: the `<` at column 3.
    let (l, c, m) = syntax_error("bad_min_missing.sbc", None);
    assert_eq!((l, c), (8, 3));
    assert!(m.contains("Min has no z coordinate"), "{m}");
}

#[test]
fn a_non_numeric_min_coordinate_is_refused_at_the_min_element() {
    let (l, c, m) = syntax_error("bad_min_not_a_number.sbc", None);
    assert_eq!((l, c), (8, 3));
    assert!(m.contains("y=\"two\" is not an integer"), "{m}");
}

#[test]
fn an_unknown_grid_size_is_refused_at_its_element() {
    // Line 4, `<GridSizeEnum>Medium</GridSizeEnum>`.
    let (l, c, m) = syntax_error("bad_grid_size.sbc", None);
    assert_eq!((l, c), (4, 1));
    assert!(m.contains("\"Medium\" is not Large"), "{m}");
}

#[test]
fn malformed_xml_is_refused_with_a_position() {
    let (l, _, m) = syntax_error("bad_unclosed.sbc", None);
    assert!((8..=11).contains(&l), "line {l}: {m}");
}

#[test]
fn an_entity_expansion_bomb_is_refused_at_its_doctype_without_expanding_it() {
    let t = std::time::Instant::now();
    let (l, c, m) = syntax_error("bad_entity_bomb.sbc", None);
    assert_eq!((l, c), (2, 1));
    assert!(m.contains("document type declaration"), "{m}");
    // 10⁹ "lol"s expanded would take seconds and gigabytes.
    assert!(t.elapsed().as_secs() < 2);
}

#[test]
fn an_external_entity_is_refused_and_never_fetched() {
    // It names a loopback port where nothing listens: refused at the DOCTYPE before any
    // reference to it is read.
    let (l, c, m) = syntax_error("bad_external_entity.sbc", None);
    assert_eq!((l, c), (2, 1));
    assert!(m.contains("fetches no entities"), "{m}");
}

#[test]
fn an_undeclared_entity_is_refused() {
    // Line 7, `<SubtypeName>&xxe;</SubtypeName>`: the reference at column 14.
    let (l, c, m) = syntax_error("bad_undeclared_entity.sbc", None);
    assert_eq!((l, c), (7, 14));
    assert!(m.contains("&xxe;"), "{m}");
}

#[test]
fn a_ship_beyond_the_scenario_limits_is_refused_at_the_block_that_passes_them() {
    // Twelve blocks of 32³ = 32,768 large cubes, each cube a 2.5 m block taking 1,407 bytes of
    // occupancy (1,000 cells of a byte, 3 bits a cell of rows, 8 list entries of 4 bytes):
    // eleven take 11 · 32,768 · 1,407 = 507,150,336 bytes, within 2²⁹ = 536,870,912; the
    // twelfth (line 14) passes it. At most 536,870,912 / 1,407 = 381,571 such blocks.
    let (l, c, m) = syntax_error("beyond_limits.sbc", Some("beyond_limits_map.ron"));
    assert_eq!((l, c), (14, 1));
    assert!(m.contains("beyond the scenario limits") && m.contains("at most 381571"), "{m}");
}

#[test]
fn a_file_over_the_size_cap_is_refused_by_its_length_without_reading_it() {
    let dir = temp_dir("big");
    let big = dir.join("big.sbc");
    // A sparse gigabyte: nothing is written, and nothing must be read.
    std::fs::File::create(&big).unwrap().set_len(1 << 30).unwrap();
    let t = std::time::Instant::now();
    match import_file(&big, None, &SimulationConfiguration::standard(), 0) {
        Err(ScenarioError::Io { message, .. }) => {
            assert!(message.contains("over the limit of 268435456 bytes"), "{message}")
        }
        other => panic!("{other:?}"),
    }
    assert!(t.elapsed().as_millis() < 500, "refused by its length, not read");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_map_with_a_syntax_error_names_its_line_and_column() {
    let (l, c, _) = syntax_error("l_shape.sbc", Some("bad_map_syntax.ron"));
    // Line 2: `size: (1, 1)` is a pair where three numbers are expected; the error is at the
    // tuple's end.
    assert_eq!(l, 2);
    assert!(c > 40, "column {c}");
}

#[test]
fn a_map_naming_an_unknown_kind_names_the_rule() {
    let map = fixture("bad_map_kind.ron");
    match import_file(&fixture("l_shape.sbc"), Some(&map), &SimulationConfiguration::standard(), 0)
    {
        Err(ScenarioError::Invalid { path, issues }) => {
            assert_eq!(path, map);
            assert!(
                issues.iter().any(|i| i.path == "rules[1].kind" && i.message.contains("titanium"))
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn dentlab_import_exits_2_with_file_line_column_and_writes_nothing() {
    let dir = temp_dir("cli");
    for (name, at) in [
        ("bad_not_xml.sbc", ":1:1:"),
        ("bad_min_missing.sbc", ":8:3:"),
        ("bad_grid_size.sbc", ":4:1:"),
        ("bad_entity_bomb.sbc", ":2:1:"),
        ("bad_external_entity.sbc", ":2:1:"),
    ] {
        let out = dir.join("out.ron");
        let o = Command::new(env!("CARGO_BIN_EXE_dentlab"))
            .arg("import")
            .arg(fixture(name))
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(&format!("{name}{at}")), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{name}: nothing written");
    }
    std::fs::remove_dir_all(&dir).ok();
}
