//! Words a person reads (issue 15, point 6, what was left): the Tuning panel's numbers had no
//! unit (`random min 0.02`, `damage 600`, a falloff's `intensity 0.2`: a fraction of what?),
//! the tables' cells said nothing when hovered, and the Calibration tab was a grid of bare
//! numbers (`470 mm\n0.470`) under `ou 0` … headers, with its picture only as wide as the
//! panel.
//!
//! Now every numeric field carries its unit (m, m/s, N·s, HP, % of MaxBoneOffset, …), every
//! table cell hovers with what it is, its unit and its default, the calibration grid is
//! labelled by corner position and table key with its values in mm, and Open large shows the
//! sheet in its own window at full size.

use dentlab::sandbox::calibration::SHEET_SIZE;
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::{SHEET_WINDOW, SandboxUi, Tab, cell_value};
use egui::accesskit::Role;
use egui_kittest::Harness;

mod sandbox_support;
use egui_kittest::kittest::{NodeT, Queryable, by};

fn tuning() -> Harness<'static, SandboxUi> {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.tab = Tab::Tuning;
    // Tall enough that every section opened below is on screen.
    let mut h = sandbox_support::harness_sized(ui, 1400.0, 6000.0);
    h.run_steps(2);
    for section in ["Explosions", "Light impacts", "Projectiles", "Blocks"] {
        h.get_by_label(section).click();
        h.run_steps(2);
    }
    // Past the sections' opening animation: everything in them is laid out.
    h.run_steps(30);
    h
}

/// The value text beside the slider labelled `label` (its number field), for every such slider.
fn slider_values(h: &Harness<'static, SandboxUi>, label: &str) -> Vec<String> {
    let sliders: Vec<_> = h.query_all(by().role(Role::Slider).label(label)).collect();
    assert!(!sliders.is_empty(), "no slider {label:?}");
    sliders
        .iter()
        .map(|s| {
            let parent = s.parent().expect("a slider sits in its row");
            let field = parent
                .children()
                .find(|c| c.accesskit_node().role() == Role::SpinButton)
                .unwrap_or_else(|| panic!("slider {label:?} has a number field"));
            field.value().unwrap_or_default()
        })
        .collect()
}

#[test]
fn every_tuning_slider_listed_shows_its_unit() {
    let h = tuning();
    // (the slider's label, the unit its value ends with), by hand from docs/configuration.md.
    let expected = [
        ("MaxBoneOffset", " m"),
        ("min bone gap", " m"),
        ("random min", " % of MaxBoneOffset"),
        ("random max", " % of MaxBoneOffset"),
        // Each explosion type's.
        ("radius", " m"),
        ("damage", " HP"),
        ("intensity", " % of MaxBoneOffset"),
        ("dent radius", " m"),
        ("dent max", " % of MaxBoneOffset"),
    ];
    for (label, unit) in expected {
        for v in slider_values(&h, label) {
            assert!(v.ends_with(unit), "{label}: {v:?} lacks {unit:?}");
        }
    }
    // The shipped values, as shown: MaxBoneOffset 1 m, the random pass from 2 % (0.02).
    let max = slider_values(&h, "MaxBoneOffset");
    assert!(max[0].starts_with('1') && max[0].ends_with(" m"), "{max:?}");
    let min = slider_values(&h, "random min");
    assert_eq!(min[0], "2 % of MaxBoneOffset");
    // Three explosion types, each radius in metres.
    assert_eq!(slider_values(&h, "radius").len(), 3);
}

