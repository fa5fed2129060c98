//! dentlab's deformation benchmarks, each against an SE1-style baseline run in the same
//! process: bones in a `HashMap<IVec3, Vec3>` and cubes in a `HashMap<IVec3, u32>`, both with
//! the standard hasher, as SE1's `Dictionary`s. The baseline does the same work with the same
//! geometry and random streams; only the storage differs. Run with
//! `cargo bench --bench deformation`; it prints rates, ratios and the targets.
#![allow(clippy::disallowed_types, clippy::needless_range_loop, missing_docs)] // the baseline *is* a HashMap

use bevy_ecs::entity::Entity;
use dentlab_systems::destruction::{
    EDGES, Edge, PatternScratch, bone_intensities, destroy_block_bones, destruction_rng,
    edge_geometry,
};
use dentlab_systems::prelude::*;
use dentlab_systems::radial::{RadialPush, radial_push};
use dentlab_systems::rng::EventRng;
use glam::{IVec3, Vec3};
use std::cell::RefCell;
use std::collections::HashMap;
use std::hint::black_box;
use std::time::Instant;

/// Median seconds per operation of `a` and of `b`, their samples interleaved (a, b, a, b, …)
/// so that a machine whose speed drifts during the run slows both alike. `setup_*` runs
/// untimed before each sample; each run returns how many operations it did.
fn time_pair(
    samples: usize,
    mut setup_a: impl FnMut(),
    mut a: impl FnMut() -> u64,
    mut setup_b: impl FnMut(),
    mut b: impl FnMut() -> u64,
) -> (f64, f64) {
    let time = |setup: &mut dyn FnMut(), run: &mut dyn FnMut() -> u64| {
        setup();
        let start = Instant::now();
        let done = run();
        start.elapsed().as_secs_f64() / done.max(1) as f64
    };
    time(&mut setup_a, &mut a); // warm up
    time(&mut setup_b, &mut b);
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..samples {
        ta.push(time(&mut setup_a, &mut a));
        tb.push(time(&mut setup_b, &mut b));
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (median(ta), median(tb))
}

// ---------------------------------------------------------------- SE1-style baseline store

struct Se1Grid {
    cubes: HashMap<IVec3, u32>,
    bones: HashMap<IVec3, Vec3>,
    touched: Vec<IVec3>,
}

impl Se1Grid {
    fn qualifies(&self, block: &Block, edge: usize) -> bool {
        let Edge { axis: a, p, q, side_p: sp, side_q: sq } = EDGES[edge];
        let n = block.size.cells();
        let (cp, cq) = edge_geometry(block, edge).corner;
        let cell = |t: i32, c: i32| if t > 0 { c } else { c - 1 };
        [(-sp, sq), (sp, -sq), (-sp, -sq)].into_iter().all(|(tp, tq)| {
            (0..n).all(|i| {
                let mut c = IVec3::ZERO;
                c[a] = block.min[a] + i;
                c[p] = cell(tp, cp);
                c[q] = cell(tq, cq);
                self.cubes.contains_key(&c)
            })
        })
    }

    fn destroy(
        &mut self,
        block: &Block,
        cfg: &SimulationConfiguration,
        table: &CornerLookup,
        rng: &mut EventRng,
    ) {
        let max = cfg.bone_deformation.max_bone_offset_m;
        let amount = cfg.cube_grid_deformation.scale(block.size) * max;
        let mark = self.touched.len();
        for edge in 0..12 {
            if !self.qualifies(block, edge) {
                continue;
            }
            let g = edge_geometry(block, edge);
            let (ou, ov) = g.position;
            let [ic, ip, iq] = bone_intensities(table.0[ou as usize][ov as usize], g.position);
            for plane in g.planes.0..=g.planes.1 {
                let along = IVec3::AXES[EDGES[edge].axis] * plane;
                for (bone, i) in [(g.corner_bone, ic), (g.p_bone, ip), (g.q_bone, iq)] {
                    *self.bones.entry(bone + along).or_default() += g.direction * amount * i;
                    self.touched.push(bone + along);
                }
            }
        }
        let (lo, hi) = bone_range_of_block(block);
        let rd = &cfg.random_deformation;
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let (dir, u) = rng.direction_and_unit();
                    let d = dir
                        * ((rd.min_intensity + (rd.max_intensity - rd.min_intensity) * u) * amount);
                    let b = IVec3::new(x, y, z);
                    *self.bones.entry(b).or_default() += d;
                    self.touched.push(b);
                }
            }
        }
        for i in mark..self.touched.len() {
            if let Some(v) = self.bones.get_mut(&self.touched[i])
                && v.length_squared() > max * max
            {
                *v *= max / v.length();
            }
        }
    }

    fn radial(
        &mut self,
        centre: Vec3,
        radius: f32,
        amount: f32,
        falloff: &Falloff,
        max: f32,
    ) -> u64 {
        let lo = ((centre - Vec3::splat(radius)) / BONE_SPACING_M).ceil().as_ivec3();
        let hi = ((centre + Vec3::splat(radius)) / BONE_SPACING_M).floor().as_ivec3();
        let mut moved = 0;
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let b = IVec3::new(x, y, z);
                    let d = bone_rest_position_m(b) - centre;
                    let d2 = d.length_squared();
                    if d2 >= radius * radius || d2 == 0.0 {
                        continue;
                    }
                    if let Some(v) = self.bones.get_mut(&b) {
                        let len = d2.sqrt();
                        *v += d * (amount * falloff.eval(len / radius, radius) / len);
                        if v.length_squared() > max * max {
                            *v *= max / v.length();
                        }
                        self.touched.push(b);
                        moved += 1;
                    }
                }
            }
        }
        moved
    }
}

