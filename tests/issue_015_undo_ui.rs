//! Undo, redo and opening files through the sandbox's window (issue 15, point 2): the Undo
//! and Redo buttons (greyed, naming the action), Ctrl+Z, Ctrl+Shift+Z and Ctrl+Y, one drag of
//! a value as one action, File › Open… and its recent files, Ctrl+O, a file dropped on the
//! window (by path and as bytes), the question before opening over unexported work, and the
//! Help lines of the new keys.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::{Confirm, HELP, SandboxUi};
use egui::{Key, Modifiers};
use egui_kittest::kittest::{NodeT, Queryable};
use std::path::{Path, PathBuf};
use std::sync::Arc;

mod sandbox_support;
use sandbox_support::{harness, roof};

fn fresh() -> SandboxUi {
    SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None)
}

fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dentlab-undo-ui-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The hash of the built-in hull after `ticks` ticks and nothing else.
fn plain_hash(ticks: u64) -> u64 {
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    for _ in 0..ticks {
        s.step();
    }
    s.hash
}

const TINY: &str = "(name: \"tiny\", grids: [(blocks: [Block(kind: \"light_armor\", size: 1.0, \
                    at: (0, 0, 0))])], ticks: 5)\n";

#[test]
fn the_buttons_are_greyed_with_nothing_to_undo_and_undo_then_redo_a_click() {
    let mut h = harness(fresh());
    h.run_steps(2);
    assert!(
        h.get_by_label("Undo").accesskit_node().is_disabled()
            && h.get_by_label("Redo").accesskit_node().is_disabled()
    );
    h.get_by_label("Undo").click();
    h.run_steps(1);
    assert_eq!(h.state().session.tick(), 0);

    h.state_mut().tool = Tool::Destroy;
    h.state_mut().click(&roof(12, 8));
    h.run_steps(2);
    let dented = h.state().session.hash;
    assert_eq!(h.state().session.tick(), 1);
    assert!(!h.get_by_label("Undo").accesskit_node().is_disabled());
    h.get_by_label("Undo").click();
    h.run_steps(2);
    let s = h.state();
    assert_eq!((s.session.tick(), s.session.hash), (1, plain_hash(1)));
    assert!(
        s.status.starts_with("undid destroy at cell (12, 8, 25) on tick 1; 1 tick re-run in "),
        "{}",
        s.status
    );
    assert!(h.get_by_label("Undo").accesskit_node().is_disabled());
    h.get_by_label("Redo").click();
    h.run_steps(2);
    assert_eq!(h.state().session.hash, dented);
    assert!(h.state().status.starts_with("redid destroy at cell (12, 8, 25) on tick 1;"));
}

#[test]
fn the_undo_buttons_hover_names_the_action() {
    let mut ui = fresh();
    ui.tool = Tool::Destroy;
    ui.click(&roof(12, 8));
    let mut h = harness(ui);
    h.run_steps(2);
    h.get_by_label("Undo").hover();
    // Tooltips show after egui's delay (half a second; a step is 1/60 s).
    h.run_steps(45);
    h.get_by_label("undo: destroy at cell (12, 8, 25) on tick 1 (Ctrl+Z)");
}

#[test]
fn ctrl_z_undoes_and_ctrl_shift_z_and_ctrl_y_redo() {
    let mut ui = fresh();
    ui.tool = Tool::Destroy;
    ui.click(&roof(12, 8));
    ui.click(&roof(20, 8));
    let both = ui.session.hash;
    let mut h = harness(ui);
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(1);
    assert_eq!(h.state().session.hash, plain_hash(2));
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run_steps(1);
    assert_eq!(h.state().session.hash, both);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run_steps(1);
    assert_eq!(h.state().status, "nothing to redo");
}

