//! The sandbox's Save state and Load state (issue 14, point 4): the buttons write the whole
//! state as a snapshot (atomically) and continue from it, tick for tick as the session that
//! saved it; a file that is not a snapshot changes nothing.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::view::Hit;
use dentlab_systems::prelude::*;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::{IVec3, Vec3};

mod sandbox_support;
use sandbox_support::harness;

fn dir(name: &str) -> std::path::PathBuf {
    let d =
        std::env::temp_dir().join(format!("dentlab-sandbox-state-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Steps `n` ticks through the Step button; the hash after each.
fn step(h: &mut Harness<'static, SandboxUi>, n: usize) -> Vec<u64> {
    (0..n)
        .map(|_| {
            h.get_by_label("Step").click();
            h.run_steps(1);
            h.state().session.hash
        })
        .collect()
}

#[test]
fn save_state_then_load_state_continues_with_the_same_hashes() {
    let d = dir("save");
    let file = d.join("dented.snap");
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.state_path = file.display().to_string();
    // Dent the hull first: a destroyed block at tick 0.
    ui.tool = dentlab::sandbox::tools::Tool::Destroy;
    ui.click(&Hit {
        grid: GridId(0),
        cell: IVec3::new(8, 8, 4),
        point: Vec3::new(2.1, 2.1, 1.25),
        normal: Vec3::Z,
        distance: 10.0,
    });
    let mut h = harness(ui);
    h.run_steps(2);
    step(&mut h, 3);
    let at = h.state().session.tick();
    let hash_at = h.state().session.hash;
    h.get_by_label("Save state").click();
    h.run_steps(2);
    assert!(
        h.state().status.contains(&format!("state at tick {at} saved to")),
        "{}",
        h.state().status
    );
    assert!(file.exists());
    // Written atomically: nothing but the snapshot is left in the folder.
    let left: Vec<_> =
        std::fs::read_dir(&d).expect("dir").map(|e| e.expect("entry").file_name()).collect();
    assert_eq!(left, ["dented.snap"]);
    let after_save = step(&mut h, 4);
    h.get_by_label("Load state").click();
    h.run_steps(2);
    assert!(h.state().status.contains("loaded from"), "{}", h.state().status);
    assert_eq!(h.state().session.tick(), at);
    assert_eq!(h.state_mut().session.built.sim.state_hash(), hash_at);
    assert_eq!(step(&mut h, 4), after_save, "the loaded state goes on as the saved session did");
    // Reset goes back to the loaded state.
    h.get_by_label("Reset").click();
    h.run_steps(2);
    assert_eq!(h.state().session.tick(), at);
}

#[test]
fn loading_a_file_that_is_not_a_snapshot_changes_nothing() {
    let d = dir("bad");
    let bad = d.join("not_a_snapshot.snap");
    std::fs::write(&bad, b"dentlab-replay 2\n").expect("write");
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.state_path = bad.display().to_string();
    let mut h = harness(ui);
    h.run_steps(2);
    step(&mut h, 2);
    let hash = h.state().session.hash;
    h.get_by_label("Load state").click();
    h.run_steps(2);
    let status = h.state().status.clone();
    assert!(status.contains("load state failed") && status.contains("not a snapshot"), "{status}");
    assert_eq!(h.state().session.tick(), 2);
    assert_eq!(h.state().session.hash, hash);
}
