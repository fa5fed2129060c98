//! Configuration changes during a run (issue 6, found in review):
//! - a `Configure` event (or a replay's `config` line, or the sandbox's tuning) could replace
//!   the `blocks` list with a shorter or reordered one; placed blocks name their type by its
//!   place in that list, so the run panicked (index out of bounds) or silently turned one
//!   armour into another. Such a change is now an error with its field path.
//! - re-running a session after its scenario was edited re-applied whole recorded
//!   configurations, undoing the edit (and keeping a `Configure` the edit had removed);
//! - a reset after tuning pulled the scenario's later `Configure` changes back to tick 0.
//!
//! The sandbox now records what the user tuned by section and tick, and makes only that again.

use dentlab::replay::load_replay;
use dentlab::runner::{RunOptions, run_scenario};
use dentlab::sandbox::session::Session;
use dentlab::scenario::{LoadedScenario, parse_scenario};
use std::path::Path;

/// A hull of light armour, destructions at ticks 1 and 6, `{configure}` spliced in.
fn scenario(start: &str, configure: &str) -> String {
    format!(
        r#"(
    name: "mid-run",
    {start}
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (6, 6, 3))])],
    events: [
        (tick: 1, event: DestroyByDamage(cell: (9, 9, 9))),
{configure}
        (tick: 6, event: DestroyByDamage(cell: (13, 13, 9))),
    ],
    ticks: 10,
)"#
    )
}

fn load(text: &str) -> LoadedScenario {
    parse_scenario(Path::new("mid-run.ron"), text).unwrap()
}

/// A `blocks` section of one type only (the standard list has eight).
const ONE_BLOCK_TYPE: &str = r#"blocks: [(name: "light_armor", size: 1.0, integrity: 10.0,
    deformation_ratio: 1.0, deformation_resistance: 0.2, uses_deformation: true)]"#;

#[test]
fn a_configure_event_may_not_move_the_block_types_placed_blocks_refer_to() {
    let text =
        scenario("", &format!("        (tick: 0, event: Configure(config: ({ONE_BLOCK_TYPE}))),"));
    let err = parse_scenario(Path::new("mid-run.ron"), &text).unwrap_err().to_string();
    assert!(err.contains("events[1].event.config.blocks[0]"), "{err}");
    assert!(err.contains("keep its place"), "{err}");
    // Changing a type's values in place is fine.
    let mut standard = dentlab_components::config::SimulationConfiguration::standard();
    standard.blocks[2].integrity = 99.0;
    let blocks = ron::to_string(&standard.blocks).unwrap();
    let ok =
        scenario("", &format!("        (tick: 3, event: Configure(config: (blocks: {blocks}))),"));
    run_scenario(&load(&ok), &RunOptions::default()).unwrap();
}

