//! Choosing Repair widened the tool panel (its slider's label was wider than the panel), so the
//! viewport moved under the cursor and the next click landed on another block; the falloff
//! and impact plots were cut at the panel's right edge; the heatmap's legend was drawn into
//! the picture over the hull. Now the tool panel keeps its width whatever tool is chosen (its
//! contents scroll and wrap inside it), plots are as wide as the panel, and the legend is in
//! the tool panel, outside the viewport.

use dentlab::render::View;
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::{SandboxUi, TOOLS_WIDTH, Tab};
use egui_kittest::kittest::Queryable;

mod sandbox_support;
use sandbox_support::{harness, harness_sized};

fn near(a: f32, b: f32) -> bool {
    (a - b).abs() <= 0.5
}

#[test]
fn every_tool_keeps_the_tool_panels_width_and_the_cell_under_the_cursor() {
    let ui = SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    let mut h = harness(ui);
    h.run_steps(3);
    let tools = h.state().layout.tools;
    let viewport = h.state().layout.viewport;
    assert!(near(tools.width(), TOOLS_WIDTH), "{tools:?}");
    assert_eq!(TOOLS_WIDTH, 250.0);
    // The cursor over the hull, in the middle of the viewport (the scenario's camera looks at
    // the hull's middle).
    let at = viewport.center();
    h.input_mut().events.push(egui::Event::PointerMoved(at));
    h.run_steps(2);
    let under = h.state().hover.map(|hit| hit.cell).expect("the hull under the cursor");
    for tool in Tool::ALL {
        h.state_mut().tool = tool;
        h.run_steps(3);
        let l = h.state().layout.clone();
        assert!(near(l.tools.width(), tools.width()), "{tool:?}: tool panel {:?}", l.tools);
        assert!(
            near(l.viewport.left(), viewport.left()) && near(l.viewport.width(), viewport.width()),
            "{tool:?}: viewport {:?}, was {viewport:?}",
            l.viewport
        );
        assert_eq!(h.state().hover.map(|hit| hit.cell), Some(under), "{tool:?}");
    }
    // Chosen by its key too (6), as in the issue.
    h.state_mut().tool = Tool::Destroy;
    h.run_steps(2);
    h.key_press(egui::Key::Num6);
    h.run_steps(3);
    assert_eq!(h.state().tool, Tool::Repair);
    assert!(near(h.state().layout.tools.width(), tools.width()));
    assert_eq!(h.state().hover.map(|hit| hit.cell), Some(under));
}

#[test]
fn falloff_and_impact_plots_fit_inside_their_panels() {
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.tool = Tool::Explosion;
    ui.tab = Tab::Tuning;
    let mut h = harness_sized(ui, 1400.0, 3000.0);
    h.run_steps(2);
    h.get_by_label("Explosions").click();
    h.run_steps(2);
    h.get_by_label("Light impacts").click();
    h.run_steps(3);
    let l = h.state().layout.clone();
    let ids: Vec<&str> = l.plots.iter().map(|(id, _)| id.as_str()).collect();
    assert_eq!(ids, ["tool_falloff", "xfall0", "xfall1", "xfall2", "impact"]);
    for (id, r) in &l.plots {
        let panel = if id == "tool_falloff" { l.tools } else { l.tabs };
        assert!(
            r.left() >= panel.left() && r.right() <= panel.right(),
            "{id}: {r:?} is cut by its panel {panel:?}"
        );
        // As wide as the panel allows: all of it but the margins, the scroll bar's room and
        // the y axis' labels (left of the plot's frame).
        assert!(r.width() >= panel.width() - 80.0, "{id}: {r:?} in {panel:?}");
    }
}

#[test]
fn the_heatmap_legend_is_in_the_tool_panel_outside_the_viewport() {
    let ui = SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    let mut h = harness(ui);
    h.run_steps(2);
    assert_eq!(h.state().layout.legend, None, "shaded: no legend");
    h.state_mut().view = View::Heatmap;
    h.run_steps(3);
    let l = h.state().layout.clone();
    let legend = l.legend.expect("a legend with the heatmap");
    assert!(l.tools.contains_rect(legend), "{legend:?} in {:?}", l.tools);
    assert!(!legend.intersects(l.viewport), "{legend:?} over the viewport {:?}", l.viewport);
    // At rest the scale is its floor, 1 cm.
    assert_eq!(h.state().heat_scale_m, Some(0.01));
    assert!(h.query_by_label("0.010 m").is_some(), "the full scale is labelled");
    assert!(h.query_by_label("0 m").is_some());
    // The tool panel keeps its width with the legend too.
    assert!(near(l.tools.width(), TOOLS_WIDTH), "{:?}", l.tools);
}