// ---------------------------------------------------------------- fixtures

/// A solid cube of `count³` blocks of `size` as dentlab storage, and its interior blocks.
fn solid(count: i32, size: BlockSize) -> (BlockGrid, BoneStorage, Vec<Block>) {
    let mut grid = BlockGrid::new();
    let mut bones = BoneStorage::new();
    let mut interior = Vec::new();
    for (id, b) in solid_blocks(count, size).into_iter().enumerate() {
        grid.insert(Entity::from_raw_u32(id as u32 + 1).unwrap(), b).unwrap();
        bones.ensure_block(&b).unwrap();
        let k = b.min / size.cells();
        if [k.x, k.y, k.z].iter().all(|&v| v > 0 && v < count - 1) {
            interior.push(b);
        }
    }
    (grid, bones, interior)
}

/// The same solid cube in the SE1-style store: every cell and every bone a hash entry.
fn se1_solid(count: i32, size: BlockSize) -> Se1Grid {
    let mut se = Se1Grid { cubes: HashMap::new(), bones: HashMap::new(), touched: Vec::new() };
    let n = size.cells();
    for (id, b) in solid_blocks(count, size).into_iter().enumerate() {
        for c in 0..n * n * n {
            se.cubes.insert(b.min + IVec3::new(c % n, (c / n) % n, c / (n * n)), id as u32 + 1);
        }
        let (lo, hi) = bone_range_of_block(&b);
        for bz in lo.z..=hi.z {
            for by in lo.y..=hi.y {
                for bx in lo.x..=hi.x {
                    se.bones.insert(IVec3::new(bx, by, bz), Vec3::ZERO);
                }
            }
        }
    }
    se
}

fn solid_blocks(count: i32, size: BlockSize) -> Vec<Block> {
    let n = size.cells();
    let mut v = Vec::new();
    for z in 0..count {
        for y in 0..count {
            for x in 0..count {
                v.push(Block { min: IVec3::new(x, y, z) * n, size, kind: BlockKindId(0) });
            }
        }
    }
    v
}

