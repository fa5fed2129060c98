//! Files where a person expects them (issue 15, point 7): screenshots and exports went to the
//! folder the sandbox was started from and a second export at the same tick replaced the
//! first; the tuned deformation table could only be saved as RON, not pasted into the game.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::SandboxUi;
use egui_kittest::kittest::Queryable;

mod sandbox_support;
use sandbox_support::harness;

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("dentlab-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ui_in(files: &std::path::Path, journal: Option<std::path::PathBuf>) -> SandboxUi {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, journal).unwrap(), None);
    ui.files_dir = files.display().to_string();
    ui
}

#[test]
fn screenshots_go_to_the_files_folder_and_never_take_a_name_already_used() {
    let d = dir("shots");
    let ui = ui_in(&d, None);
    // The folder is made when the first file is named; a name in use moves on to -2.
    let first = ui.screenshot_path();
    assert_eq!(first, d.join("dentlab-tick000000.png"));
    assert!(d.is_dir());
    std::fs::write(&first, b"png").unwrap();
    assert_eq!(ui.screenshot_path(), d.join("dentlab-tick000000-2.png"));
}

#[test]
fn a_second_export_at_the_same_tick_keeps_the_first() {
    let d = dir("exports");
    // No journal: exports go to the files folder.
    let mut ui = ui_in(&d, None);
    ui.session.step();
    let a = ui.export().unwrap();
    let b = ui.export().unwrap();
    assert_eq!((a, b.clone()), (d.join("session-tick1.ron"), d.join("session-tick1-2.ron")));
    dentlab::scenario::load_scenario(&b).unwrap();
}

#[test]
fn the_tuned_table_exports_in_the_games_own_form_from_its_button() {
    let d = dir("table");
    let mut ui = ui_in(&d, None);
    // The seed's tuning example: entry (1, 2) from (0.8, 0.3, 0.375) to (0.4, 0.3, 0.8).
    let e = ui
        .draft
        .cube_grid_deformation
        .corner_deformation_intensities
        .iter_mut()
        .find(|e| e.offset == (1, 2))
        .unwrap();
    e.intensities.corner_bone_intensity = 0.4;
    e.intensities.further_bone_intensity = 0.8;
    let mut h = harness(ui);
    h.run_steps(2);
    h.get_by_label("Copy table for the game").click();
    h.run_steps(2);
    let file = d.join("deformation-table.cs");
    assert!(h.state().status.contains(&format!("written as {}", file.display())), "{}", {
        h.state().status.clone()
    });
    let text = std::fs::read_to_string(&file).unwrap();
    // The line the seed's "Tuning" section writes, character for character.
    assert!(
        text.lines().any(|l| l
            == "{ new Vector2(x:1, y:2), new CornerDeformationIntensities(0.4f, \
                closerBoneIntensity: 0.3f, furtherBoneIntensity: 0.8f) },"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 10);
}
