//! After an action the status line said only how many events were queued ("Destroy: 1
//! event(s) for tick 1 at cell …"), never what happened. Now, once the tick that applied the
//! tool's events has run (once the round has landed, for Shoot), it says so in units: blocks
//! lost, the targeted block's integrity left of its type's, bones moved and the largest change
//! in |offset| in metres, measured over the bones that tick touched. The numbers are checked
//! against values worked out by hand and against a full walk of the grid's bones.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::view::Hit;
use dentlab_components::bones::BoneStorage;
use dentlab_components::grid::{BlockGrid, GridId};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::IVec3;
use std::collections::BTreeSet;

mod sandbox_support;
use sandbox_support::{harness, roof};

fn new_ui() -> SandboxUi {
    SandboxUi::new(Session::new(default_scenario(), None, None).expect("session"), None)
}

/// Grid 0's blocks and bones as they are.
fn grid_state(ui: &mut SandboxUi) -> (usize, BoneStorage) {
    let w = &mut ui.session.built.sim.world;
    let mut q = w.query::<(&GridId, &BlockGrid, &BoneStorage)>();
    let (_, g, b) = q.iter(w).find(|(id, _, _)| **id == GridId(0)).expect("grid 0");
    (g.len(), b.clone())
}

/// The oracle: every stored bone of both states compared (a full walk), the bones whose
/// offset changed and the largest change in |offset|.
fn full_walk(before: &BoneStorage, after: &BoneStorage) -> (u64, f32) {
    let all: BTreeSet<[i32; 3]> =
        before.iter_stored().chain(after.iter_stored()).map(|(b, _)| b.to_array()).collect();
    let mut moved = 0;
    let mut largest = 0.0f32;
    for b in all {
        let b = IVec3::from_array(b);
        let (was, now) = (before.get(b), after.get(b));
        if was != now {
            moved += 1;
            largest = largest.max((now.length() - was.length()).abs());
        }
    }
    (moved, largest)
}

fn click(h: &mut Harness<'static, SandboxUi>, tool: Tool, hit: Hit) {
    h.state_mut().tool = tool;
    h.state_mut().click(&hit);
    h.run_steps(2);
}

#[test]
fn a_destroy_says_one_block_lost_and_the_bones_it_moved() {
    let mut ui = new_ui();
    let (blocks, before) = grid_state(&mut ui);
    let mut h = harness(ui);
    click(&mut h, Tool::Destroy, roof(12, 8));
    let (blocks_after, after) = grid_state(h.state_mut());
    assert_eq!(blocks - blocks_after, 1);
    let (moved, largest) = full_walk(&before, &after);
    assert!(moved > 0, "a destroyed hull block moves its neighbours' bones");
    // MaxBoneOffset is 1 m: no bone moves further.
    assert!(largest > 0.0 && largest <= 1.0, "{largest}");
    let expected = format!(
        "destroy at cell (12, 8, 25): 1 block lost, {moved} bones moved, largest dent {largest:.3} m"
    );
    assert_eq!(h.state().status, expected);
    // The status line shows it.
    h.get_by_label(&expected);
}

#[test]
fn a_damage_that_does_not_destroy_says_the_integrity_left() {
    let mut h = harness(new_ui());
    assert_eq!(h.state().params.damage, 100.0);
    click(&mut h, Tool::Damage, roof(12, 8));
    // A 1 m light armour block: 1000 × (1 m / 2.5 m)² = 160 integrity; 160 − 100 = 60 left.
    let expected =
        "damage at cell (12, 8, 25): integrity 60 of 160 left, 0 blocks lost, 0 bones moved";
    assert_eq!(h.state().status, expected);
    h.get_by_label(expected);
    // Again: 60 − 100 < 0, so the block goes (destroyed by damage).
    click(&mut h, Tool::Damage, roof(12, 8));
    let s = h.state().status.clone();
    assert!(s.starts_with("damage at cell (12, 8, 25): 1 block lost, "), "{s}");
}