/// Seconds per destruction pattern for dentlab and the baseline (see `main`).
fn bench_destruction(
    count: i32,
    spaced: bool,
    reuse: bool,
    samples: usize,
    cfg: &SimulationConfiguration,
    table: &CornerLookup,
) -> (f64, f64) {
    let size = BlockSize::TwoAndHalf;
    let (grid, bones, interior) = solid(count, size);
    let victims: Vec<Block> = interior
        .into_iter()
        .filter(|b| !spaced || (b.min / size.cells()).to_array().iter().all(|k| k % 2 == 1))
        .collect();
    let bones = RefCell::new(bones);
    let se = RefCell::new(se1_solid(count, size));
    let se_rest = se.borrow().bones.clone();
    let mut scratch = PatternScratch::default();
    time_pair(
        samples,
        || bones.borrow_mut().reset(),
        || {
            let mut bones = bones.borrow_mut();
            for b in &victims {
                let mut rng = destruction_rng(1, 0, GridId(0), b);
                if !reuse {
                    scratch.forget_templates();
                }
                black_box(destroy_block_bones(
                    &grid,
                    &mut bones,
                    b,
                    cfg,
                    table,
                    &mut rng,
                    &mut scratch,
                ));
                bones.clear_touched();
            }
            victims.len() as u64
        },
        || se.borrow_mut().bones.clone_from(&se_rest),
        || {
            let mut se = se.borrow_mut();
            for b in &victims {
                let mut rng = destruction_rng(1, 0, GridId(0), b);
                se.destroy(b, cfg, table, &mut rng);
                se.touched.clear();
            }
            victims.len() as u64
        },
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    // `--only WORD`: run only the benchmarks whose label contains WORD.
    let only = args.iter().position(|a| a == "--only").and_then(|i| args.get(i + 1)).cloned();
    let want = |label: &str| only.as_ref().is_none_or(|w| label.contains(w.as_str()));
    let samples = if quick { 5 } else { 31 };
    let cfg = SimulationConfiguration::standard();
    let table = cfg.cube_grid_deformation.lookup();

    println!(
        "dentlab deformation benchmarks (one thread; median of {samples} interleaved samples)\n"
    );
    println!("{:<44} {:>14} {:>14} {:>8}  target", "benchmark", "dentlab", "SE1-style", "ratio");

    // 1. Destruction patterns of 2.5 m blocks, all 12 edges qualifying (the heaviest case),
    //    random pass and clamp on, bones at rest at the start of each sample:
    //    - separate: every other interior block of a 14³ solid grid, so each destruction
    //      meets bones no other destruction of the sample moved (what a game sees);
    //    - crowded: every interior block of a 10³ grid in turn, so each bone collects up to
    //      eight patterns and most writes hit the clamp (worst case);
    //    - each a new kind: *separate* with the kept pattern templates forgotten before every
    //      destruction, so each pattern is summed edge by edge (the cost of a kind of
    //      destruction met for the first time; reported, not a target).
    for (label, count, spaced, reuse) in [
        ("destruction patterns, 2.5 m, separate", 14, true, true),
        ("destruction patterns, 2.5 m, crowded", 10, false, true),
        ("destruction patterns, 2.5 m, each a new kind", 14, true, false),
    ] {
        if !want(label) {
            continue;
        }
        let (ours, base) = bench_destruction(count, spaced, reuse, samples, &cfg, &table);
        let status = match (reuse, 1.0 / ours >= 500_000.0) {
            (false, _) => "(report)",
            (true, true) => "≥ 500,000 /s: met",
            (true, false) => "≥ 500,000 /s: MISSED",
        };
        println!(
            "{:<44} {:>11.0} /s {:>11.0} /s {:>7.1}×  {status}",
            label,
            1.0 / ours,
            1.0 / base,
            base / ours,
        );
    }

    // 2. Radial update: every bone within 10 m of a point pushed away from it, in a solid
    //    40 m cube of 1 m blocks (41³ bones), once per sample on bones at rest (as before a
    //    real explosion; pushed many times without a reset they would saturate and the samples
    //    would measure the clamp instead).
    // 3. Explosion, r = 10 m, on the same grid: the deformation pass as the explosion system
    //    runs it, only bones that belong to a block (owner count > 0) move.
    let (grid, bones, _) = solid(40, BlockSize::One);
    let (bones, se) = (RefCell::new(bones), RefCell::new(se1_solid(40, BlockSize::One)));
    let se_rest = se.borrow().bones.clone();
    let radial_samples = if quick { 51 } else { 301 };
    let bench_push = |owners: Option<&BlockGrid>| {
        let falloff = Falloff::Linear;
        let push = RadialPush {
            centre_m: Vec3::new(20.3, 19.6, 20.1),
            radius_m: 10.0,
            amount_m: 0.001,
            falloff: &falloff,
            max_len: 1.0,
            trigger: Trigger::Explosion,
        };
        time_pair(
            radial_samples,
            || bones.borrow_mut().reset(),
            || {
                let mut bones = bones.borrow_mut();
                let n = radial_push(&mut bones, &push, owners) as u64;
                bones.clear_touched();
                n
            },
            || se.borrow_mut().bones.clone_from(&se_rest),
            || {
                let mut se = se.borrow_mut();
                let n = se.radial(push.centre_m, push.radius_m, push.amount_m, &falloff, 1.0);
                se.touched.clear();
                n
            },
        )
    };
    if want("radial update") {
        let (ours, base) = bench_push(None);
        println!(
            "{:<44} {:>9.1} M/s {:>9.1} M/s {:>7.1}×  ≥ 10× baseline: {}",
            "radial update, r = 10 m (bone updates)",
            1e-6 / ours,
            1e-6 / base,
            base / ours,
            if base / ours >= 10.0 { "met" } else { "MISSED" }
        );
    }
    if want("explosion") {
        let (ours, base) = bench_push(Some(&grid));
        println!(
            "{:<44} {:>9.1} M/s {:>9.1} M/s {:>7.1}×  ≥ 10× and ≥ 200 M/s: {}",
            "explosion r = 10 m, solid grid (bone updates)",
            1e-6 / ours,
            1e-6 / base,
            base / ours,
            if base / ours >= 10.0 && 1e-6 / ours >= 200.0 { "met" } else { "MISSED" }
        );
    }

    // 4. 10,000 projectiles in flight against a 40 × 40 m wall of heavy 1 m blocks, through the
    //    whole tick schedule; the baseline steps the same projectiles through the same cells
    //    with SE1-style hash lookups (no dents, no damage: it only finds the hits).
    if want("projectiles") {
        let count = if quick { 2_000 } else { 10_000 };
        let ticks = if quick { 10 } else { 30 };
        let make = || {
            let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
            let g = sim.spawn_grid(GridId(0));
            for y in 0..40 {
                for z in 0..40 {
                    sim.place(g, "heavy_armor", BlockSize::One, IVec3::new(400, 4 * y, 4 * z))
                        .unwrap();
                }
            }
            for i in 0..count {
                let (y, z) = ((i % 100) as f32 * 0.4 + 0.1, (i / 100) as f32 * 0.4 + 0.1);
                sim.push_event(FireProjectile {
                    grid: GridId(0),
                    origin_m: Vec3::new(-(i % 7) as f32 * 3.0, y, z),
                    direction: Vec3::new(1.0, 0.01, -0.01),
                    kind: "small_caliber".into(),
                    speed_mps: None,
                });
            }
            sim
        };
        let sim = RefCell::new(make());
        let cells: HashMap<IVec3, u32> = {
            let s = sim.borrow();
            let g = s.world.iter_entities().find(|e| e.contains::<BlockGrid>()).unwrap().id();
            s.grid(g)
                .blocks()
                .flat_map(|(_, b)| {
                    let n = b.size.cells();
                    (0..n * n * n)
                        .map(move |c| (b.min + IVec3::new(c % n, (c / n) % n, c / (n * n)), 1))
                })
                .collect()
        };
        let dt = 1.0 / 60.0;
        let (ours, base) = time_pair(
            if quick { 3 } else { 7 },
            || *sim.borrow_mut() = make(),
            || {
                let mut sim = sim.borrow_mut();
                for _ in 0..ticks {
                    sim.step();
                }
                ticks
            },
            || {},
            || {
                let mut hits = 0u64;
                for i in 0..count {
                    let (y, z) = ((i % 100) as f32 * 0.4 + 0.1, (i / 100) as f32 * 0.4 + 0.1);
                    let mut p = Vec3::new(-(i % 7) as f32 * 3.0, y, z);
                    let v = Vec3::new(1.0, 0.01, -0.01).normalize() * 400.0;
                    for _ in 0..ticks {
                        let to = p + v * dt;
                        dentlab_systems::traverse::for_each_cell(p, to, |c| {
                            if cells.contains_key(&c.cell) {
                                hits += 1;
                                return false;
                            }
                            true
                        });
                        p = to;
                    }
                }
                black_box(hits);
                ticks
            },
        );
        println!(
            "{:<44} {:>10.0} t/s {:>10.0} t/s {:>7.1}×  ticks/s with {count} in flight",
            "projectiles in flight (ticks)",
            1.0 / ours,
            1.0 / base,
            base / ours,
        );
    }

    // 5. A 100,000-block grid (a solid 20 × 100 × 50 m ship of 1 m blocks) with one event per
    //    tick — a round, a block damaged, a light impact in turn — through the whole schedule.
    if want("ship") {
        let ticks = if quick { 1_000 } else { 5_000 };
        let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
        let g = sim.spawn_grid(GridId(0));
        for x in 0..20 {
            for y in 0..100 {
                for z in 0..50 {
                    sim.place(g, "light_armor", BlockSize::One, IVec3::new(4 * x, 4 * y, 4 * z))
                        .unwrap();
                }
            }
        }
        let blocks = sim.grid(g).len();
        let event = |t: u64| -> SimEvent {
            let (y, z) = ((t * 37 % 400) as i32, (t * 53 % 200) as i32);
            match t % 3 {
                0 => SimEvent::FireProjectile(FireProjectile {
                    grid: GridId(0),
                    origin_m: Vec3::new(-5.0, y as f32 * 0.25 + 0.1, z as f32 * 0.25 + 0.1),
                    direction: Vec3::X,
                    kind: "small_caliber".into(),
                    speed_mps: None,
                }),
                1 => SimEvent::Block(BlockEvent {
                    grid: GridId(0),
                    cell: IVec3::new(0, y, z),
                    action: BlockAction::Damage(40.0),
                }),
                _ => SimEvent::Impact(Impact {
                    grid: GridId(0),
                    point_m: Vec3::new(0.0, y as f32 * 0.25, z as f32 * 0.25),
                    normal: Vec3::NEG_X,
                    impulse: 3000.0,
                }),
            }
        };
        for t in 0..100 {
            sim.push_event(event(t));
            sim.step();
        }
        let start = Instant::now();
        for t in 100..100 + ticks {
            sim.push_event(event(t));
            sim.step();
        }
        let rate = ticks as f64 / start.elapsed().as_secs_f64();
        println!(
            "{:<44} {:>10.0} t/s {:>14} {:>8}  ≥ 10,000 ticks/s: {}",
            format!("ship of {blocks} blocks, 1 event/tick"),
            rate,
            "",
            "",
            if rate >= 10_000.0 { "met" } else { "MISSED" }
        );
    }

    let bones = bones.borrow();
    println!(
        "\nmemory: {} bones in {:.1} MiB ({:.2} B/bone); the baseline's HashMap holds {} bones",
        bones.stored_bones(),
        bones.memory_bytes() as f64 / (1 << 20) as f64,
        bones.memory_bytes() as f64 / bones.stored_bones() as f64,
        se.borrow().bones.len()
    );
}
