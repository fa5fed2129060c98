//! Before a click nothing showed what a tool would touch: the block to destroy, the cell a
//! block would be placed in, the blocks a round would go through, the impact's band, the
//! throw's flight, the blocks an explosion would destroy. Nor were rounds and thrown bodies
//! drawn in flight. Now every tool previews its action under the cursor (as data,
//! [`SandboxUi::preview`], from the rules' own functions), and bodies in flight are listed
//! and drawn every frame ([`SandboxUi::in_flight`]). The expectations below are worked out by
//! hand from the built-in hull (scenarios/sandbox.ron): 1 m light armour (integrity
//! 1000 · 0.4² = 160) from cell (0, 0, 10), hollow, its roof the cell layers z = 22 ..= 25
//! (5.5 .. 6.5 m), on a keel of 2.5 m heavy armour (integrity 4000) filling z = 0 .. 2.5 m.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::{Body, ImpactBand, Mark, Preview, SandboxUi, preview_of};
use dentlab::sandbox::view::Hit;
use dentlab_components::grid::GridId;
use egui_kittest::kittest::Queryable;
use glam::{IVec3, Vec3};

mod sandbox_support;
use sandbox_support::{harness, hit_at, roof};

fn new_ui() -> SandboxUi {
    SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None)
}

/// Roof cell (12, 8, 25): the top face's middle is (3.125, 2.125, 6.5) m.
fn target() -> Hit {
    roof(12, 8)
}

/// An eye straight above the target, so a round or a body flies along −z.
fn above() -> Vec3 {
    Vec3::new(3.125, 2.125, 20.0)
}

fn preview(ui: &mut SandboxUi, tool: Tool, hit: &Hit, eye: Vec3) -> Preview {
    let config = ui.session.config().clone();
    preview_of(tool, &ui.params, hit, eye, &config, &mut ui.session.built.sim.world)
        .expect("a preview")
}

/// (min cell, mark, number) of every outline.
fn boxes(p: &Preview) -> Vec<(IVec3, Mark, Option<u32>)> {
    p.outlines.iter().map(|o| (o.min_cell, o.mark, o.number)).collect()
}

/// The 1 m roof block holding cell (12, 8, 25): cells 12..16, 8..12, 22..26.
const ROOF_BLOCK: IVec3 = IVec3::new(12, 8, 22);

#[test]
fn the_block_tools_outline_the_whole_block_hit_and_say_its_type_size_and_integrity() {
    let mut ui = new_ui();
    for tool in [Tool::Destroy, Tool::Remove, Tool::Grind, Tool::Damage, Tool::Repair] {
        let p = preview(&mut ui, tool, &target(), above());
        let mark = if tool == Tool::Destroy { Mark::Destroyed } else { Mark::Target };
        assert_eq!(boxes(&p), vec![(ROOF_BLOCK, mark, None)], "{tool:?}");
        // The whole 1 m block, not the one cell: 3 .. 4, 2 .. 3, 5.5 .. 6.5 m.
        assert_eq!(p.outlines[0].min_m, Vec3::new(3.0, 2.0, 5.5));
        assert_eq!(p.outlines[0].max_m, Vec3::new(4.0, 3.0, 6.5));
        assert!(p.label.starts_with("light_armor 1 m, integrity 160 of 160"), "{}", p.label);
        assert!(p.ok);
    }
    // Damage 100 of 160 leaves 60; 200 destroys it.
    ui.params.damage = 100.0;
    assert!(
        preview(&mut ui, Tool::Damage, &target(), above()).label.ends_with("damage 100: 60 left")
    );
    ui.params.damage = 200.0;
    let p = preview(&mut ui, Tool::Damage, &target(), above());
    assert!(p.label.ends_with("damage 200: destroyed"), "{}", p.label);
    // A cell with no block: nothing to act on, said in red.
    let p = preview(&mut ui, Tool::Destroy, &hit_at(IVec3::new(12, 8, 30)), above());
    assert!(!p.ok && p.outlines.is_empty() && p.label.starts_with("no block at cell"));
}

