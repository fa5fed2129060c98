//! The sandbox without a window: controls, tools, tuning and the journal, driven through the
//! real panels with synthetic input (egui_kittest) or through the UI state directly.

use dentlab::replay::{check_replay, load_replay};
use dentlab::runner::{RunOptions, run_scenario};
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::{Tool, ToolAction, act};
use dentlab::sandbox::ui::{SandboxUi, Tab};
use dentlab::sandbox::view::{OrbitCamera, pick, ray_through};
use dentlab::sandbox::{default_scenario, tools::ToolParams};
use dentlab_systems::prelude::*;
use egui_kittest::kittest::Queryable;
use glam::{IVec3, Vec2, Vec3};

mod sandbox_support;
use sandbox_support::{click_at, harness, hit_at};

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-sandbox-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Journals are created new, never over a file: a name left by an earlier run goes.
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

#[test]
fn the_session_hash_after_n_ticks_equals_the_headless_run() {
    let loaded = default_scenario();
    let mut s = Session::new(loaded.clone(), None, None).unwrap();
    // Paced by wall time: 60 ticks/s, frames of varying length, clamped.
    s.playing = true;
    let mut frames = 0;
    while s.tick() < 30 {
        s.advance(if frames % 3 == 0 { 0.05 } else { 0.004 });
        frames += 1;
    }
    let run = run_scenario(
        &loaded,
        &RunOptions { ticks: Some(s.tick()), hash_every: Some(1), ..Default::default() },
    )
    .unwrap();
    assert_eq!(run.hashes.last().unwrap(), &(s.tick(), s.hash));
}

#[test]
fn a_slow_frame_runs_at_most_the_clamp() {
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    // The tick count's clamp alone (the wall-time budget would stop a debug build sooner, and
    // the built-in scenario's end, 60 ticks, before 64).
    s.frame_budget = false;
    s.play_on = true;
    s.playing = true;
    let (n, _) = s.advance(10.0);
    assert_eq!(n, dentlab::sandbox::session::MAX_TICKS_PER_FRAME);
    s.playing = false;
    assert_eq!(s.advance(1.0).0, 0);
}

#[test]
fn tools_make_the_scenario_runners_events() {
    let config = SimulationConfiguration::standard();
    let p = ToolParams::from_config(&config);
    let h = hit_at(IVec3::new(4, 4, 25));
    let eye = Vec3::new(0.0, 0.0, 30.0);
    let one = |t| match act(t, &p, &h, eye, &config) {
        ToolAction::Events(e) => e,
        other => panic!("{t:?}: {other:?}"),
    };
    assert!(matches!(
        &one(Tool::Destroy)[..],
        [SimEvent::Block(BlockEvent { action: BlockAction::DestroyByDamage, .. })]
    ));
    assert!(matches!(
        &one(Tool::Remove)[..],
        [SimEvent::Block(BlockEvent { action: BlockAction::Remove, .. })]
    ));
    assert!(matches!(
        &one(Tool::Grind)[..],
        [SimEvent::Block(BlockEvent { action: BlockAction::Grind(_), .. })]
    ));
    assert!(matches!(
        &one(Tool::Damage)[..],
        [SimEvent::Block(BlockEvent { action: BlockAction::Damage(_), .. })]
    ));
    assert!(matches!(
        &one(Tool::Repair)[..],
        [SimEvent::Block(BlockEvent { action: BlockAction::Repair(_), .. })]
    ));
    assert!(matches!(&one(Tool::Shoot)[..], [SimEvent::FireProjectile(_)]));
    assert!(
        matches!(&one(Tool::Explosion)[..], [SimEvent::Explosion(x)] if x.radius_m == p.explosion_radius)
    );
    assert!(matches!(&one(Tool::Impact)[..], [SimEvent::Impact(i)] if i.normal == Vec3::Z));
    assert!(
        matches!(&one(Tool::Throw)[..], [SimEvent::ThrowImpactor(t)] if t.velocity_mps.z < 0.0)
    );
    match act(Tool::Place, &p, &h, eye, &config) {
        ToolAction::Place(dentlab::scenario::BlockSpec::Block { at, .. }) => assert_eq!(at.2, 26),
        other => panic!("{other:?}"),
    }
}

