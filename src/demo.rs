//! The built-in headless demo: a small mixed-size hull, a few blocks destroyed by damage,
//! and what moved.

use dentlab_systems::prelude::*;
use glam::IVec3;
use std::fmt::Write as _;

/// What the demo does, tick by tick.
pub fn demo_script() -> Vec<(u64, BlockEvent, &'static str)> {
    let ev = |cell: IVec3, action: BlockAction| BlockEvent {
        grid: GridId(0),
        cell,
        action,
    };
    vec![
        (
            1,
            ev(IVec3::new(11, 6, 6), BlockAction::DestroyByDamage),
            "destroy an interior 1 m block",
        ),
        (
            2,
            ev(IVec3::new(1, 6, 6), BlockAction::DestroyByDamage),
            "destroy a 0.25 m padding block",
        ),
        (
            3,
            ev(IVec3::new(15, 14, 10), BlockAction::Remove),
            "remove a block (no dent)",
        ),
        (
            4,
            ev(IVec3::new(7, 2, 13), BlockAction::DestroyByDamage),
            "destroy a 2.5 m deck block",
        ),
        (
            5,
            ev(IVec3::new(19, 10, 2), BlockAction::Damage(80.0)),
            "damage 80 (survives)",
        ),
        (
            6,
            ev(IVec3::new(19, 10, 2), BlockAction::Damage(80.0)),
            "damage 80 more (destroyed)",
        ),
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
                sim.place(
                    g,
                    "light_armor",
                    BlockSize::One,
                    IVec3::new(3 + 4 * x, 4 * y, 4 * z),
                )
                .expect("demo layout");
            }
        }
    }
    for z in 0..12 {
        for y in 0..16 {
            for x in 0..3 {
                sim.place(g, "light_armor", BlockSize::Quarter, IVec3::new(x, y, z))
                    .expect("padding");
            }
        }
    }
    for y in 0..1 {
        for x in 0..2 {
            sim.place(
                g,
                "heavy_armor",
                BlockSize::TwoAndHalf,
                IVec3::new(3 + 10 * x, 10 * y, 12),
            )
            .expect("deck");
        }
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
        "dentlab demo: {} blocks, seed {seed}\n{:>4}  {:<34} {:>6} {:>7} {:>7} {:>9}  state hash",
        sim.grid(grid).len(),
        "tick",
        "event",
        "edges",
        "writes",
        "moved",
        "max (m)"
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
        let edges: u32 = log.iter().map(|r| r.qualified_edges.count_ones()).sum();
        let writes: u32 = log
            .iter()
            .map(|r| r.pattern_bone_writes + r.random_bone_writes)
            .sum();
        let bones = sim.bones(grid);
        let moved = bones.iter_nonzero().count();
        let max = bones
            .iter_nonzero()
            .map(|(_, v)| v.length())
            .fold(0.0f32, f32::max);
        let hash = sim.state_hash();
        if !label.is_empty() {
            let _ = writeln!(
                out,
                "{tick:>4}  {label:<34} {edges:>6} {writes:>7} {moved:>7} {max:>9.3}  {hash:016x}"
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
    let _ = writeln!(out, "\nlargest bone offsets (lattice index → offset in m):");
    for (b, v) in top.iter().take(8) {
        let _ = writeln!(
            out,
            "  ({:>3},{:>3},{:>3}) → ({:+.3}, {:+.3}, {:+.3})  |{:.3}|",
            b.x,
            b.y,
            b.z,
            v.x,
            v.y,
            v.z,
            v.length()
        );
    }
    let _ = writeln!(
        out,
        "\n{} bones stored in {} KiB; {} blocks remain.",
        bones.stored_bones(),
        bones.memory_bytes() / 1024,
        sim.grid(grid).len()
    );
    out
}