#[test]
fn a_tuning_change_is_undone_and_the_panels_show_the_configuration_again() {
    let mut h = harness(fresh());
    h.run_steps(1);
    h.state_mut().session.step();
    let original = h.state().session.config().clone();
    h.state_mut().draft.bone_deformation.max_bone_offset_m = 0.05;
    h.run_steps(2);
    assert_eq!(h.state().session.config().bone_deformation.max_bone_offset_m, 0.05);
    assert_eq!(
        h.state().session.next_undo().as_deref(),
        Some("tuning of bone_deformation from tick 2")
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!((h.state().session.config(), &h.state().draft), (&original, &original));
}

#[test]
fn changes_while_the_pointer_is_held_are_one_action() {
    let mut h = harness(fresh());
    h.run_steps(1);
    h.state_mut().session.step();
    // Held down on the status line (nothing there takes a click), as a drag of a value is.
    let at = egui::pos2(700.0, 893.0);
    let button = |pressed| egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: Modifiers::NONE,
    };
    h.input_mut().events.push(egui::Event::PointerMoved(at));
    h.input_mut().events.push(button(true));
    h.run_steps(1);
    for m in [0.2, 0.15, 0.1] {
        h.state_mut().draft.bone_deformation.max_bone_offset_m = m;
        h.run_steps(1);
    }
    h.input_mut().events.push(button(false));
    h.run_steps(2);
    h.state_mut().draft.bone_deformation.max_bone_offset_m = 0.05;
    h.run_steps(2);
    let texts: Vec<String> = h.state().session.history().undo_list().map(|c| c.text()).collect();
    assert_eq!(texts, ["tuning of bone_deformation from tick 2"; 2]);
    h.state_mut().undo();
    assert_eq!(h.state().session.config().bone_deformation.max_bone_offset_m, 0.1);
    h.state_mut().undo();
    assert_eq!(
        h.state().session.config().bone_deformation.max_bone_offset_m,
        SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None)
            .session
            .config()
            .bone_deformation
            .max_bone_offset_m
    );
}

#[test]
fn a_placed_block_is_undone_with_ctrl_z() {
    let mut ui = fresh();
    let blocks = ui.session.loaded.scenario.grids[0].blocks.len();
    ui.tool = Tool::Place;
    ui.click(&roof(12, 8));
    assert_eq!(ui.session.loaded.scenario.grids[0].blocks.len(), blocks + 1);
    let mut h = harness(ui);
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(1);
    assert_eq!(h.state().session.loaded.scenario.grids[0].blocks.len(), blocks);
    assert!(
        h.state().status.starts_with("undid place light_armor at cell"),
        "{}",
        h.state().status
    );
}

#[test]
fn help_lists_the_undo_redo_and_open_keys() {
    let keys: Vec<&str> = HELP.iter().map(|(k, _)| *k).collect();
    for k in ["Ctrl+Z", "Ctrl+Shift+Z or Ctrl+Y", "Ctrl+O"] {
        assert!(keys.contains(&k), "{k}");
    }
    let mut h = harness(fresh());
    h.run_steps(1);
    h.key_press(Key::F1);
    h.run_steps(2);
    h.get_by_label("Ctrl+Shift+Z or Ctrl+Y");
    h.get_by_label("Ctrl+O");
}

#[test]
fn the_file_menu_lists_the_newest_files_and_opens_one() {
    let dir = folder("menu");
    std::fs::write(dir.join("tiny.ron"), TINY).unwrap();
    std::fs::write(dir.join("notes.txt"), "not a scenario").unwrap();
    let mut ui = fresh();
    ui.files_dir = dir.display().to_string();
    let mut h = harness(ui);
    h.run_steps(1);
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Open…");
    assert!(h.query_by_label("notes.txt (scenario)").is_none());
    h.get_by_label("tiny.ron (scenario)").click();
    h.run_steps(2);
    let s = h.state();
    assert_eq!(s.session.loaded.scenario.name, "tiny");
    assert_eq!(s.scenario_path.as_deref(), Some(dir.join("tiny.ron").as_path()));
    assert!(s.status.starts_with("opened scenario "), "{}", s.status);
}

