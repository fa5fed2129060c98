//! Tuning › Explosions' falloff menus never opened (warhead, grenade): `falloff_combo` stripped
//! the `##i` from the label and used what was left as the id, so every explosion type's menu
//! had the same id and clicking one did not open it. Each type's menu now has its own id: each
//! opens, and a choice in one changes only that type.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::{SandboxUi, Tab};
use dentlab_systems::prelude::*;
use egui_kittest::kittest::Queryable;

mod sandbox_support;
use sandbox_support::harness_sized;

fn falloffs(ui: &SandboxUi) -> Vec<(String, Falloff)> {
    ui.draft.explosion.types.iter().map(|t| (t.name.clone(), t.falloff.clone())).collect()
}

#[test]
fn each_explosion_types_falloff_menu_opens_and_changes_only_that_type() {
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.tab = Tab::Tuning;
    // Tall enough that Tuning shows Explosions without scrolling.
    let mut h = harness_sized(ui, 1400.0, 3000.0);
    h.run_steps(2);
    h.get_by_label("Explosions").click();
    h.run_steps(3);
    // The shipped types, as configured.
    assert_eq!(
        falloffs(h.state()),
        [
            ("warhead".to_string(), Falloff::Linear),
            ("grenade".to_string(), Falloff::Quadratic),
            ("missile_warhead".to_string(), Falloff::Smoothstep),
        ]
    );
    // One menu per type, each labelled "falloff".
    assert_eq!(h.get_all_by_label("falloff").count(), 3);

    // The grenade's menu (the second) opens; InverseSquare is chosen there.
    h.get_all_by_label("falloff").nth(1).expect("the grenade's menu").click();
    h.run_steps(3);
    h.get_by_label("InverseSquare").click();
    h.run_steps(3);
    assert_eq!(
        falloffs(h.state()),
        [
            ("warhead".to_string(), Falloff::Linear),
            ("grenade".to_string(), Falloff::InverseSquare { min_radius_m: 1.0 }),
            ("missile_warhead".to_string(), Falloff::Smoothstep),
        ]
    );

    // The warhead's menu (the first) opens too; Quadratic is chosen there.
    h.get_all_by_label("falloff").next().expect("the warhead's menu").click();
    h.run_steps(3);
    h.get_by_label("Quadratic").click();
    h.run_steps(3);
    assert_eq!(
        falloffs(h.state()),
        [
            ("warhead".to_string(), Falloff::Quadratic),
            ("grenade".to_string(), Falloff::InverseSquare { min_radius_m: 1.0 }),
            ("missile_warhead".to_string(), Falloff::Smoothstep),
        ]
    );

    // And the third.
    h.get_all_by_label("falloff").nth(2).expect("the missile warhead's menu").click();
    h.run_steps(3);
    h.get_by_label("Linear").click();
    h.run_steps(3);
    assert_eq!(h.state().draft.explosion.types[2].falloff, Falloff::Linear);
    assert_eq!(h.state().draft.explosion.types[0].falloff, Falloff::Quadratic);

    // The draft is valid, so the live configuration takes every choice.
    let live: Vec<Falloff> =
        h.state().session.config().explosion.types.iter().map(|t| t.falloff.clone()).collect();
    assert_eq!(
        live,
        [Falloff::Quadratic, Falloff::InverseSquare { min_radius_m: 1.0 }, Falloff::Linear]
    );
}
