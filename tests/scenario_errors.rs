//! Bad scenario input: a syntax error names file:line:column and what was expected; semantic
//! errors are all listed at once with their field paths; the CLI exits with 2; nothing panics.

use dentlab::scenario::{ScenarioError, parse_scenario};
use proptest::prelude::*;
use std::path::Path;
use std::process::Command;

const GOOD: &str = r#"(
    name: "ok",
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (3, 3, 3))])],
    events: [(tick: 1, event: DestroyByDamage(cell: (5, 5, 5)))],
    ticks: 5,
)"#;

fn parse(text: &str) -> Result<(), ScenarioError> {
    parse_scenario(Path::new("test.ron"), text).map(|_| ())
}

#[test]
fn a_valid_scenario_parses() {
    parse(GOOD).unwrap();
}

#[test]
fn a_syntax_error_reports_file_line_column_and_what_was_expected() {
    let bad = GOOD.replace("count: (3, 3, 3))", "count: (3, 3, 3)");
    match parse(&bad) {
        Err(ScenarioError::Syntax { path, line, column, message }) => {
            assert_eq!(path, Path::new("test.ron"));
            assert_eq!(line, 3, "{message}");
            assert!(column > 1);
            assert!(!message.is_empty());
            let shown = ScenarioError::Syntax { path, line, column, message }.to_string();
            assert!(shown.starts_with("test.ron:3:"), "{shown}");
        }
        other => panic!("{other:?}"),
    }
    // A misspelt field is a syntax error too, naming the field.
    let typo = GOOD.replace("ticks: 5", "tics: 5");
    assert!(matches!(parse(&typo), Err(ScenarioError::Syntax { .. })));
}

#[test]
fn semantic_errors_are_all_listed_with_their_paths() {
    let bad = r#"(
        name: "bad",
        tick_rate: 0,
        config: (bone_deformation: (max_bone_offset_m: -1.0)),
        grids: [(blocks: [
            Block(kind: "light_armour", size: 1.0, at: (0, 0, 0)),
            Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2000, 2000, 2000)),
        ])],
        events: [
            (tick: 5, event: Damage(cell: (1, 1, 1), amount: NaN)),
            (tick: 2, event: Fire(from: (0.0, 0.0, 0.0), direction: (1.0, 0.0, 0.0), kind: "railgun")),
            (tick: 3, event: Explosion(grid: 7, at: (0.0, 0.0, inf), kind: "warhead")),
        ],
        ticks: 100000000,
        expect: [Hash(tick: 3, hash: "xyz")],
    )"#;
    let Err(ScenarioError::Invalid { issues, .. }) = parse(bad) else { panic!("expected invalid") };
    let paths: Vec<&str> = issues.iter().map(|i| i.path.as_str()).collect();
    for want in [
        "tick_rate",
        "ticks",
        "config.bone_deformation.max_bone_offset_m",
        "grids[0].blocks[0].kind",
        "grids[0].blocks[1].count",
        "events[0].event.amount",
        "events[1].tick",
        "events[1].event.kind",
        "events[2].event.at",
        "events[2].event.grid",
        "expect[0].hash",
    ] {
        assert!(paths.contains(&want), "missing {want} in {paths:#?}");
    }
}

#[test]
fn sizes_beyond_the_limits_are_refused_before_anything_is_allocated() {
    // A million 2.5 m blocks is within the block limit but would need 1.4 GB of cell
    // occupancy (1,407 bytes a block), over 512 MiB.
    let big = GOOD.replace(
        "Fill(kind: \"light_armor\", size: 1.0, from: (0, 0, 0), count: (3, 3, 3))",
        "Fill(kind: \"light_armor\", size: 2.5, from: (0, 0, 0), count: (100, 100, 100))",
    );
    assert_ne!(big, GOOD);
    let Err(ScenarioError::Invalid { issues, .. }) = parse(&big) else { panic!("accepted") };
    assert!(
        issues
            .iter()
            .any(|i| i.path == "grids[0].blocks[0]" && i.message.contains("of cell occupancy")),
        "{issues:?}"
    );
}

#[test]
fn overlapping_blocks_are_errors_with_paths() {
    let bad = GOOD.replace(
        "count: (3, 3, 3))]",
        "count: (3, 3, 3)), Block(kind: \"heavy_armor\", size: 0.5, at: (2, 2, 2))]",
    );
    let loaded = parse_scenario(Path::new("test.ron"), &bad).unwrap();
    match dentlab::scenario::build_simulation(&loaded, None) {
        Err(ScenarioError::Invalid { issues, .. }) => {
            assert_eq!(issues[0].path, "grids[0].blocks[1]");
            assert!(issues[0].message.contains("overlaps"), "{}", issues[0].message);
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("overlap accepted"),
    }
}

#[test]
fn the_cli_exits_with_2_on_bad_input() {
    let dir = std::env::temp_dir().join(format!("dentlab-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.ron");
    std::fs::write(&file, "(name: \"x\", grids: [], ticks: oops)").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.ron:1:"), "{err}");
    let missing = Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .args(["run", "/no/such/file.ron"])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Any mutation of a valid file is loaded or refused with an error; never a panic.
    #[test]
    fn mutated_scenarios_never_panic(pos in 0usize..GOOD.len(), byte in any::<u8>(), cut in any::<bool>()) {
        let mut bytes = GOOD.as_bytes().to_vec();
        if cut { bytes.truncate(pos) } else { bytes[pos] = byte }
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(loaded) = parse_scenario(Path::new("m.ron"), &text) {
            let _ = dentlab::scenario::build_simulation(&loaded, None);
        }
    }
}
