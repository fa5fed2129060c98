//! A/B went stale and misnamed its differences:
//! - Snapshot B, change MaxBoneOffset, press R, step twice: "0 bones differ; largest 0.0000 m"
//!   with both hashes gone, because Reset dropped B and nothing ran it again.
//! - Right after Snapshot it said "0 setting(s) differ" while bones and both hashes differed:
//!   A's configuration had changed mid-run, and nothing said so.
//! - `config_diff` paired the two configurations' RON lines by position, so a list that grew
//!   shifted every later line, and it printed B's value where it said A's.
//!
//! Now B is re-run whenever A's world is rebuilt (Reset included) and follows A tick by tick;
//! settings are compared by field path, A and B named; a configuration A changed mid-run is
//! said in the panel.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::{SandboxUi, SettingDiff, Tab, config_diff};
use dentlab_systems::prelude::*;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

mod sandbox_support;
use sandbox_support::{harness, roof};

fn step(h: &mut Harness<'static, SandboxUi>) {
    h.get_by_label("Step").click();
    h.run_steps(2);
}

fn diff(path: &str, a: Option<&str>, b: Option<&str>) -> SettingDiff {
    SettingDiff { path: path.into(), a: a.map(str::to_string), b: b.map(str::to_string) }
}

#[test]
fn after_reset_b_runs_again_and_follows_a_with_both_hashes() {
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.tab = Tab::Compare;
    let mut h = harness(ui);
    h.run_steps(2);
    h.get_by_label("Snapshot B = now").click();
    h.run_steps(2);
    // Change MaxBoneOffset of A (1 m shipped) to 0.5 m, as the Tuning slider does.
    h.state_mut().draft.bone_deformation.max_bone_offset_m = 0.5;
    h.run_steps(2);
    h.key_press(egui::Key::R);
    h.run_steps(3);
    // A tuning change is work not exported: Reset asks first; its own Reset confirms.
    h.get_all_by_label("Reset").last().unwrap().click();
    h.run_steps(2);
    step(&mut h);
    step(&mut h);
    let ui = h.state();
    assert_eq!(ui.session.tick(), 2);
    let c = ui.compare.as_ref().expect("comparing");
    let b = c.session.as_ref().expect("B runs again after the reset");
    assert_eq!(b.tick(), 2, "B follows A");
    // Both hashes are shown, each with its tick; nothing has happened to the hull, so no
    // bone differs.
    let a_line = format!("A hash {:#018x} (tick 2)", ui.session.hash);
    let b_line = format!("B hash {:#018x} (tick 2)", b.hash);
    assert!(h.query_by_label_contains(&a_line).is_some(), "A's hash is shown: {a_line}");
    assert!(h.query_by_label_contains(&b_line).is_some(), "B's hash is shown: {b_line}");
    assert!(h.query_by_label_contains("0 bones differ; largest |A − B| 0.0000 m").is_some());
    // The one setting, by path, A's value then B's.
    assert_eq!(
        config_diff(ui.session.config(), &c.config),
        [diff("bone_deformation.max_bone_offset_m", Some("0.5"), Some("1"))]
    );
    assert!(h.query_by_label_contains("1 setting(s) differ (A · B)").is_some());

    // A destroyed block now dents A and B differently (half the offset in A).
    h.state_mut().tool = Tool::Destroy;
    h.state_mut().click(&roof(12, 8));
    h.run_steps(2);
    let ui = h.state();
    assert_eq!(ui.session.tick(), 3);
    let c = ui.compare.as_ref().expect("comparing");
    assert_eq!(c.session.as_ref().expect("B").tick(), 3);
    assert!(c.deltas.first().is_some_and(|d| d.1 > 1e-3), "{:?}", c.deltas.first());
    assert_ne!(c.session.as_ref().expect("B").hash, ui.session.hash);
}

#[test]
fn right_after_snapshot_the_panel_says_a_changed_its_configuration_mid_run() {
    let mut ui =
        SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None);
    ui.tab = Tab::Compare;
    ui.tool = Tool::Destroy;
    // A destroyed block under the shipped configuration (tick 1), then MaxBoneOffset halved
    // from tick 3 on.
    ui.click(&roof(12, 8));
    let mut h = harness(ui);
    h.run_steps(2);
    step(&mut h);
    h.state_mut().draft.bone_deformation.max_bone_offset_m = 0.5;
    h.run_steps(2);
    step(&mut h);
    step(&mut h);
    assert_eq!(h.state().session.tick(), 4);
    h.get_by_label("Snapshot B = now").click();
    h.run_steps(2);
    let ui = h.state();
    let c = ui.compare.as_ref().expect("comparing");
    // The same settings now…
    assert_eq!(config_diff(ui.session.config(), &c.config), []);
    assert!(h.query_by_label_contains("0 setting(s) differ").is_some());
    // …but B ran 0.5 m from tick 0, A only from tick 3: the destroyed block's dent differs.
    assert!(c.deltas.first().is_some_and(|d| d.1 > 1e-3), "{:?}", c.deltas.first());
    assert_ne!(c.session.as_ref().expect("B").hash, ui.session.hash);
    assert!(
        h.query_by_label_contains("A's configuration changed during this run (from tick 3)")
            .is_some(),
        "the panel explains why bones differ"
    );
}

#[test]
fn settings_are_compared_by_field_path_so_a_grown_list_shifts_nothing() {
    let a = SimulationConfiguration::standard();
    let mut b = a.clone();
    // B gets a new explosion type in the middle of the list and a larger grenade.
    let mut mortar = b.explosion.types[1].clone();
    mortar.name = "mortar".into();
    b.explosion.types.insert(1, mortar);
    b.explosion.types[2].radius_m = 4.0;
    b.bone_deformation.min_bone_gap_m = 0.2;
    let got = config_diff(&a, &b);
    assert_eq!(
        got,
        [
            diff("bone_deformation.min_bone_gap_m", Some("0.1"), Some("0.2")),
            diff("explosion.types[grenade].radius_m", Some("3"), Some("4")),
            diff(
                "explosion.types[mortar]",
                None,
                Some(
                    "(damage: 600, deformation_intensity: 0.2, falloff: Quadratic, name: mortar, radius_m: 3)"
                )
            ),
        ]
    );
    assert_eq!(
        got[1].to_string(),
        "explosion.types[grenade].radius_m: A 3 m, B 4 m",
        "A's value first, then B's"
    );
    // Block types are named by name and size.
    let mut c = a.clone();
    let i = c.blocks.iter().position(|d| d.name == "light_armor").expect("light armour");
    let size = f32::from(c.blocks[i].size);
    c.blocks[i].integrity += 1.0;
    let got = config_diff(&a, &c);
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!(got[0].path, format!("blocks[light_armor {size} m].integrity"));
    // Nothing differs from itself.
    assert_eq!(config_diff(&a, &a), []);
}