#[test]
fn picking_finds_the_hull_under_the_centre_of_the_view() {
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    let cam = dentlab::render::Camera {
        eye: Vec3::new(5.0, 2.5, 30.0),
        target: Vec3::new(5.0, 2.5, 0.0),
        fov_deg: 45.0,
    };
    let size = Vec2::new(800.0, 600.0);
    let hit = pick(&mut s.built.sim.world, ray_through(&cam, size * 0.5, size)).expect("a hit");
    // The hull's roof: 1 m blocks from z = 2.5 m to 6.5 m.
    assert_eq!(hit.cell.z, 25);
    assert!(hit.normal == Vec3::Z && (hit.point.z - 6.5).abs() < 1e-3, "{hit:?}");
    // The orbit camera keeps a view from the side.
    let side = dentlab::render::Camera { eye: Vec3::new(-5.0, -9.0, 7.0), ..cam };
    let o = OrbitCamera::from_camera(&side);
    assert!((o.camera().eye - side.eye).length() < 1e-3);
}

#[test]
fn a_ui_session_replays_to_the_same_hashes() {
    let journal = temp("ui.replay");
    let s = Session::new(default_scenario(), None, Some(journal.clone())).unwrap();
    let mut ui = SandboxUi::new(s, None);
    ui.tool = Tool::Destroy;
    ui.click(&hit_at(IVec3::new(12, 8, 25)));
    ui.tool = Tool::Explosion;
    ui.click(&hit_at(IVec3::new(20, 8, 25)));
    ui.tool = Tool::Impact;
    ui.click(&hit_at(IVec3::new(30, 8, 25)));
    ui.session.playing = true;
    for _ in 0..20 {
        ui.logic(1.0 / 60.0 + 1e-6, 0.0);
    }
    ui.tool = Tool::Shoot;
    ui.click(&hit_at(IVec3::new(24, 12, 25)));
    ui.session.playing = false;
    for _ in 0..5 {
        ui.session.step();
    }
    let ticks = ui.session.tick();
    let hash = ui.session.hash;
    assert!(ticks >= 20);
    drop(ui); // flushes the journal
    let r = load_replay(&journal).unwrap();
    assert_eq!(r.ticks.len() as u64, ticks);
    assert_eq!(r.ticks.last().unwrap().hash, hash);
    let c = check_replay(&r).unwrap();
    assert_eq!(c.first_divergence, None);
    assert_eq!(c.ticks, ticks);
    // And the session reopened from its replay reaches the same state.
    let mut again = Session::from_replay(load_replay(&journal).unwrap(), None).unwrap();
    for _ in 0..ticks {
        again.step();
    }
    assert_eq!(again.hash, hash);
}

#[test]
fn an_exported_session_verifies_as_a_scenario() {
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    s.queue(SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(12, 8, 25),
        action: BlockAction::DestroyByDamage,
    }));
    for _ in 0..4 {
        s.step();
    }
    let text = s.export_scenario();
    let path = temp("export.ron");
    std::fs::write(&path, &text).unwrap();
    let l = dentlab::scenario::load_scenario(&path).unwrap();
    let r = run_scenario(&l, &RunOptions::default()).unwrap();
    assert!(r.failures.is_empty(), "{:?}\n{text}", r.failures);
}

#[test]
fn placing_a_block_edits_the_start_and_keeps_the_tick() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    for _ in 0..3 {
        ui.session.step();
    }
    ui.tool = Tool::Place;
    ui.params.place_size = BlockSize::One;
    ui.click(&hit_at(IVec3::new(12, 8, 25)));
    assert_eq!(ui.session.tick(), 3, "{}", ui.status);
    let e = ui.session.grid_entity(GridId(0)).unwrap();
    assert!(ui.session.built.sim.grid(e).is_occupied(IVec3::new(12, 8, 26)), "{}", ui.status);
}

