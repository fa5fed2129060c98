//! The built-in headless demo: a small mixed-size hull hit by every trigger — blocks destroyed
//! by damage, a removal, an explosion, a projectile, a light impact, a repair — and what moved.

use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};
use std::fmt::Write as _;

/// What the demo does, tick by tick: (tick, event, what it shows).
pub fn demo_script() -> Vec<(u64, SimEvent, &'static str)> {
    let g = GridId(0);
    let block = |cell: IVec3, action| SimEvent::Block(BlockEvent { grid: g, cell, action });
    vec![
        (
            1,
            block(IVec3::new(11, 6, 6), BlockAction::DestroyByDamage),
            "destroy an interior 1 m block",
        ),
        (
            2,
            block(IVec3::new(1, 6, 6), BlockAction::DestroyByDamage),
            "destroy a 0.25 m padding block",
        ),
        (3, block(IVec3::new(15, 14, 10), BlockAction::Remove), "remove a block (no dent)"),
        (
            4,
            block(IVec3::new(7, 2, 13), BlockAction::DestroyByDamage),
            "destroy a 2.5 m deck block",
        ),
        (5, block(IVec3::new(19, 10, 2), BlockAction::Damage(80.0)), "damage 80 (survives)"),
        (6, block(IVec3::new(19, 10, 2), BlockAction::Damage(80.0)), "damage 80 more (destroyed)"),
        (
            7,
            SimEvent::Explosion(Explosion {
                grid: g,
                centre_m: Vec3::new(6.0, -1.0, 1.5),
                radius_m: 3.0,
                damage: 400.0,
                deformation_intensity: 0.2,
                falloff: Falloff::Quadratic,
            }),
            "grenade below the hull",
        ),
        (
            8,
            SimEvent::FireProjectile(FireProjectile {
                grid: g,
                origin_m: Vec3::new(-6.0, 2.2, 1.1),
                direction: Vec3::X,
                kind: "large_caliber".into(),
                speed_mps: None,
            }),
            "large-calibre round into the side",
        ),
        (
            10,
            SimEvent::Impact(Impact {
                grid: g,
                point_m: Vec3::new(4.0, 2.0, 3.0),
                normal: Vec3::Z,
                impulse: 4000.0,
            }),
            "light impact on top (cosmetic)",
        ),
        (11, block(IVec3::new(15, 6, 6), BlockAction::Repair(0.5)), "repair a block halfway"),
    ]
}

/// Builds the demo hull: 6×4×3 light 1 m blocks behind a column of 0.25 m padding, with a
/// deck of heavy 2.5 m blocks on top.
pub fn demo_simulation(seed: u64) -> Simulation {
    let mut sim = Simulation::new(SimulationConfiguration::standard(), seed);
    let g = sim.spawn_grid(GridId(0));
    for z in 0..3 {
        for y in 0..4 {
            for x in 0..6 {
                let min = IVec3::new(3 + 4 * x, 4 * y, 4 * z);
                sim.place(g, "light_armor", BlockSize::One, min).expect("demo layout");
            }
        }
    }
    for z in 0..12 {
        for y in 0..16 {
            for x in 0..3 {
                let min = IVec3::new(x, y, z);
                sim.place(g, "light_armor", BlockSize::Quarter, min).expect("padding");
            }
        }
    }
    for x in 0..2 {
        let min = IVec3::new(3 + 10 * x, 0, 12);
        sim.place(g, "heavy_armor", BlockSize::TwoAndHalf, min).expect("deck");
    }
    sim
}

/// Runs the demo and returns its report.
pub fn run_demo(seed: u64) -> String {
    let mut sim = demo_simulation(seed);
    let grid = find_grid(&mut sim.world, GridId(0)).expect("grid");
    let script = demo_script();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "dentlab demo: {} blocks, seed {seed}\n{:>4}  {:<34} {:>4} {:>5} {:>6} {:>6} {:>7}  state hash",
        sim.grid(grid).len(),
        "tick",
        "event",
        "gone",
        "edges",
        "writes",
        "moved",
        "max m",
    );
    let last = script.iter().map(|s| s.0).max().unwrap_or(0);
    for tick in 0..=last {
        let mut label = "";
        for (t, ev, what) in &script {
            if *t == tick {
                sim.push_event(ev.clone());
                label = what;
            }
        }
        sim.step();
        let log = &sim.world.resource::<DestructionLog>().0;
        let gone = log.len();
        let edges: u32 = log.iter().map(|r| r.qualified_edges.count_ones()).sum();
        let writes: u32 = log.iter().map(|r| r.pattern_bone_writes + r.random_bone_writes).sum();
        let bones = sim.bones(grid);
        let moved = bones.iter_nonzero().count();
        let max = bones.iter_nonzero().map(|(_, v)| v.length()).fold(0.0f32, f32::max);
        let hash = sim.state_hash();
        if label.is_empty() && gone > 0 {
            label = "  (the round penetrates)";
        }
        if !label.is_empty() {
            let _ = writeln!(
                out,
                "{tick:>4}  {label:<34} {gone:>4} {edges:>5} {writes:>6} {moved:>6} {max:>7.3}  {hash:016x}"
            );
        }
    }
    let bones = sim.bones(grid);
    let mut top: Vec<_> = bones.iter_nonzero().collect();
    top.sort_by(|a, b| {
        b.1.length()
            .total_cmp(&a.1.length())
            .then((a.0.z, a.0.y, a.0.x).cmp(&(b.0.z, b.0.y, b.0.x)))
    });
    let _ = writeln!(out, "\nlargest bone offsets (lattice index → offset in m, last trigger):");
    for (b, v) in top.iter().take(8) {
        let cause = bones.cause(*b).last.map(|t| format!("{t:?}")).unwrap_or_default();
        let _ = writeln!(
            out,
            "  ({:>3},{:>3},{:>3}) → ({:+.3}, {:+.3}, {:+.3})  |{:.3}|  {cause}",
            b.x,
            b.y,
            b.z,
            v.x,
            v.y,
            v.z,
            v.length()
        );
    }
    let mut by_trigger = [0.0f32; 5];
    for (b, _) in bones.iter_nonzero() {
        for (acc, m) in by_trigger.iter_mut().zip(bones.cause(b).moved_m) {
            *acc += m;
        }
    }
    let _ = writeln!(out, "\npushes asked of the bones, by trigger (m):");
    for (t, m) in Trigger::ALL.iter().zip(by_trigger) {
        let _ = writeln!(out, "  {:<12} {m:>8.3}", format!("{t:?}"));
    }
    let _ = writeln!(
        out,
        "\n{} bones stored in {} KiB (+{} KiB attribution); {} blocks remain.",
        bones.stored_bones(),
        bones.memory_bytes() / 1024,
        bones.attribution_bytes() / 1024,
        sim.grid(grid).len()
    );
    out
}
