//! Reset and quitting ask first when there is work not exported (issue 15, point 2): Ctrl+Q
//! quit at once and Reset dropped an hour of denting without a word.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::{Confirm, SandboxUi};
use dentlab::sandbox::view::Hit;
use dentlab_systems::prelude::*;
use egui_kittest::kittest::Queryable;
use glam::{IVec3, Vec3};

mod sandbox_support;
use sandbox_support::harness;

fn fresh() -> SandboxUi {
    SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None)
}

/// A destroy on the hull, then one tick: work that is not exported.
fn dented() -> SandboxUi {
    let mut ui = fresh();
    ui.tool = Tool::Destroy;
    ui.click(&Hit {
        grid: GridId(0),
        cell: IVec3::new(8, 8, 4),
        point: Vec3::new(2.1, 2.1, 1.25),
        normal: Vec3::Z,
        distance: 10.0,
    });
    ui.session.step();
    ui
}

#[test]
fn reset_with_nothing_done_resets_at_once() {
    let mut ui = fresh();
    ui.session.step();
    let mut h = harness(ui);
    h.run_steps(1);
    h.get_by_label("Reset").click();
    // The question's window shows from the second frame after (its first is measured).
    h.run_steps(4);
    assert_eq!((h.state().session.tick(), h.state().confirm.clone()), (0, None));
}

#[test]
fn reset_after_a_tool_asks_and_cancel_keeps_the_work() {
    let mut h = harness(dented());
    h.run_steps(1);
    h.get_by_label("Reset").click();
    // The question's window shows from the second frame after (its first is measured).
    h.run_steps(4);
    assert_eq!(h.state().confirm, Some(Confirm::Reset));
    h.get_by_label("Reset?");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    let s = h.state();
    assert!(s.session.tick() >= 1 && s.confirm.is_none() && s.unexported, "{}", s.session.tick());
    // Asked again and confirmed: back to tick 0, nothing left to ask about.
    h.get_by_label("Reset").click();
    // The question's window shows from the second frame after (its first is measured).
    h.run_steps(4);
    // The dialog's own Reset is drawn after the top bar's.
    h.get_all_by_label("Reset").last().unwrap().click();
    h.run_steps(2);
    assert_eq!(h.state().session.tick(), 0);
    assert!(!h.state().unexported && h.state().confirm.is_none());
}

#[test]
fn ctrl_q_quits_at_once_with_nothing_done_and_asks_after_a_tool() {
    let mut h = harness(fresh());
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.run_steps(1);
    assert!(h.state().requests.quit && h.state().confirm.is_none());

    let mut h = harness(dented());
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.run_steps(2);
    assert!(!h.state().requests.quit);
    assert_eq!(h.state().confirm, Some(Confirm::Quit));
    h.get_by_label("Quit").click();
    h.run_steps(1);
    assert!(h.state().requests.quit);
}

#[test]
fn export_first_writes_the_session_and_then_reset_no_longer_asks() {
    let d = std::env::temp_dir().join(format!("dentlab-confirm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let mut ui = dented();
    ui.files_dir = d.display().to_string();
    let mut h = harness(ui);
    h.run_steps(1);
    h.get_by_label("Reset").click();
    // The question's window shows from the second frame after (its first is measured).
    h.run_steps(4);
    h.get_by_label("Export first").click();
    h.run_steps(2);
    let tick = h.state().session.tick();
    assert!(d.join(format!("session-tick{tick}.ron")).is_file(), "{}", h.state().status);
    assert!(!h.state().unexported && h.state().confirm.is_none());
    h.get_by_label("Reset").click();
    // The question's window shows from the second frame after (its first is measured).
    h.run_steps(4);
    assert_eq!(h.state().session.tick(), 0);
}