#[test]
fn the_panels_play_step_and_reset() {
    let mut h =
        harness(SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None));
    h.run_steps(2);
    h.get_by_label("Step").click();
    h.run_steps(2);
    assert_eq!(h.state().session.tick(), 1);
    h.get_by_label("Play").click();
    h.run_steps(2);
    assert!(h.state().session.playing);
    h.get_by_label("Pause").click();
    h.run_steps(2);
    assert!(!h.state().session.playing);
    h.get_by_label("Reset").click();
    h.run_steps(2);
    assert_eq!(h.state().session.tick(), 0);
    // Keyboard: Space plays, 8 picks the explosion tool.
    h.key_press(egui::Key::Num8);
    h.run_steps(2);
    assert_eq!(h.state().tool, Tool::Explosion);
}

#[test]
fn tuning_changes_the_configuration_from_the_next_tick() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.draft.bone_deformation.max_bone_offset_m = 0.2;
    ui.logic(0.0, 0.0);
    assert_eq!(ui.session.config().bone_deformation.max_bone_offset_m, 0.2);
    // An invalid draft is not applied and says why.
    ui.draft.random_deformation.min_intensity = 2.0;
    ui.draft.random_deformation.max_intensity = 1.0;
    ui.logic(0.0, 0.0);
    assert!(ui.draft_error.is_some());
    assert_eq!(ui.session.config().bone_deformation.max_bone_offset_m, 0.2);
    // Through the panel: the Defaults button restores the shipped configuration.
    let mut h = harness(ui);
    h.state_mut().tab = Tab::Tuning;
    h.run_steps(2);
    h.get_by_label("Defaults").click();
    h.run_steps(3);
    assert_eq!(*h.state().session.config(), SimulationConfiguration::standard());
}

#[test]
fn tuning_blocks_shows_and_applies_the_deformation_multiplier() {
    // Tuning › Blocks has a multiplier column (and the rigid switch); a draft that softens
    // light armour applies from the next tick, and the grid's bones take it (spec §2).
    let mut h =
        harness(SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None));
    h.state_mut().tab = Tab::Tuning;
    h.run_steps(2);
    h.get_by_label("Blocks").click();
    h.run_steps(2);
    assert!(h.query_by_label("multiplier").is_some(), "the column is shown");
    assert!(h.query_by_label("deforms").is_some(), "the rigid switch is shown");
    let ui = h.state_mut();
    for b in ui.draft.blocks.iter_mut().filter(|b| b.name == "light_armor") {
        b.deformation_multiplier = 0.5;
    }
    ui.logic(0.0, 0.0);
    ui.session.step();
    let light = ui.session.config().blocks.iter().find(|b| b.name == "light_armor").unwrap();
    assert_eq!(light.deformation_multiplier, 0.5);
    // Bone (2, 0, 6) lies in the hull's 1 m light armour wall only (cells x 8, y 0, z 24);
    // bone (1, 1, 0) in the heavy 2.5 m keel only.
    let (_, g) = ui.session.grids()[0];
    let grid = ui.session.built.sim.grid(g);
    assert_eq!(grid.bone_multiplier(IVec3::new(2, 0, 6)), 0.5);
    assert_eq!(grid.bone_multiplier(IVec3::new(1, 1, 0)), 1.0);
}

#[test]
fn the_calibration_auto_fit_proposes_the_table() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    for e in &mut ui.draft.cube_grid_deformation.corner_deformation_intensities {
        e.intensities.corner_bone_intensity = 0.1;
    }
    let mut h = harness(ui);
    h.state_mut().tab = Tab::Calibration;
    h.run_steps(2);
    h.get_by_label("Auto-fit").click();
    h.run_steps(3);
    let want = dentlab::calibrate::fit::fit_table();
    let got = &h.state().session.config().cube_grid_deformation.corner_deformation_intensities;
    assert_eq!(got[0].intensities, want[0]);
    assert_eq!(h.state().sheet.len(), 16);
}

