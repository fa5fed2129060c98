//! The heatmap coloured |offset| only on the largest offset of the moment, so two pictures
//! (two ticks, two runs) never compared colour for colour, and the cause view had no legend.
//! Now the legend's menu chooses the scale: auto, fixed at `MaxBoneOffset`, or a length typed
//! in metres; the legend names the scale with its units, and the cause view has a legend of
//! trigger colours.

use dentlab::render::View;
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::{HeatScale, SandboxUi};
use egui_kittest::kittest::Queryable;

mod sandbox_support;
use sandbox_support::{harness, roof};

fn heatmap_ui() -> SandboxUi {
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.view = View::Heatmap;
    ui
}

#[test]
fn fixed_scale_is_max_bone_offset_whatever_the_dents() {
    let mut h = harness(heatmap_ui());
    h.run_steps(2);
    // Auto on an undamaged hull: the 1 cm floor.
    assert_eq!(h.state().heat_scale_choice, HeatScale::Auto);
    assert_eq!(h.state().heat_scale_m, Some(0.01));
    assert_eq!(h.state().fixed_heat_scale(), None);
    h.get_by_label("red at the largest offset now, 0.010 m");
    h.get_by_label("heatmap scale").click();
    h.run_steps(2);
    h.get_by_label("0 … MaxBoneOffset").click();
    h.run_steps(3);
    assert_eq!(h.state().heat_scale_choice, HeatScale::MaxBoneOffset);
    // The built-in scenario keeps the default MaxBoneOffset, 1 m.
    assert_eq!(h.state().session.config().bone_deformation.max_bone_offset_m, 1.0);
    assert_eq!(h.state().heat_scale_m, Some(1.0));
    assert_eq!(h.state().fixed_heat_scale(), Some(1.0));
    h.get_by_label("red at MaxBoneOffset, 1.00 m");
    h.get_by_label("1.00 m");
    // A dent does not move a fixed scale (auto would follow the largest offset).
    h.state_mut().tool = Tool::Destroy;
    h.state_mut().click(&roof(12, 8));
    h.run_steps(2);
    assert_eq!(h.state().session.tick(), 1);
    assert_eq!(h.state().heat_scale_m, Some(1.0));
    // Back to auto: the largest offset after the destroy.
    h.state_mut().heat_scale_choice = HeatScale::Auto;
    h.run_steps(2);
    let auto = h.state().heat_scale_m.expect("heatmap on");
    assert!(auto > 0.01 && auto <= 1.0, "{auto}");
}

#[test]
fn a_typed_scale_is_used_and_a_bad_one_is_refused() {
    let mut h = harness(heatmap_ui());
    h.run_steps(2);
    h.get_by_label("heatmap scale").click();
    h.run_steps(2);
    h.get_by_label("typed (m)").click();
    h.run_steps(3);
    // The field starts at 0.25 m.
    assert_eq!(h.state().heat_scale_m, Some(0.25));
    let field = h.get_by_label("heatmap scale in metres");
    field.focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.run_steps(1);
    h.get_by_label("heatmap scale in metres").type_text("0.4");
    h.run_steps(3);
    assert_eq!(h.state().heat_typed, "0.4");
    assert_eq!(h.state().fixed_heat_scale(), Some(0.4));
    assert_eq!(h.state().heat_scale_m, Some(0.4));
    h.get_by_label("0.400 m");
    // Not a length above 0: refused, the last good one kept and said.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.run_steps(1);
    h.get_by_label("heatmap scale in metres").type_text("-2");
    h.run_steps(3);
    assert_eq!(h.state().heat_scale_m, Some(0.4));
    h.get_by_label("expected a length in metres above 0; using 0.400 m");
}

#[test]
fn the_cause_view_has_a_legend_of_trigger_colours() {
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.view = View::Cause;
    let mut h = harness(ui);
    h.run_steps(2);
    let legend = h.state().layout.legend.expect("a legend in the cause view");
    assert!(legend.width() > 0.0);
    h.get_by_label("Cause: the trigger that last moved each bone");
    for name in ["destruction", "explosion", "projectile", "light impact", "repair", "never moved"]
    {
        h.get_by_label(name);
    }
    // The colours are the shader's (sRGB of its linear values).
    assert_eq!(dentlab::render::legend::cause_colour(1), [243, 124, 108]);
}

mod render_support;

/// The renderer's side: a fixed scale equal to the auto one draws the same picture, bit for
/// bit; `MaxBoneOffset` (1 m, over three times the dent) draws the dent cooler (less red).
#[test]
fn the_renderer_draws_the_heatmap_on_the_scale_it_is_given() {
    use dentlab::render::renderer::{heat_scale, largest_offset};
    let Some(gpu) =
        dentlab::render::gpu_or_skip("the_renderer_draws_the_heatmap_on_the_scale_it_is_given")
    else {
        return;
    };
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.tool = Tool::Destroy;
    ui.click(&roof(12, 8));
    let config = ui.session.config().clone();
    let cam = ui.orbit.camera();
    let world = &mut ui.session.built.sim.world;
    let auto = heat_scale(largest_offset(world));
    assert!(auto > 0.01 && auto < 1.0 / 3.0, "{auto}");
    let mut r = render_support::renderer(gpu, &config);
    r.draw_legend(false);
    let size = (320, 240);
    let a = r.frame(world, &cam, View::Heatmap, size);
    r.set_heat_scale(Some(auto));
    let same = r.frame(world, &cam, View::Heatmap, size);
    assert!(a == same, "a fixed scale equal to the auto one draws the same picture");
    r.set_heat_scale(Some(1.0));
    let fixed = r.frame(world, &cam, View::Heatmap, size);
    let reddest = |img: &image::RgbaImage| img.pixels().map(|p| p.0[0]).max().unwrap_or(0);
    assert!(
        reddest(&fixed) < reddest(&a),
        "on 0 … 1 m the dent is less red: {} vs {}",
        reddest(&fixed),
        reddest(&a)
    );
}