#[test]
fn every_number_field_listed_shows_its_unit() {
    let h = tuning();
    // (what its text starts with, what it ends with): the shipped light-impact thresholds
    // and a projectile's fields.
    let expected = [
        ("cosmetic from 500", " N·s"),
        ("full dent at 5000", " N·s"),
        ("damage from 8000", " N·s"),
        ("damage 0.1", " HP per N·s"),
        ("speed 400", " m/s"),
        ("range 800", " m"),
        ("dent radius 0.75", " m"),
        ("damage 60", " HP"),
        ("k 2", " % of MaxBoneOffset"),
    ];
    let values: Vec<String> =
        h.query_all(by().role(Role::SpinButton)).filter_map(|n| n.value()).collect();
    for (start, unit) in expected {
        assert!(
            values.iter().any(|v| v.starts_with(start) && v.ends_with(unit)),
            "no field {start}…{unit} in {values:?}"
        );
    }
    // The warhead explosion type: 5000 HP at the centre, intensity 0.5 shown as 50 %.
    assert!(values.iter().any(|v| v == "5000 HP"), "{values:?}");
    assert!(values.iter().any(|v| v == "50 % of MaxBoneOffset"), "{values:?}");
    // The block table: light armour 2.5 m has 1000 HP and resistance 20 % (0.2).
    assert!(values.iter().any(|v| v == "1000 HP"), "{values:?}");
    assert!(values.iter().any(|v| v == "20 %"), "{values:?}");
}

#[test]
fn a_tuning_field_hovers_with_what_it_is_and_its_default() {
    let mut h = tuning();
    h.get(by().role(Role::Slider).label("MaxBoneOffset")).hover();
    h.run_steps(40);
    assert!(
        h.query_by_label_contains("the largest offset a bone may take from rest").is_some()
            && h.query_by_label_contains("default 1 m").is_some(),
        "the hover text says what it is and its default"
    );
}

fn calibration(sheet: Option<egui::TextureId>) -> Harness<'static, SandboxUi> {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.tab = Tab::Calibration;
    let mut h = Harness::builder()
        .with_accessibility_check(false)
        .with_size([1600.0, 1000.0])
        .build_ui_state(
            move |ui, state: &mut SandboxUi| {
                state.logic(0.0, 0.0);
                state.show(ui, None, None, sheet);
            },
            ui,
        );
    h.run_steps(2);
    h
}

#[test]
fn the_calibration_grid_labels_positions_and_keys_and_its_cells_hover_with_units() {
    let mut h = calibration(None);
    for header in ["ou 0", "ou 1", "ou 2", "ou 3", "ov 0", "ov 1", "ov 2", "ov 3"] {
        h.get_by_label(header);
    }
    // Position (1, 2) (entry 1 · 4 + 2) uses key (1, 2): its cell names the key and gives
    // both displacements in mm.
    let (e, max) = {
        let ui = h.state();
        (ui.sheet[6], ui.draft.bone_deformation.max_bone_offset_m)
    };
    assert_eq!((e.position, e.key), ((1, 2), (1, 2)));
    let text = cell_value(&e, max);
    assert!(
        text.starts_with("key (1, 2)\n") && text.contains(" mm\nmodel ") && text.ends_with(" mm")
    );
    h.get_by_label(&text).hover();
    h.run_steps(40);
    let tip = h.get_by_label_contains("ou 1 / ov 2 — key (1, 2)");
    let tip = tip.accesskit_node().label().or_else(|| tip.value()).unwrap_or_default();
    assert!(tip.contains(&format!("{:.1} mm", e.measured_m * 1000.0)), "{tip}");
    assert!(tip.contains("× MaxBoneOffset") && tip.contains("default table: "), "{tip}");
    // Position (2, 1) mirrors to the same key.
    let mirrored = h.state().sheet[2 * 4 + 1];
    assert_eq!(mirrored.key, (1, 2));
}

#[test]
fn open_large_opens_the_sheet_in_its_own_window_at_full_size() {
    let mut h = calibration(Some(egui::TextureId::User(7)));
    assert!(h.query_by_label(SHEET_WINDOW).is_none());
    h.get_by_label("Open large").click();
    h.run_steps(4);
    h.get_by_label(SHEET_WINDOW);
    assert!(h.state().sheet_large);
    // The picture in the window at its full 960 × 720 (the tab's own copy is panel-wide).
    let widest =
        h.query_all(by().role(Role::Image)).map(|n| n.rect().width()).fold(0.0f32, f32::max);
    assert!((widest - SHEET_SIZE.0 as f32).abs() < 40.0, "widest picture {widest} px");
    // Without a picture yet, the window says why.
    let mut h = calibration(None);
    h.get_by_label("Open large").click();
    h.run_steps(4);
    h.get_by_label(SHEET_WINDOW);
    h.get_by_label_contains("no picture yet");
}