#[test]
fn a_b_compare_shows_where_configurations_differ() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.start_compare();
    ui.draft.bone_deformation.max_bone_offset_m *= 0.5;
    ui.logic(0.0, 0.0);
    ui.tool = Tool::Destroy;
    ui.click(&hit_at(IVec3::new(12, 8, 25)));
    for _ in 0..3 {
        ui.logic(0.0, 0.0);
        ui.session.step();
    }
    ui.logic(0.0, 0.0);
    let c = ui.compare.as_ref().unwrap();
    assert_eq!(c.session.as_ref().unwrap().tick(), ui.session.tick());
    assert!(c.deltas.first().is_some_and(|d| d.1 > 1e-4), "{:?}", c.deltas.first());
}

#[test]
fn a_click_in_the_viewport_picks_the_hull_and_queues_the_tools_event() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.tool = Tool::Destroy;
    // Straight at the hull's side from the south, so the centre of the view is armour.
    ui.orbit = OrbitCamera::from_camera(&dentlab::render::Camera {
        eye: Vec3::new(5.0, -20.0, 4.5),
        target: Vec3::new(5.0, 2.5, 4.5),
        fov_deg: 45.0,
    });
    let mut h = harness(ui);
    h.run_steps(2);
    // The middle of the space between the side panels.
    let centre = egui::pos2(700.0, 450.0);
    h.input_mut().events.push(egui::Event::PointerMoved(centre));
    h.run_steps(1);
    assert!(h.state().hover.is_some(), "nothing under the cursor");
    click_at(&mut h, centre);
    let s = &h.state().session;
    assert_eq!(s.tick(), 1, "{}", h.state().status);
    assert!(
        matches!(&s.recorded[0].events[..], [SimEvent::Block(BlockEvent { action: BlockAction::DestroyByDamage, cell, .. })] if cell.y == 0),
        "{:?}",
        s.recorded[0].events
    );
}

#[test]
fn a_configuration_edited_on_disk_reloads() {
    let path = temp("live.ron");
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.config_path = path.display().to_string();
    ui.save_config();
    ui.logic(0.0, 1.0);
    let mut c = SimulationConfiguration::standard();
    c.bone_deformation.max_bone_offset_m = 0.3;
    std::fs::write(&path, c.to_ron_string()).unwrap();
    let later = std::time::SystemTime::now() + std::time::Duration::from_secs(5);
    std::fs::File::options().write(true).open(&path).unwrap().set_modified(later).unwrap();
    ui.logic(0.0, 2.5);
    ui.logic(0.0, 2.6);
    assert_eq!(ui.session.config().bone_deformation.max_bone_offset_m, 0.3, "{}", ui.status);
}

#[test]
fn a_scenario_edited_on_disk_reloads_and_reruns_to_its_tick() {
    let path = temp("live_scenario.ron");
    std::fs::write(&path, dentlab::sandbox::DEFAULT_SCENARIO).unwrap();
    let l = dentlab::scenario::load_scenario(&path).unwrap();
    let mut ui = SandboxUi::new(Session::new(l, None, None).unwrap(), Some(path.clone()));
    for _ in 0..4 {
        ui.session.step();
    }
    let edited =
        dentlab::sandbox::DEFAULT_SCENARIO.replace("count: (10, 5, 4)", "count: (10, 5, 5)");
    std::fs::write(&path, edited).unwrap();
    let later = std::time::SystemTime::now() + std::time::Duration::from_secs(5);
    std::fs::File::options().write(true).open(&path).unwrap().set_modified(later).unwrap();
    ui.logic(0.0, 1.5);
    assert_eq!(ui.session.tick(), 4, "{}", ui.status);
    let e = ui.session.grid_entity(GridId(0)).unwrap();
    // The taller hull's roof is now at z = 7.5 m.
    assert!(ui.session.built.sim.grid(e).is_occupied(IVec3::new(4, 4, 29)), "{}", ui.status);
}