#[test]
fn place_shows_a_ghost_on_the_face_clicked_and_red_with_why_where_a_block_is() {
    let mut ui = new_ui();
    // 1 m on the roof: the cell just above (12, 8, 26), snapped to 4 cells in x and y,
    // kept above the face in z.
    let p = preview(&mut ui, Tool::Place, &target(), above());
    assert_eq!(boxes(&p), vec![(IVec3::new(12, 8, 26), Mark::Ghost, None)]);
    assert_eq!(p.outlines[0].min_m, Vec3::new(3.0, 2.0, 6.5));
    assert_eq!(p.outlines[0].max_m, Vec3::new(4.0, 3.0, 7.5));
    assert!(p.ok);
    // A 0.25 m block on the hull's +x face at cell (39, 5, 15) would go in cell (40, 5, 15),
    // inside the wall of 0.5 m blocks from (40, 0, 10): the one with its minimum at
    // (40, 4, 14).
    ui.params.place_size = dentlab_components::block::BlockSize::Quarter;
    let side = Hit {
        grid: GridId(0),
        cell: IVec3::new(39, 5, 15),
        point: Vec3::new(10.0, 1.375, 3.875),
        normal: Vec3::X,
        distance: 10.0,
    };
    let p = preview(&mut ui, Tool::Place, &side, Vec3::new(30.0, 1.375, 3.875));
    assert_eq!(boxes(&p), vec![(IVec3::new(40, 5, 15), Mark::Refused, None)]);
    assert!(!p.ok);
    assert!(
        p.label.contains("occupied by the light_armor 0.5 m at cell")
            && p.label.contains("40")
            && p.label.contains("14"),
        "{}",
        p.label
    );
    // Past the coordinate limit (±2²⁰ cells): red where it would have gone, with the limit.
    let far = Hit { cell: IVec3::new(2_000_000_000, 0, 0), ..target() };
    let p = preview(&mut ui, Tool::Place, &far, above());
    assert!(!p.ok);
    assert_eq!(boxes(&p), vec![(IVec3::new(2_000_000_000, 0, 1), Mark::Refused, None)]);
    assert!(p.label.contains("must be within ±1048576 cells"), "{}", p.label);
}

#[test]
fn shoot_follows_the_round_through_the_blocks_it_would_destroy_to_where_it_stops() {
    let mut ui = new_ui();
    // small_caliber: 60 damage into a 160 block: it stops in the roof, 3 m from its origin
    // (the origin is 3 m in front of the face).
    let p = preview(&mut ui, Tool::Shoot, &target(), above());
    assert_eq!(boxes(&p), vec![(ROOF_BLOCK, Mark::Hit, Some(1))]);
    let stop = p.point.expect("a stop");
    assert!((stop - Vec3::new(3.125, 2.125, 6.5)).length() < 1e-3, "{stop}");
    assert_eq!(p.path.len(), 2);
    assert!((p.path[0] - Vec3::new(3.125, 2.125, 9.5)).length() < 1e-4);
    // large_caliber: 800 destroys the roof (160, 640 left) and the floor (1 m block at
    // (12, 8, 10), 480 left), and stops in the keel's 2.5 m block at (10, 0, 0) (4000).
    ui.params.projectile = "large_caliber".into();
    let p = preview(&mut ui, Tool::Shoot, &target(), above());
    assert_eq!(
        boxes(&p),
        vec![
            (ROOF_BLOCK, Mark::Destroyed, Some(1)),
            (IVec3::new(12, 8, 10), Mark::Destroyed, Some(2)),
            (IVec3::new(10, 0, 0), Mark::Hit, Some(3)),
        ]
    );
    assert_eq!(p.destroyed, 2);
    // It stops on the keel's top face, z = 2.5 m.
    let stop = p.point.expect("a stop");
    assert!((stop - Vec3::new(3.125, 2.125, 2.5)).length() < 1e-3, "{stop}");
    assert!(p.label.contains("3 block(s) hit, 2 destroyed"), "{}", p.label);
}