#[test]
fn a_grind_says_the_integrity_left() {
    let mut h = harness(new_ui());
    assert_eq!(h.state().params.grind, 50.0);
    click(&mut h, Tool::Grind, roof(12, 8));
    // 160 − 50 = 110.
    assert_eq!(
        h.state().status,
        "grind at cell (12, 8, 25): integrity 110 of 160 left, 0 blocks lost, 0 bones moved"
    );
}

#[test]
fn a_shot_says_what_the_round_did_once_it_has_landed() {
    let mut ui = new_ui();
    let (blocks, before) = grid_state(&mut ui);
    let mut h = harness(ui);
    click(&mut h, Tool::Shoot, roof(12, 8));
    // Step until the round is done (the tool starts it 3 m in front of the face).
    let mut steps = 0;
    while h.state().status.contains("in flight") {
        assert!(steps < 200, "{}", h.state().status);
        h.state_mut().session.step();
        h.run_steps(1);
        steps += 1;
    }
    let (blocks_after, after) = grid_state(h.state_mut());
    let (moved, largest) = full_walk(&before, &after);
    assert!(moved > 0, "a round that hits the hull dents it");
    let lost = blocks - blocks_after;
    let blocks_text =
        if lost == 1 { "1 block lost".to_string() } else { format!("{lost} blocks lost") };
    let expected =
        format!("shoot: {blocks_text}, {moved} bones moved, largest dent {largest:.3} m");
    assert_eq!(h.state().status, expected);
}

#[test]
fn while_playing_the_status_follows_the_tick_that_applied_the_click() {
    let mut ui = new_ui();
    let (_, before) = grid_state(&mut ui);
    ui.session.playing = true;
    // The harness's frames pass no time: only the first frame runs a tick (playing starts a
    // whole tick ahead).
    let mut h = harness(ui);
    h.run_steps(2);
    let t = h.state().session.tick();
    h.state_mut().tool = Tool::Destroy;
    h.state_mut().click(&roof(12, 8));
    assert!(h.state().status.starts_with("Destroy: 1 event(s) for tick"), "{}", h.state().status);
    assert_eq!(h.state().session.tick(), t, "queued for the next tick, not run yet");
    // The next frame's tick applies it: one tick's worth of wall time at 60 ticks/s.
    h.state_mut().logic(1.0 / 60.0, 0.0);
    assert_eq!(h.state().session.tick(), t + 1);
    h.state_mut().session.playing = false;
    h.run_steps(1);
    let (_, after) = grid_state(h.state_mut());
    let (moved, largest) = full_walk(&before, &after);
    assert_eq!(
        h.state().status,
        format!(
            "destroy at cell (12, 8, 25): 1 block lost, {moved} bones moved, largest dent {largest:.3} m"
        )
    );
}

#[test]
fn a_throw_says_what_its_first_contact_did_within_a_few_ticks() {
    let mut ui = new_ui();
    let (blocks, before) = grid_state(&mut ui);
    let mut h = harness(ui);
    click(&mut h, Tool::Throw, roof(12, 8));
    // 3.5 m in front of the face at 20 m/s: contact within a few ticks at 60 ticks/s, not
    // when the bounced body leaves.
    let mut steps = 0;
    while h.state().status.contains("in flight") {
        assert!(steps < 30, "{}", h.state().status);
        h.state_mut().session.step();
        h.run_steps(1);
        steps += 1;
    }
    let (blocks_after, after) = grid_state(h.state_mut());
    assert_eq!(blocks, blocks_after);
    let (moved, largest) = full_walk(&before, &after);
    assert!(moved > 0);
    assert_eq!(
        h.state().status,
        format!("throw: 0 blocks lost, {moved} bones moved, largest dent {largest:.3} m")
    );
}

#[test]
fn an_explosion_says_what_it_destroyed_and_moved() {
    let mut ui = new_ui();
    let (blocks, before) = grid_state(&mut ui);
    let mut h = harness(ui);
    click(&mut h, Tool::Explosion, roof(12, 8));
    let (blocks_after, after) = grid_state(h.state_mut());
    let (moved, largest) = full_walk(&before, &after);
    assert!(moved > 0 && blocks_after < blocks);
    assert_eq!(
        h.state().status,
        format!(
            "explode: {} blocks lost, {moved} bones moved, largest dent {largest:.3} m",
            blocks - blocks_after
        )
    );
}