#[test]
fn a_reopened_journal_plays_its_inputs_again_after_a_reset_and_tuning_at_tick_0_keeps_one_file() {
    let journal = temp("reopen.replay");
    let mut s = Session::new(default_scenario(), None, Some(journal.clone())).unwrap();
    // Tuning before the first tick rewrites the same journal with the new configuration.
    let mut c = s.config().clone();
    c.bone_deformation.max_bone_offset_m = 0.4;
    s.set_config(c.clone()).unwrap();
    c.bone_deformation.max_bone_offset_m = 0.5;
    s.set_config(c).unwrap();
    assert_eq!(s.current_journal().as_ref(), Some(&journal));
    s.queue(SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(12, 8, 25),
        action: BlockAction::DestroyByDamage,
    }));
    for _ in 0..3 {
        s.step();
    }
    let hash = s.hash;
    drop(s);
    let mut again = Session::from_replay(load_replay(&journal).unwrap(), None).unwrap();
    assert_eq!(again.config().bone_deformation.max_bone_offset_m, 0.5);
    for _ in 0..3 {
        again.step();
    }
    assert_eq!(again.hash, hash);
    again.reset().unwrap();
    for _ in 0..3 {
        again.step();
    }
    assert_eq!(again.hash, hash);
}

#[test]
fn explosion_rings_sit_where_the_falloff_reaches_each_level() {
    use dentlab::sandbox::ui::iso_rings;
    let lin = iso_rings(&Falloff::Linear, 10.0);
    let fr: Vec<f32> = lin.iter().map(|r| r.0).collect();
    for (got, want) in fr.iter().zip([0.2, 0.4, 0.6, 0.8, 1.0]) {
        assert!((got - want).abs() < 1e-4, "{fr:?}");
    }
    // Quadratic keeps strength further out: 1 - x² = 0.8 at x ≈ 0.447.
    let q = iso_rings(&Falloff::Quadratic, 10.0);
    assert!((q[0].0 - 0.2f32.sqrt()).abs() < 1e-3, "{q:?}");
}

#[test]
fn dragging_a_curve_point_keeps_the_falloff_valid() {
    use dentlab::sandbox::ui::drag_curve_point;
    let mut p = vec![(0.0, 1.0), (0.25, 0.75), (0.5, 0.5), (0.75, 0.25), (1.0, 0.0)];
    drag_curve_point(&mut p, 0.52, 0.9);
    assert_eq!(p[2], (0.5, 0.75), "clamped under its left neighbour");
    drag_curve_point(&mut p, 0.01, 0.0);
    assert_eq!(p[0], (0.0, 1.0), "the ends stay");
    let mut cfg = SimulationConfiguration::standard();
    cfg.explosion.types[0].falloff = Falloff::Curve(p);
    assert!(cfg.validate().is_ok());
}

/// Plays a UI session: a destruction, ticks, a tuning change through the Tuning draft (the
/// path the panel takes), another destruction, more ticks. Returns the ticks' hashes.
fn tuned_mid_run(ui: &mut SandboxUi, offset_m: Option<f32>) -> Vec<(u64, u64)> {
    ui.tool = Tool::Destroy;
    ui.click(&hit_at(IVec3::new(12, 8, 25)));
    for _ in 0..4 {
        ui.session.step();
    }
    if let Some(m) = offset_m {
        ui.draft.bone_deformation.max_bone_offset_m = m;
        ui.draft.random_deformation.max_intensity = 0.1;
    }
    ui.logic(0.0, 0.0);
    ui.click(&hit_at(IVec3::new(20, 8, 25)));
    ui.session.playing = true;
    for _ in 0..6 {
        ui.logic(1.0 / 60.0, 0.0);
    }
    ui.session.playing = false;
    ui.session.recorded.iter().map(|t| (t.tick, t.hash)).collect()
}