#[test]
fn a_missile_stops_at_its_first_hit_and_marks_what_its_warhead_would_destroy() {
    let mut ui = new_ui();
    // missile: 50 casing damage leaves the roof block 110 of 160; its warhead
    // (missile_warhead: radius 4 m, damage 400, smoothstep) explodes at the hit point
    // (3.125, 2.125, 6.5). 400 · f(d / 4) ≥ 160 needs f ≥ 0.4: d ≤ 2.27 m (3x² − 2x³ = 0.6 at
    // x = 0.567). The struck block (centre 0.73 m away: f = 0.91, 365 ≥ 110) and its
    // neighbour at (8, 8, 22) (0.88 m) go; the roof block at (0, 8, 22), centre (0.5, 2.5, 6)
    // m, 2.70 m away, stays.
    ui.params.projectile = "missile".into();
    let p = preview(&mut ui, Tool::Shoot, &target(), above());
    assert_eq!(p.outlines[0].min_cell, ROOF_BLOCK);
    assert_eq!((p.outlines[0].mark, p.outlines[0].number), (Mark::Hit, Some(1)));
    let blast: Vec<IVec3> = p.outlines[1..].iter().map(|o| o.min_cell).collect();
    assert!(blast.contains(&IVec3::new(8, 8, 22)), "{blast:?}");
    assert!(!blast.contains(&IVec3::new(0, 8, 22)), "{blast:?}");
    assert!(p.outlines[1..].iter().all(|o| o.mark == Mark::Destroyed && o.number.is_none()));
    assert!(p.label.contains("its warhead explodes there (radius 4 m)"), "{}", p.label);
    let stop = p.point.expect("a stop");
    assert!((stop - target().point).length() < 1e-3);
}

#[test]
fn impact_shows_the_point_the_normal_and_which_band_of_the_curve_the_impulse_is_in() {
    let mut ui = new_ui();
    let s = ui.session.config().grid_impact_damage_settings.clone();
    let band = |ui: &mut SandboxUi, j: f32| {
        ui.params.impulse = j;
        let p = preview(ui, Tool::Impact, &target(), above());
        assert_eq!(p.point, Some(target().point));
        assert_eq!(p.normal, Some(Vec3::Z));
        p.band.expect("a band")
    };
    assert_eq!(band(&mut ui, s.min_cosmetic_deformation_impulse * 0.5), ImpactBand::Nothing);
    let mid = (s.min_cosmetic_deformation_impulse + s.max_cosmetic_deformation_impulse) * 0.5;
    assert_eq!(band(&mut ui, mid), ImpactBand::Cosmetic(0.5));
    let above_max = (s.max_cosmetic_deformation_impulse + s.damage_impulse_threshold) * 0.5;
    assert_eq!(band(&mut ui, above_max), ImpactBand::Clamped);
    let j = s.damage_impulse_threshold;
    assert_eq!(band(&mut ui, j), ImpactBand::Damage(j * s.damage_per_impulse));
}

#[test]
fn throw_follows_the_body_tick_by_tick_to_where_it_lands() {
    let mut ui = new_ui();
    // 200 kg, 0.5 m, 20 m/s, restitution 0.2, straight down from 3.5 m above the face: the
    // centre starts at z = 10 m and touches the roof when it reaches 7 m: 3 m at 1/3 m a
    // tick (60 Hz), the 9th tick (a sub-step's rounding may make it the 10th). The impulse
    // is (1 + 0.2) · 200 · 20 = 4800 N·s.
    let p = preview(&mut ui, Tool::Throw, &target(), above());
    let land = p.point.expect("lands");
    assert_eq!(land, Vec3::new(3.125, 2.125, 6.5));
    assert_eq!(p.normal, Some(Vec3::Z));
    assert!((p.path[0] - Vec3::new(3.125, 2.125, 10.0)).length() < 1e-4, "{:?}", p.path[0]);
    let ticks = p.path.len() - 1;
    assert!((9..=10).contains(&ticks), "{ticks}");
    assert!(p.label.contains("impulse 4800 N·s"), "{}", p.label);
    // Each tick 1/3 m lower until the last (it rests one radius above the face).
    for w in p.path.windows(2).take(ticks - 1) {
        assert!((w[0].z - w[1].z - 1.0 / 3.0).abs() < 1e-4, "{w:?}");
    }
    assert!((p.path[ticks].z - 7.0).abs() < 1e-4);
}

