//! Words a person reads (issue 15, point 6): Inspect said `last moved by Some(Destruction)`
//! and named triggers and coordinates as Rust prints them (`[3, 4, 5]`, `Impact`), with no unit.

use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::{SandboxUi, Tab};
use dentlab::scenario::load_scenario;
use dentlab_systems::prelude::*;
use egui_kittest::kittest::Queryable;
use std::path::Path;

mod sandbox_support;
use sandbox_support::harness;

#[test]
fn inspect_says_what_moved_a_bone_in_words_and_its_place_with_units() {
    // hole_in_wall destroys blocks and nothing else: every moved bone was last moved by
    // destruction.
    let loaded = load_scenario(Path::new("scenarios/hole_in_wall.ron")).unwrap();
    let mut ui = SandboxUi::new(Session::new(loaded, None, None).unwrap(), None);
    for _ in 0..3 {
        ui.session.step();
    }
    let e = ui.session.grid_entity(GridId(0)).unwrap();
    let (b, _) = ui.session.built.sim.bones(e).iter_nonzero().next().expect("a dented bone");
    ui.inspected = Some((GridId(0), b));
    ui.tab = Tab::Inspect;
    let mut h = harness(ui);
    h.run_steps(2);
    h.get_by_label("last moved by destruction");
    let place = format!(
        "grid 0 bone ({}, {}, {}) (1 m lattice; at ({}, {}, {}) m)",
        b.x, b.y, b.z, b.x, b.y, b.z
    );
    h.get_by_label(&place);
    // The per-trigger rows name each trigger in words (the cost table below may too).
    for name in ["destruction", "explosion", "projectile", "light impact", "repair"] {
        assert!(h.query_all_by_label(name).next().is_some(), "{name}");
    }
    assert!(h.query_by_label_contains("Some(").is_none());
}

#[test]
fn a_table_value_changed_from_its_default_is_marked_and_every_cell_says_what_it_is() {
    use dentlab::sandbox::default_scenario;
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.tab = Tab::Tuning;
    // Entry (1, 2)'s corner from the seed's 0.8 to 0.4.
    let e = ui
        .draft
        .cube_grid_deformation
        .corner_deformation_intensities
        .iter_mut()
        .find(|e| e.offset == (1, 2))
        .unwrap();
    e.intensities.corner_bone_intensity = 0.4;
    let mut h = harness(ui);
    h.run_steps(2);
    // The changed value shows with its mark; the seed's 0.3 beside it is unchanged, unmarked.
    h.get_by_value("• 0.400");
    assert!(h.query_by_value("• 0.300").is_none());
    assert_eq!(h.query_all_by_value("0.300").count(), 1);
}