#[test]
fn a_configuration_changed_mid_run_is_journalled_and_replays_at_every_tick() {
    let journal = temp("tuned.replay");
    let s = Session::new(default_scenario(), None, Some(journal.clone())).unwrap();
    let mut ui = SandboxUi::new(s, None);
    let tuned = tuned_mid_run(&mut ui, Some(0.08));
    assert_eq!(ui.session.config().bone_deformation.max_bone_offset_m, 0.08);
    // The run without the change differs from the tick of the second click on, and not before.
    let mut plain_ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    let plain = tuned_mid_run(&mut plain_ui, None);
    assert_eq!(tuned.len(), plain.len());
    assert!(tuned.len() >= 11);
    assert_eq!(tuned[..5], plain[..5]);
    assert_ne!(tuned[5].1, plain[5].1, "the change must matter");
    // The configuration change is recorded on the tick after it, and only there.
    let changed: Vec<u64> =
        ui.session.recorded.iter().filter(|t| t.config.is_some()).map(|t| t.tick).collect();
    assert_eq!(changed, vec![6]);
    let export = ui.session.export_scenario();
    drop(ui); // flushes the journal
    // The journal replayed headless gives the session's hash at every tick.
    let r = load_replay(&journal).unwrap();
    assert_eq!(r.ending, dentlab::replay::Ending::Whole);
    let replayed: Vec<(u64, u64)> = r.ticks.iter().map(|t| (t.tick, t.hash)).collect();
    assert_eq!(replayed, tuned);
    let c = check_replay(&r).unwrap();
    assert_eq!((c.ticks, c.first_divergence), (tuned.len() as u64, None));
    // `dentlab run JOURNAL` agrees (the CLI's replay check).
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .arg("run")
        .arg(&journal)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Reopened in the sandbox, the journal plays the change again at its tick.
    let mut again = Session::from_replay(load_replay(&journal).unwrap(), None).unwrap();
    assert_eq!(*again.config(), default_scenario().config, "it starts from the start");
    for (tick, hash) in &tuned {
        again.step();
        assert_eq!((again.tick(), again.hash), (*tick, *hash));
    }
    assert_eq!(again.config().bone_deformation.max_bone_offset_m, 0.08);
    // The export carries the change as a Configure event and verifies: its hash expectation
    // holds, and every tick's hash is the session's.
    assert!(export.contains("Configure("), "{export}");
    let path = temp("tuned-export.ron");
    std::fs::write(&path, &export).unwrap();
    let l = dentlab::scenario::load_scenario(&path).unwrap();
    let run = run_scenario(&l, &RunOptions { hash_every: Some(1), ..Default::default() }).unwrap();
    assert!(run.failures.is_empty(), "{:?}", run.failures);
    assert_eq!(run.hashes[1..], tuned[..], "after tick 0");
}

