//! Views that can be compared (issue 15, point 5) and the A/B diff with A and B named
//! (point 6):
//! - With A/B side by side, Frame (F) framed the grids for the whole viewport's aspect: each
//!   half is half as wide, so the hull ran off both halves' sides.
//! - The compare panel said "A hash …" and "B hash …" but never what A and B were, and a
//!   setting's row gave bare numbers (`max_bone_offset_m: A 0.5 · B 1`).
//!
//! Now Frame fits the sphere round A's and B's grids into the narrower field of view of one
//! half; the panel names A ("the live run (scenario NAME, tick T)") and B ("snapshot of A at
//! tick T" or its file), and each row gives both values with their unit.

use dentlab::render::renderer::world_bounds_m;
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::{SandboxUi, Tab};
use dentlab::sandbox::view::{OrbitCamera, project};
use egui_kittest::Harness;

mod sandbox_support;
use egui_kittest::kittest::Queryable;
use glam::Vec3;

/// A harness whose viewport has pictures (as with a GPU), B's beside A's when side by side.
fn with_pictures(ui: SandboxUi) -> Harness<'static, SandboxUi> {
    Harness::builder().with_accessibility_check(false).with_size([1400.0, 900.0]).build_ui_state(
        |ui, state: &mut SandboxUi| {
            state.logic(0.0, 0.0);
            state.show(ui, Some(egui::TextureId::User(1)), Some(egui::TextureId::User(2)), None);
        },
        ui,
    )
}

fn corners((lo, hi): (Vec3, Vec3)) -> Vec<Vec3> {
    (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect()
}

#[test]
fn side_by_side_frame_shows_both_grids_whole_in_each_half() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.tab = Tab::Compare;
    ui.start_compare();
    ui.compare.as_mut().unwrap().side_by_side = true;
    // Zoomed far in: nothing framed.
    ui.orbit.distance = 2.0;
    let mut h = with_pictures(ui);
    h.run_steps(2);
    let pictures = h.state().layout.pictures.clone();
    assert_eq!(pictures.len(), 2, "A and B side by side");
    let half = glam::Vec2::new(pictures[0].width(), pictures[0].height());
    assert!(half.x < half.y, "each half is taller than wide here: {half}");
    h.key_press(egui::Key::F);
    h.run_steps(2);
    let ui = h.state_mut();
    let cam = ui.orbit.camera();
    let a = world_bounds_m(&mut ui.session.built.sim.world).expect("A has blocks");
    let b =
        world_bounds_m(&mut ui.compare.as_mut().unwrap().session.as_mut().unwrap().built.sim.world)
            .expect("B has blocks");
    let mut xs = Vec::new();
    for c in corners(a).into_iter().chain(corners(b)) {
        let p = project(&cam, c, half).expect("in front of the camera");
        assert!(
            p.x >= 0.0 && p.x <= half.x && p.y >= 0.0 && p.y <= half.y,
            "corner {c} projects to {p}, outside the {half} half"
        );
        xs.push(p.x);
    }
    // Framed, not lost: the grids span at least 40 % of the half's width.
    let span =
        xs.iter().cloned().fold(f32::MIN, f32::max) - xs.iter().cloned().fold(f32::MAX, f32::min);
    assert!(span > 0.4 * half.x, "spans {span} of {} px", half.x);
    // The old rule (the whole box in the vertical field of view only) leaves the half.
    let mut old = OrbitCamera { distance: 2.0, ..ui.orbit };
    old.frame(a.0.min(b.0), a.1.max(b.1));
    let outside = corners(a)
        .into_iter()
        .any(|c| project(&old.camera(), c, half).is_none_or(|p| p.x < 0.0 || p.x > half.x));
    assert!(outside, "the test would not tell the rules apart");
}

#[test]
fn the_compare_panel_names_a_and_b_and_each_row_gives_both_values_with_units() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.tab = Tab::Compare;
    let name = ui.session.loaded.scenario.name.clone();
    for _ in 0..2 {
        ui.session.step();
    }
    let mut h = sandbox_support::harness(ui);
    h.run_steps(2);
    h.get_by_label("Snapshot B = now").click();
    h.run_steps(2);
    assert_eq!(h.state().compare.as_ref().unwrap().b_name, "snapshot of A at tick 2");
    assert!(
        h.query_by_label_contains(&format!("A: the live run (scenario {name}, tick 2)")).is_some(),
        "A named"
    );
    assert!(h.query_by_label_contains("B: snapshot of A at tick 2").is_some(), "B named");
    // A's MaxBoneOffset from 1 m to 0.5 m: its row, A's value then B's, in metres.
    h.state_mut().draft.bone_deformation.max_bone_offset_m = 0.5;
    h.run_steps(2);
    h.get_by_label_contains("1 setting(s) differ").click();
    h.run_steps(2);
    h.get_by_label("bone_deformation.max_bone_offset_m: A 0.5 m, B 1 m");

    // B from a configuration file: named by its path.
    let dir = std::env::temp_dir().join(format!("dentlab-issue15-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("b.ron");
    std::fs::write(&file, "(bone_deformation: (max_bone_offset_m: 0.25))").unwrap();
    h.state_mut().config_path = file.display().to_string();
    h.get_by_label("B = file").click();
    h.run_steps(2);
    let b_line = format!("B: {}", file.display());
    assert!(h.query_by_label_contains(&b_line).is_some(), "B named by its file: {b_line}");
    h.get_by_label("bone_deformation.max_bone_offset_m: A 0.5 m, B 0.25 m");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_setting_s_unit_follows_its_field_path() {
    use dentlab::sandbox::ui::unit_of;
    assert_eq!(unit_of("bone_deformation.max_bone_offset_m"), " m");
    assert_eq!(unit_of("projectiles.definitions[missile].speed_mps"), " m/s");
    assert_eq!(unit_of("grid_impact_damage_settings.min_cosmetic_deformation_impulse"), " N·s");
    assert_eq!(unit_of("grid_impact_damage_settings.damage_impulse_threshold"), " N·s");
    assert_eq!(unit_of("grid_impact_damage_settings.damage_per_impulse"), " HP per N·s");
    assert_eq!(unit_of("blocks[light_armor 2.5 m].integrity"), " HP");
    assert_eq!(unit_of("explosion.types[grenade].deformation_intensity"), " × MaxBoneOffset");
    assert_eq!(
        unit_of(
            "cube_grid_deformation.corner_deformation_intensities[(1, 2)].intensities.closer_bone_intensity"
        ),
        " × MaxBoneOffset"
    );
    // Ratios and whole items have none.
    assert_eq!(unit_of("blocks[light_armor 2.5 m].deformation_ratio"), "");
    assert_eq!(unit_of("blocks[light_armor 2.5 m]"), "");
}
