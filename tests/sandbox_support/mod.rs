//! The kittest harness the sandbox UI tests share: the sandbox's own frame (logic, then
//! every panel) on a window of a given size.

use dentlab::sandbox::ui::SandboxUi;
use egui_kittest::Harness;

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

/// A harness on the 1400 × 900 window most tests use.
#[allow(dead_code)] // not every test file that includes this module uses both
pub fn harness(ui: SandboxUi) -> Harness<'static, SandboxUi> {
    harness_sized(ui, 1400.0, 900.0)
}