#[test]
fn the_picture_alpha_is_the_accumulators_fraction_clamped_and_1_when_paused() {
    use dentlab::sandbox::session::{MAX_TICKS_PER_FRAME, tick_alpha, ticks_due};
    let near = |a: f32, b: f32| (a - b).abs() < 1e-4;
    // Whole ticks due and what is left, in ticks.
    assert_eq!(ticks_due(0.0, 0.25), (0, 0.25));
    assert_eq!(ticks_due(0.75, 0.5), (1, 0.25));
    assert_eq!(ticks_due(0.5, -3.0), (0, 0.5), "time never runs backwards");
    // A slow frame: at most the clamp, and nothing carried (it falls behind, no spiral).
    assert_eq!(ticks_due(0.5, 1000.0), (MAX_TICKS_PER_FRAME, 0.0));
    assert_eq!((tick_alpha(-0.5), tick_alpha(0.25), tick_alpha(3.0)), (0.0, 0.25, 1.0));

    let mut s = Session::new(default_scenario(), None, None).unwrap();
    let rate = s.loaded.scenario.tick_rate as f64;
    // Paused: nothing runs and the picture is the last tick as it is.
    assert_eq!(s.advance(1.0), (0, 1.0));
    // Playing starts a whole tick ahead: the first frame runs a tick at once and draws a
    // quarter of the way from the paused tick to it (no step back to the tick before).
    s.playing = true;
    let (n, a) = s.advance(0.25 / rate);
    assert!(n == 1 && near(a, 0.25), "{n} {a}");
    let (n, a) = s.advance(0.5 / rate);
    assert!(n == 0 && near(a, 0.75), "{n} {a}");
    let (n, a) = s.advance(0.5 / rate);
    assert!(n == 1 && near(a, 0.25), "{n} {a}");
    // Speed scales wall time into ticks.
    s.speed = 2.0;
    let (n, a) = s.advance(0.25 / rate);
    assert!(n == 0 && near(a, 0.75), "{n} {a}");
    s.speed = 1.0;
    // A single step while paused: one tick, and the picture holds it (alpha 1).
    s.playing = false;
    let t = s.tick();
    s.step();
    assert_eq!((s.tick(), s.advance(0.3 / rate)), (t + 1, (0, 1.0)));
    // The UI keeps the alpha for the renderer and calls back after every tick it plays.
    let mut ui = SandboxUi::new(s, None);
    ui.logic(0.1, 0.0);
    assert_eq!(ui.tick_fraction, 1.0);
    ui.session.playing = true;
    let before = ui.session.tick();
    let mut synced = Vec::new();
    ui.logic_with(2.5 / rate, 0.0, |w| {
        synced.push(w.resource::<dentlab_components::SimulationTick>().0)
    });
    assert_eq!(synced, vec![before + 1, before + 2, before + 3]);
    assert!(near(ui.tick_fraction, 0.5), "{}", ui.tick_fraction);
}

#[test]
fn tuning_through_the_panel_mid_run_keeps_the_journal_a_replay() {
    let journal = temp("panel-tuned.replay");
    let mut s = Session::new(default_scenario(), None, Some(journal.clone())).unwrap();
    // Start from a tuned configuration (at tick 0: the journal's start), then restore the
    // shipped one with the panel's Defaults button after three ticks.
    let mut c = s.config().clone();
    c.bone_deformation.max_bone_offset_m = 0.3;
    s.set_config(c).unwrap();
    s.queue(SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(12, 8, 25),
        action: BlockAction::DestroyByDamage,
    }));
    let mut ui = SandboxUi::new(s, None);
    ui.tab = Tab::Tuning;
    let mut h = harness(ui);
    h.run_steps(2);
    for _ in 0..3 {
        h.get_by_label("Step").click();
        h.run_steps(1);
    }
    assert_eq!(h.state().session.tick(), 3);
    h.get_by_label("Defaults").click();
    h.run_steps(2);
    h.state_mut().session.queue(SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(20, 8, 25),
        action: BlockAction::DestroyByDamage,
    }));
    for _ in 0..3 {
        h.get_by_label("Step").click();
        h.run_steps(1);
    }
    let session = &h.state().session;
    assert_eq!(*session.config(), SimulationConfiguration::standard());
    let hashes: Vec<(u64, u64)> = session.recorded.iter().map(|t| (t.tick, t.hash)).collect();
    assert_eq!(hashes.len(), 6);
    assert_eq!(session.recorded[3].config.as_ref(), Some(&SimulationConfiguration::standard()));
    drop(h); // flushes the journal
    let r = load_replay(&journal).unwrap();
    let replayed: Vec<(u64, u64)> = r.ticks.iter().map(|t| (t.tick, t.hash)).collect();
    assert_eq!(replayed, hashes);
    assert_eq!(check_replay(&r).unwrap().first_divergence, None);
}

