//! The sandbox opens a Space Engineers blueprint (File › Open, a dropped file): the file is
//! told by its XML (or its `.sbc` name), imported with the default map into a new session, the
//! ship framed, its import report shown in a window, and a tool click dents it.

use dentlab::sandbox::open::{OpenKind, kind_of_head};
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::view::project;
use dentlab_components::BlockGrid;
use egui_kittest::kittest::Queryable;
use glam::Vec2;
use std::path::Path;

mod sandbox_support;
use sandbox_support::{click_at, harness_sized};

const CORVETTE: &str = "scenarios/blueprints/corvette.sbc";

fn blocks(ui: &mut SandboxUi) -> usize {
    let w = &mut ui.session.built.sim.world;
    w.query::<&BlockGrid>().iter(w).map(|g| g.len()).sum()
}

#[test]
fn a_blueprint_is_told_by_its_xml_or_its_name() {
    let xml = b"<?xml version=\"1.0\"?>\n<Definitions>";
    assert_eq!(kind_of_head(Path::new("ship.txt"), xml), Ok(OpenKind::Blueprint));
    // A byte order mark and white space before the first element.
    let bom = "\u{feff}\n  <Definitions xmlns:xsi=\"x\">".as_bytes();
    assert_eq!(kind_of_head(Path::new("bp"), bom), Ok(OpenKind::Blueprint));
    assert_eq!(kind_of_head(Path::new("bp.sbc"), b"anything"), Ok(OpenKind::Blueprint));
}

#[test]
fn opening_a_blueprint_imports_frames_and_reports_the_ship_and_a_click_dents_it() {
    let session = Session::new(dentlab::sandbox::default_scenario(), None, None).unwrap();
    let mut ui = SandboxUi::new(session, None);
    ui.open_path(Path::new(CORVETTE));
    assert!(ui.status.starts_with("opened blueprint "), "{}", ui.status);
    // The corvette: 85 blocks read; its two 1 × 1 × 2 thrusters split into their cubes make
    // 87 dentlab blocks in its two grids (docs/import.md).
    assert!(ui.status.contains("85 blocks read, 87 dentlab blocks in 2 grid(s)"), "{}", ui.status);
    assert_eq!(blocks(&mut ui), 87);
    let (_, report) = ui.opening.report.clone().expect("the import report is kept to be shown");
    assert!(report.contains("blocks read"), "{report}");
    ui.tool = Tool::Destroy;
    let mut h = harness_sized(ui, 1400.0, 900.0);
    h.run_steps(4);
    assert!(h.query_by_label("Imported blueprint").is_some(), "the report's window is up");
    // Framed: the ship's box middle is in the picture; a click there destroys a block.
    let rect = h.state().layout.pictures[0];
    let size = Vec2::new(rect.width(), rect.height());
    let bounds =
        dentlab::render::renderer::world_bounds_m(&mut h.state_mut().session.built.sim.world)
            .expect("the ship has blocks");
    let centre = (bounds.0 + bounds.1) * 0.5;
    let px = project(&h.state().orbit.camera(), centre, size).expect("the ship is in front");
    assert!(
        px.x > 0.0 && px.y > 0.0 && px.x < size.x && px.y < size.y,
        "the ship's middle {px:?} is inside the {size:?} picture"
    );
    let at = egui::pos2(rect.min.x + px.x, rect.min.y + px.y);
    h.input_mut().events.push(egui::Event::PointerMoved(at));
    h.run_steps(1);
    assert!(h.state().hover.is_some(), "the ship is under the cursor at its middle");
    click_at(&mut h, at);
    assert_eq!(blocks(h.state_mut()), 86, "{}", h.state().status);
}

#[test]
fn dentlab_sandbox_takes_a_blueprint_on_the_command_line() {
    // No display: the headless fallback runs the imported ship and says how to open the window;
    // the import report goes to standard error first.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .args(["sandbox", CORVETTE, "--no-journal"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("blocks: 85 read, 85 imported as 87 dentlab blocks"), "{err}");
    assert!(err.contains("Running \"Corvette\" headless"), "{err}");
}
