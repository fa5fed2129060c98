//! The kittest harness the sandbox UI tests share: the sandbox's own frame (logic, then
//! every panel) on a window of a given size.

use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::view::Hit;
use dentlab_systems::prelude::GridId;
use egui_kittest::Harness;
use glam::{IVec3, Vec3};

/// A harness showing `ui` on a `width` × `height` window.
pub fn harness_sized(ui: SandboxUi, width: f32, height: f32) -> Harness<'static, SandboxUi> {
    Harness::builder()
        // Unlabelled number fields in the tables are labelled by their column headers.
        .with_accessibility_check(false)
        .with_size([width, height])
        .build_ui_state(
            |ui, state: &mut SandboxUi| {
                state.logic(0.0, 0.0);
                state.show(ui, None, None, None);
            },
            ui,
        )
}

/// A left click at `at` (press and release, a frame each), then one frame more for what it did
/// to show.
#[allow(dead_code)] // not every test file that includes this module clicks
pub fn click_at(h: &mut Harness<'static, SandboxUi>, at: egui::Pos2) {
    for pressed in [true, false] {
        h.input_mut().events.push(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Default::default(),
        });
        h.run_steps(1);
    }
    h.run_steps(1);
}

/// A harness on the 1400 × 900 window most tests use.
#[allow(dead_code)] // not every test file that includes this module uses both
pub fn harness(ui: SandboxUi) -> Harness<'static, SandboxUi> {
    harness_sized(ui, 1400.0, 900.0)
}

/// A click on `cell` of grid 0 from above, as the tools get it: the point at the middle of the
/// cell's top face (cells are 0.25 m).
#[allow(dead_code)]
pub fn hit_at(cell: IVec3) -> Hit {
    Hit {
        grid: GridId(0),
        cell,
        point: cell.as_vec3() * 0.25 + Vec3::new(0.125, 0.125, 0.25),
        normal: Vec3::Z,
        distance: 10.0,
    }
}

/// A cell on the built-in hull's roof (z = 6.5 m: cell layer 25), clicked from above.
#[allow(dead_code)]
pub fn roof(x: i32, y: i32) -> Hit {
    hit_at(IVec3::new(x, y, 25))
}