#[test]
fn a_scenarios_configure_event_plays_in_the_sandbox_and_the_draft_follows_it() {
    // The built-in hull with a Configure event at tick 2 (0-based) and a destruction after it.
    let mut loaded = default_scenario();
    let mut sections = dentlab::scenario::ConfigSections::default();
    let mut bones = loaded.config.bone_deformation.clone();
    bones.max_bone_offset_m = 0.15;
    sections.bone_deformation = Some(bones);
    loaded.scenario.events.push(dentlab::scenario::TimedEvent {
        tick: 2,
        event: dentlab::scenario::ScenarioEvent::Configure { config: sections },
    });
    let journal = temp("scripted.replay");
    let s = Session::new(loaded.clone(), None, Some(journal.clone())).unwrap();
    let mut ui = SandboxUi::new(s, None);
    ui.session.playing = true;
    for _ in 0..5 {
        ui.logic(1.0 / 60.0, 0.0);
    }
    ui.session.playing = false;
    assert!(ui.session.tick() >= 4);
    // The scripted change held (the draft followed it instead of undoing it).
    assert_eq!(ui.session.config().bone_deformation.max_bone_offset_m, 0.15);
    assert_eq!(ui.draft.bone_deformation.max_bone_offset_m, 0.15);
    let hashes: Vec<(u64, u64)> = ui.session.recorded.iter().map(|t| (t.tick, t.hash)).collect();
    // The headless run of the scenario agrees at every tick, and so does the journal.
    let run = run_scenario(
        &loaded,
        &RunOptions { ticks: Some(ui.session.tick()), hash_every: Some(1), ..Default::default() },
    )
    .unwrap();
    assert_eq!(run.hashes[1..], hashes[..]);
    // Reset (nothing tuned): the scenario's own start again, its change on its tick.
    ui.reset();
    assert_eq!(*ui.session.config(), loaded.config);
    drop(ui);
    let r = load_replay(&journal).unwrap();
    let replayed: Vec<(u64, u64)> = r.ticks.iter().map(|t| (t.tick, t.hash)).collect();
    assert_eq!(replayed, hashes);
    assert_eq!(check_replay(&r).unwrap().first_divergence, None);
}

#[test]
fn the_shoot_tool_picks_the_missile_and_its_blast_dents_the_hull() {
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.orbit = OrbitCamera::from_camera(&dentlab::render::Camera {
        eye: Vec3::new(5.0, -20.0, 4.5),
        target: Vec3::new(5.0, 2.5, 4.5),
        fov_deg: 45.0,
    });
    let mut h = harness(ui);
    h.run_steps(2);
    // 7 picks the shoot tool; its projectile list offers the shipped missile.
    h.key_press(egui::Key::Num7);
    h.run_steps(2);
    assert_eq!(h.state().tool, Tool::Shoot);
    h.get_by_label("projectile").click();
    h.run_steps(2);
    h.get_by_label("missile").click();
    h.run_steps(2);
    assert_eq!(h.state().params.projectile, "missile");
    h.get_by_label("warhead: missile_warhead (impact fuse)");
    let centre = egui::pos2(700.0, 450.0);
    h.input_mut().events.push(egui::Event::PointerMoved(centre));
    h.run_steps(1);
    assert!(h.state().hover.is_some(), "nothing under the cursor");
    click_at(&mut h, centre);
    let s = &mut h.state_mut().session;
    assert!(
        matches!(&s.recorded[0].events[..], [SimEvent::FireProjectile(f)] if f.kind == "missile"),
        "{:?}",
        s.recorded[0].events
    );
    // 150 m/s from 20 m away: it hits within 10 ticks and its blast pushes the hull's bones.
    let mut detonated = s.built.sim.world.resource::<ProjectileStats>().detonations;
    while s.tick() < 12 {
        s.step();
        detonated += s.built.sim.world.resource::<ProjectileStats>().detonations;
    }
    assert_eq!(detonated, 1);
    let w = &mut s.built.sim.world;
    let grids: Vec<bevy_ecs::entity::Entity> = w
        .query_filtered::<bevy_ecs::entity::Entity, bevy_ecs::query::With<GridId>>()
        .iter(w)
        .collect();
    let by_blast: usize = grids
        .iter()
        .map(|g| {
            let bones = w.get::<BoneStorage>(*g).unwrap();
            bones
                .iter_nonzero()
                .filter(|(b, _)| bones.cause(*b).last == Some(Trigger::Explosion))
                .count()
        })
        .sum();
    assert!(by_blast > 10, "{by_blast} bones moved by the blast");
}