#[test]
fn a_replay_config_line_that_moves_block_types_is_refused() {
    let dir = std::env::temp_dir().join(format!("dentlab-issue6-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("moved.replay");
    let loaded = load(&scenario("", ""));
    let mut out = Vec::new();
    dentlab::replay::record_scenario(&loaded, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    // A config line before tick 3 whose block list is shorter.
    let cut = text.find("\ntick 3 ").expect("a tick 3 line") + 1;
    let line = format!("config ({ONE_BLOCK_TYPE})\n").replace('\n', " ").trim_end().to_string();
    let edited = format!("{}{line}\n{}", &text[..cut], &text[cut..]);
    std::fs::write(&path, &edited).unwrap();
    let line = edited.lines().position(|l| l.starts_with("config (")).unwrap() + 1;
    let error = load_replay(&path).unwrap_err().to_string();
    assert!(error.contains("blocks[0]"), "{error}");
    assert!(error.starts_with(&format!("{}:{line}:", path.display())), "{error}");
}

#[test]
fn the_sandbox_refuses_tuning_that_moves_block_types_mid_run() {
    let mut s = Session::new(load(&scenario("", "")), None, None).unwrap();
    s.step();
    let mut c = s.config().clone();
    c.blocks.swap(0, 1);
    let err = s.set_config(c).unwrap_err();
    assert!(err.0.iter().any(|i| i.path == "blocks[0]"), "{err:?}");
    // Nothing changed.
    assert_eq!(
        s.config().blocks,
        dentlab_components::config::SimulationConfiguration::standard().blocks
    );
}

const CONFIGURE_AT_2: &str =
    "        (tick: 2, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.05)))),";

#[test]
fn a_rerun_after_an_edit_follows_the_edited_file_and_keeps_only_the_users_tuning() {
    // A: the edit removes the scenario's own Configure: it must not come back.
    let mut s = Session::new(load(&scenario("", CONFIGURE_AT_2)), None, None).unwrap();
    for _ in 0..8 {
        s.step();
    }
    assert_eq!(s.config().bone_deformation.max_bone_offset_m, 0.05);
    s.replace_scenario(load(&scenario("", ""))).unwrap();
    let mut fresh = Session::new(load(&scenario("", "")), None, None).unwrap();
    for _ in 0..8 {
        fresh.step();
    }
    assert_eq!(s.tick(), 8);
    assert_eq!(s.config().bone_deformation.max_bone_offset_m, 1.0);
    assert_eq!(s.hash, fresh.hash);

    // B: tuning at tick 3, then the file's start configuration edited: both hold.
    let mut s = Session::new(load(&scenario("", "")), None, None).unwrap();
    for _ in 0..3 {
        s.step();
    }
    let mut c = s.config().clone();
    c.random_deformation.max_intensity = 0.3;
    s.set_config(c).unwrap();
    for _ in 0..5 {
        s.step();
    }
    let edited = scenario("config: (bone_deformation: (max_bone_offset_m: 0.07)),", "");
    s.replace_scenario(load(&edited)).unwrap();
    assert_eq!(s.config().bone_deformation.max_bone_offset_m, 0.07, "the edit stays");
    assert_eq!(s.config().random_deformation.max_intensity, 0.3, "the tuning stays");
    // The same as running the edited file with the tuning at tick 3.
    let mut by_hand = Session::new(load(&edited), None, None).unwrap();
    for _ in 0..3 {
        by_hand.step();
    }
    let mut c = by_hand.config().clone();
    c.random_deformation.max_intensity = 0.3;
    by_hand.set_config(c).unwrap();
    for _ in 0..5 {
        by_hand.step();
    }
    assert_eq!(s.hash, by_hand.hash);
}

#[test]
fn a_reset_after_tuning_keeps_the_scenarios_later_changes_on_their_ticks() {
    let configure_at_5 = "        (tick: 5, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.05)))),";
    let mut s = Session::new(load(&scenario("", configure_at_5)), None, None).unwrap();
    for _ in 0..3 {
        s.step();
    }
    let mut c = s.config().clone();
    c.random_deformation.max_intensity = 0.3;
    s.set_config(c).unwrap();
    for _ in 0..7 {
        s.step();
    }
    assert_eq!(s.config().bone_deformation.max_bone_offset_m, 0.05);
    s.reset().unwrap();
    assert_eq!(s.tick(), 0);
    // The tuning is the new start; the scenario's own change still waits for tick 5.
    assert_eq!(s.config().random_deformation.max_intensity, 0.3);
    assert_eq!(s.config().bone_deformation.max_bone_offset_m, 1.0);
    for _ in 0..6 {
        s.step();
    }
    assert_eq!(s.config().bone_deformation.max_bone_offset_m, 0.05);
}

#[test]
fn at_tick_0_moving_block_types_places_the_blocks_again_by_name() {
    // Before any tick the world is rebuilt under the new list, so placed blocks keep their
    // armour: the same as a scenario that starts with that list.
    let mut swapped = dentlab_components::config::SimulationConfiguration::standard();
    swapped.blocks.swap(0, 2);
    swapped.blocks.truncate(6);
    let mut s = Session::new(load(&scenario("", "")), None, None).unwrap();
    s.set_config(swapped.clone()).unwrap();
    // Every placed block is still light armour of 1 m under the new list.
    let (_, g) = s.grids()[0];
    let kinds: Vec<_> = s.built.sim.grid(g).blocks().map(|(_, b)| b.kind).collect();
    assert!(!kinds.is_empty());
    for k in kinds {
        let d = s.config().block(k);
        assert_eq!((d.name.as_str(), f32::from(d.size)), ("light_armor", 1.0));
    }
    let blocks = ron::to_string(&swapped.blocks).unwrap();
    let mut fresh =
        Session::new(load(&scenario(&format!("config: (blocks: {blocks}),"), "")), None, None)
            .unwrap();
    assert_eq!(s.hash, fresh.hash);
    for _ in 0..8 {
        s.step();
        fresh.step();
    }
    assert_eq!(s.hash, fresh.hash);
    // A list the scenario's blocks are not in is refused, and nothing changes.
    let mut none = swapped;
    none.blocks.retain(|b| b.name != "light_armor");
    let mut t = Session::new(load(&scenario("", "")), None, None).unwrap();
    let before = t.hash;
    let err = t.set_config(none).unwrap_err();
    assert_eq!(err.0[0].path, "blocks");
    assert_eq!(t.hash, before);
    assert_eq!(t.config().blocks.len(), 8);
}
