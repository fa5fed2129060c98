//! Issue 12: a configuration swapped in mid-run (a scenario's `Configure`, a replay's
//! `config` line, the sandbox's tuning: each inserts a new `SimulationConfiguration`) that
//! lowered `max_bone_offset_m` or raised `min_bone_gap_m` left the bones already bent under
//! the old limits as they were: longer than the new `MaxBoneOffset`, or closer than the new
//! gap, until something happened to touch them. Spec §2 must hold over every stored bone on
//! the tick the change applies.

use dentlab_systems::constraints::{ConstraintStats, find_inverted_pair};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// A 6 × 6 × 3 m block of 1 m light armour, bent hard by two blasts (bones up to 1 m), then
/// one quiet tick.
fn bent() -> (Simulation, bevy_ecs::entity::Entity) {
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 3);
    let g = sim.spawn_grid(GridId(0));
    for x in 0..6 {
        for y in 0..6 {
            for z in 0..3 {
                sim.place(g, "light_armor", BlockSize::One, IVec3::new(4 * x, 4 * y, 4 * z))
                    .unwrap();
            }
        }
    }
    for centre in [Vec3::new(2.0, 3.0, 1.5), Vec3::new(4.5, 2.0, 0.5)] {
        sim.push_event(Explosion {
            grid: GridId(0),
            centre_m: centre,
            radius_m: 4.0,
            damage: 0.0,
            deformation_intensity: 1.0,
            falloff: Falloff::Quadratic,
        });
        sim.step();
    }
    sim.step();
    (sim, g)
}

fn longest(sim: &Simulation, g: bevy_ecs::entity::Entity) -> f32 {
    sim.bones(g).iter_stored().map(|(_, v)| v.length()).fold(0.0, f32::max)
}

fn swap(sim: &mut Simulation, f: impl FnOnce(&mut BoneDeformationConfiguration)) {
    let mut cfg = sim.world.resource::<SimulationConfiguration>().clone();
    f(&mut cfg.bone_deformation);
    sim.world.insert_resource(cfg);
}

#[test]
fn a_lower_max_bone_offset_clamps_every_stored_bone_on_the_tick_it_applies() {
    let (mut sim, g) = bent();
    assert!(longest(&sim, g) > 0.9, "the blasts bent some bone to about 1 m");
    let before: Vec<(IVec3, Vec3)> = sim.bones(g).iter_nonzero().collect();
    swap(&mut sim, |bd| bd.max_bone_offset_m = 0.25);
    sim.step(); // nothing else happens this tick
    let c = *sim.world.resource::<ConstraintStats>();
    assert!(c.limits_tightened);
    assert!(c.bones_clamped > 0);
    assert!(longest(&sim, g) <= 0.25 * (1.0 + 1e-6), "{}", longest(&sim, g));
    // Each clamped bone keeps its direction (the no-inversion pass may then only shorten
    // components, never turn one around).
    for (b, v) in before {
        let now = sim.bones(g).get(b);
        if v.length() > 0.25 && now != Vec3::ZERO {
            assert!(now.normalize().dot(v.normalize()) > 0.9, "bone {b}: {v} → {now}");
            for a in 0..3 {
                assert!(now[a] * v[a] >= 0.0 && now[a].abs() <= v[a].abs() + 1e-6);
            }
        }
    }
    assert_eq!(find_inverted_pair(sim.bones(g), 0.1), None);
    // The next tick is an ordinary one again.
    sim.step();
    assert!(!sim.world.resource::<ConstraintStats>().limits_tightened);
}

#[test]
fn a_larger_min_bone_gap_holds_between_every_stored_pair_on_the_tick_it_applies() {
    let (mut sim, g) = bent();
    assert!(find_inverted_pair(sim.bones(g), 0.8).is_some(), "some pair is closer than 0.8 m");
    swap(&mut sim, |bd| bd.min_bone_gap_m = 0.8);
    sim.step();
    assert!(sim.world.resource::<ConstraintStats>().limits_tightened);
    assert_eq!(find_inverted_pair(sim.bones(g), 0.8), None);
}

#[test]
fn looser_limits_leave_the_bones_as_they_are() {
    let (mut sim, g) = bent();
    let before: Vec<(IVec3, Vec3)> = sim.bones(g).iter_nonzero().collect();
    swap(&mut sim, |bd| {
        bd.max_bone_offset_m = 2.0;
        bd.min_bone_gap_m = 0.05;
    });
    sim.step();
    assert!(!sim.world.resource::<ConstraintStats>().limits_tightened);
    assert_eq!(sim.bones(g).iter_nonzero().collect::<Vec<_>>(), before);
}

#[test]
fn a_tightened_tick_gives_the_same_bones_on_every_run() {
    // Two runs that tighten the limits at the same tick agree bit for bit (the pass over
    // every stored bone runs in the canonical order, whatever the tick's writes were).
    let run = || {
        let (mut sim, g) = bent();
        swap(&mut sim, |bd| {
            bd.max_bone_offset_m = 0.4;
            bd.min_bone_gap_m = 0.5;
        });
        sim.push_event(BlockEvent {
            grid: GridId(0),
            cell: IVec3::new(8, 8, 4),
            action: BlockAction::DestroyByDamage,
        });
        sim.step();
        let bits: Vec<_> =
            sim.bones(g).iter_nonzero().map(|(b, v)| (b, v.to_array().map(f32::to_bits))).collect();
        (bits, sim.state_hash())
    };
    let (a, b) = (run(), run());
    assert!(!a.0.is_empty());
    assert_eq!(a, b);
}