#[test]
fn explode_labels_the_rings_in_percent_and_marks_the_blocks_it_would_destroy() {
    let mut ui = new_ui();
    ui.params.explosion_radius = 1.2;
    ui.params.explosion_damage = 1000.0;
    ui.params.explosion_falloff = dentlab_components::falloff::Falloff::Linear;
    let p = preview(&mut ui, Tool::Explosion, &target(), above());
    let labels: Vec<&str> = p.rings.iter().map(|r| r.1.as_str()).collect();
    assert_eq!(labels, vec!["100 %", "80 %", "60 %", "40 %", "20 %", "0 %"]);
    // Linear: strength s at (1 − s) · R.
    assert!((p.rings[1].0 - 0.2 * 1.2).abs() < 1e-4 && (p.rings[5].0 - 1.2).abs() < 1e-6);
    // 1000 · (1 − d / 1.2) ≥ 160 for d ≤ 1.008 m: of the roof blocks (centres at z = 6 m),
    // (3.5, 2.5) is 0.73 m from (3.125, 2.125, 6.5), (2.5, 2.5) and (3.5, 1.5) are 0.88 m,
    // (2.5, 1.5) is 1.016 m (kept), the others further; the walls and floor are further.
    let mut gone: Vec<[i32; 3]> = p.outlines.iter().map(|o| o.min_cell.to_array()).collect();
    gone.sort();
    assert_eq!(gone, vec![[8, 8, 22], [12, 4, 22], [12, 8, 22]]);
    assert!(p.outlines.iter().all(|o| o.mark == Mark::Destroyed));
    assert_eq!(p.destroyed, 3);
    assert!(p.label.ends_with("3 block(s) destroyed"), "{}", p.label);
}

#[test]
fn hovering_the_viewport_previews_what_the_tool_would_touch_at_the_hit_found() {
    let mut h = harness(new_ui());
    h.run_steps(2);
    let centre = h.state().layout.viewport.center();
    h.hover_at(centre);
    h.run_steps(2);
    let hit = h.state().hover.expect("the hull under the centre of the viewport");
    let shown = h.state().preview().cloned().expect("a preview for Destroy");
    assert_eq!(shown.tool, Tool::Destroy);
    let fresh = h.state_mut().preview_at(&hit).expect("a preview");
    assert_eq!(shown, fresh);
    // The block outlined holds the hovered cell.
    let o = &shown.outlines[0];
    let lo = o.min_m / 0.25;
    let hi = o.max_m / 0.25;
    let c = hit.cell.as_vec3();
    assert!(c.cmpge(lo).all() && c.cmplt(hi).all(), "{o:?} {hit:?}");
    // Another tool: the preview follows.
    h.state_mut().tool = Tool::Place;
    h.run_steps(1);
    assert_eq!(h.state().preview().map(|p| p.tool), Some(Tool::Place));
    h.state_mut().tool = Tool::Inspect;
    h.run_steps(1);
    assert!(h.state().preview().is_none());
}

#[test]
fn a_shot_round_is_drawn_in_flight_with_its_trail_then_gone_once_it_stops() {
    let mut ui = new_ui();
    // Slow (30 m/s: half a metre a tick) so it takes a few ticks to reach the roof 3 m away.
    ui.params.projectile_speed = Some(30.0);
    let mut h = harness(ui);
    h.state_mut().tool = Tool::Shoot;
    h.run_steps(1);
    let hit = target();
    h.state_mut().click(&hit);
    h.run_steps(1);
    let f = h.state().in_flight().to_vec();
    assert_eq!(f.len(), 1, "{f:?}");
    assert_eq!(f[0].body, Body::Round);
    let mut seen = 1;
    for _ in 0..20 {
        h.state_mut().session.step();
        h.run_steps(1);
        let f = h.state().in_flight().to_vec();
        if f.is_empty() {
            break;
        }
        seen += 1;
        assert!(f[0].trail.len() >= 2, "{:?}", f[0].trail);
        assert_eq!(f[0].trail.last(), Some(&f[0].position_m));
    }
    assert!(seen >= 3, "in flight for {seen} frame(s)");
    assert!(h.state().in_flight().is_empty(), "gone once it has stopped");
}

#[test]
fn the_preview_checkbox_turns_the_preview_off_and_on() {
    let mut h = harness(new_ui());
    h.state_mut().tool = Tool::Destroy;
    h.run_steps(2);
    let centre = h.state().layout.viewport.center();
    h.hover_at(centre);
    h.run_steps(2);
    assert!(h.state().preview().is_some());
    h.get_by_label("preview under the cursor").click();
    h.run_steps(2);
    assert!(!h.state().show_previews);
    // Back on the hull, the cursor finds it (the status line's cursor), and nothing is
    // previewed.
    h.hover_at(centre);
    h.run_steps(2);
    assert!(h.state().hover.is_some());
    assert!(h.state().preview().is_none(), "off: nothing previewed under the cursor");
    h.get_by_label("preview under the cursor").click();
    h.hover_at(centre);
    h.run_steps(2);
    assert!(h.state().show_previews);
    assert!(h.state().preview().is_some());
}
