//! Help took over the window: F1 showed the keys in a grid of unwrapped rows, the right panel
//! grew to fit the longest (about 840 px of a 1280 px window) and kept that width on every
//! other tab, leaving a 135 px viewport. Now the panel keeps its width when Help is shown and
//! left, and Help's lines wrap inside it.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::{SandboxUi, TABS_WIDTH, Tab};

mod sandbox_support;
use sandbox_support::harness_sized;

/// Widths within half a point (panel edges are rounded to whole points).
fn near(a: f32, b: f32) -> bool {
    (a - b).abs() <= 0.5
}

#[test]
fn f1_shows_help_and_every_tab_keeps_the_right_panels_width() {
    let ui = SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    // The window size the issue was seen at.
    let mut h = harness_sized(ui, 1280.0, 720.0);
    h.run_steps(3);
    let tabs = h.state().layout.tabs.width();
    let viewport = h.state().layout.viewport.width();
    // The panel starts at its default width: 380 points.
    assert!(near(tabs, TABS_WIDTH), "right panel {tabs}");
    assert_eq!(TABS_WIDTH, 380.0);
    // The viewport is what the two panels leave of 1280 points: far more than 135.
    assert!(viewport > 500.0, "viewport {viewport}");

    h.key_press(egui::Key::F1);
    h.run_steps(3);
    assert_eq!(h.state().tab, Tab::Help);
    assert!(near(h.state().layout.tabs.width(), tabs), "Help: {}", h.state().layout.tabs.width());
    assert!(near(h.state().layout.viewport.width(), viewport));

    // Every other tab afterwards: the same width, the same viewport.
    for tab in [Tab::Tuning, Tab::Calibration, Tab::Inspect, Tab::Compare, Tab::Help, Tab::Tuning] {
        h.state_mut().tab = tab;
        h.run_steps(3);
        let w = h.state().layout.tabs.width();
        assert!(near(w, tabs), "{tab:?}: right panel {w}, was {tabs}");
        let v = h.state().layout.viewport.width();
        assert!(near(v, viewport), "{tab:?}: viewport {v}, was {viewport}");
    }
}

#[test]
fn helps_longest_line_wraps_inside_the_panel() {
    use egui_kittest::kittest::Queryable;
    let ui = SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    let mut h = harness_sized(ui, 1280.0, 720.0);
    h.run_steps(2);
    h.key_press(egui::Key::F1);
    h.run_steps(3);
    let panel = h.state().layout.tabs;
    // The tools line is the longest of Help's texts.
    let line = h.get_by_label_contains("tools: inspect, destroy, remove").rect();
    assert!(line.right() <= panel.right() + 0.5, "{line:?} runs out of {panel:?}");
    assert!(line.left() >= panel.left() - 0.5, "{line:?} starts outside {panel:?}");
    // Wrapped: taller than one line of body text (about 18 points).
    assert!(line.height() > 20.0, "one line, not wrapped: {line:?}");
}