#[test]
fn ctrl_o_opens_the_open_window_listing_the_folder() {
    let dir = folder("window");
    std::fs::write(dir.join("tiny.ron"), TINY).unwrap();
    let mut rec = Session::new(default_scenario(), None, Some(dir.join("rec.replay"))).unwrap();
    rec.step();
    drop(rec);
    let mut ui = fresh();
    ui.files_dir = dir.display().to_string();
    let mut h = harness(ui);
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run_steps(4);
    assert!(h.state().opening.window);
    h.get_by_label("Open a file");
    h.get_by_label("tiny.ron (scenario)");
    h.get_by_label("rec.replay (replay)").click();
    h.run_steps(2);
    let s = h.state();
    assert!(!s.opening.window);
    assert!(s.status.starts_with("opened replay "), "{}", s.status);
    assert_eq!(s.session.end_tick(), 1);
}

#[test]
fn opening_over_unexported_work_asks_first() {
    let dir = folder("ask");
    let tiny = dir.join("tiny.ron");
    std::fs::write(&tiny, TINY).unwrap();
    let mut ui = fresh();
    ui.tool = Tool::Destroy;
    ui.click(&roof(12, 8));
    let mut h = harness(ui);
    h.run_steps(1);
    h.state_mut().ask_open(tiny.clone());
    h.run_steps(4);
    assert_eq!(h.state().confirm, Some(Confirm::Open(tiny.clone())));
    h.get_by_label("Open?");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(h.state().session.loaded.scenario.name, "sandbox hull");
    h.state_mut().ask_open(tiny.clone());
    h.run_steps(4);
    h.get_by_label("Open").click();
    h.run_steps(2);
    assert_eq!(h.state().session.loaded.scenario.name, "tiny");
    assert!(!h.state().unexported && h.state().confirm.is_none());
}

#[test]
fn a_failed_open_changes_nothing_and_says_why_on_the_status_line() {
    let dir = folder("fail");
    let bad = dir.join("bad.ron");
    std::fs::write(&bad, "(name: \"x\",\n  grids: [oops],\n)").unwrap();
    let mut ui = fresh();
    ui.session.step();
    let hash = ui.session.hash;
    ui.open_path(&bad);
    assert!(ui.status.starts_with(&format!("open failed: {}:2:", bad.display())), "{}", ui.status);
    let png = dir.join("shot.png");
    std::fs::write(&png, b"\x89PNG\r\n\x1a\n\xff").unwrap();
    ui.open_path(&png);
    assert_eq!(
        ui.status,
        format!(
            "open failed: {}: line 1:1: not text: expected a scenario (.ron), a replay, a \
             snapshot or a ship blueprint (.sbc)",
            png.display()
        )
    );
    assert_eq!((ui.session.tick(), ui.session.hash), (1, hash));
}

/// A file as a window system drops it: a path, and bytes read on demand.
#[derive(Debug)]
struct Dropped {
    path: PathBuf,
    bytes: Vec<u8>,
}

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.path
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        Ok(self.bytes.clone())
    }
}

#[test]
fn a_dropped_file_opens_by_its_path_or_its_bytes() {
    let dir = folder("drop");
    let tiny = dir.join("tiny.ron");
    std::fs::write(&tiny, TINY).unwrap();
    let mut ui = fresh();
    ui.files_dir = dir.join("kept").display().to_string();
    let mut h = harness(ui);
    h.run_steps(1);
    h.input_mut().dropped_files.push(Arc::new(Dropped { path: tiny.clone(), bytes: vec![] }));
    h.run_steps(2);
    assert_eq!(h.state().session.loaded.scenario.name, "tiny");
    assert_eq!(h.state().scenario_path.as_deref(), Some(tiny.as_path()));

    // Only a name and the bytes (no file at the path): kept in the files folder, then opened.
    let text = TINY.replace("tiny", "dropped");
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped { path: "other.ron".into(), bytes: text.into_bytes() }));
    h.run_steps(2);
    assert_eq!(h.state().session.loaded.scenario.name, "dropped");
    assert!(dir.join("kept").join("other.ron").is_file());
}
