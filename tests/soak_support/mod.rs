//! The soak run shared by `benches/soak.rs` (the full size) and `tests/issue_012_soak.rs` (a
//! short, small one): a solid ship of 1 m light armour, a number of deformation-only rounds
//! kept in flight (each one that stops is refired), and deformation-only blasts every tick
//! at positions from a seeded stream. After every tick it checks that no bone is NaN or
//! longer than `MaxBoneOffset` and that no cell is inverted (spec §2), and samples the
//! process's resident memory.
#![allow(dead_code)]

use bevy_ecs::prelude::*;
use dentlab::runner::{PHASES, PhaseClock, add_phase_clock};
use dentlab_systems::constraints::{enforce_min_gap, enforce_min_gap_in_boxes, find_inverted_pair};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};
use rand_core::Rng;
use rand_pcg::Pcg32;
use std::time::{Duration, Instant};

/// What to run.
#[derive(Clone, Copy, Debug)]
pub struct SoakParams {
    /// Ship size in 1 m blocks (x, y, z).
    pub ship: IVec3,
    /// Rounds kept in flight.
    pub rounds: usize,
    /// Blasts every tick.
    pub blasts: usize,
    /// Largest blast radius, metres.
    pub max_radius_m: f32,
    /// Ticks to run.
    pub ticks: u64,
    /// Seed of the positions.
    pub seed: u64,
    /// Every this many ticks, also time the no-inversion pass as it was before issue 12
    /// (seeding every lattice point of every touched box) against the current one, on copies
    /// of that tick's bones, and check both give the same bones (`None`: never).
    pub compare_every: Option<u64>,
}

impl SoakParams {
    /// The soak: the 100,000-block ship (20 × 100 × 50 m), 10,000 rounds in flight,
    /// 100 blasts of r ≤ 10 m every tick, 10,000 ticks.
    pub const FULL: Self = Self {
        ship: IVec3::new(20, 100, 50),
        rounds: 10_000,
        blasts: 100,
        max_radius_m: 10.0,
        ticks: 10_000,
        seed: 12,
        compare_every: None,
    };
}

/// What a run measured.
#[derive(Clone, Debug, Default)]
pub struct SoakReport {
    /// Ticks run.
    pub ticks: u64,
    /// Blocks in the ship.
    pub blocks: usize,
    /// Stored bones.
    pub stored_bones: usize,
    /// Wall time of the ticks (without the checks).
    pub elapsed: Duration,
    /// Wall time of the after-tick checks.
    pub checks: Duration,
    /// Per phase ([`PHASES`] order), wall time.
    pub phases: [Duration; 7],
    /// Rounds fired (including the first volley), projectile hits, blasts run.
    pub fired: u64,
    /// Projectile hits.
    pub hits: u64,
    /// Blasts run.
    pub blasts: u64,
    /// Pairs the no-inversion pass fixed.
    pub pairs_fixed: u64,
    /// Seeds of the no-inversion pass, summed over ticks.
    pub seeds: u64,
    /// Resident memory (KiB) after the first tick, and the most at any later sample.
    pub rss_first_kib: u64,
    /// Most resident memory seen after a tick, KiB.
    pub rss_max_kib: u64,
    /// Resident memory after the last tick, KiB.
    pub rss_last_kib: u64,
    /// Peak resident memory of the process (`VmHWM`), KiB.
    pub peak_kib: u64,
    /// Largest bone offset seen, metres.
    pub largest_offset_m: f32,
    /// The first broken rule, if any: (tick, what).
    pub violation: Option<(u64, String)>,
    /// Ticks compared (see [`SoakParams::compare_every`]), and the summed time of the old
    /// and the current pass on them, with the old pass's seeds.
    pub compared: u64,
    /// Old pass time over the compared ticks.
    pub old_pass: Duration,
    /// Current pass time over the compared ticks.
    pub new_pass: Duration,
    /// Old pass seeds (lattice points of the touched boxes, duplicates included).
    pub old_seeds: u64,
}

impl SoakReport {
    /// Ticks per second of simulation wall time.
    pub fn ticks_per_second(&self) -> f64 {
        self.ticks as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }

    /// The report as text.
    pub fn describe(&self) -> String {
        let per = |d: Duration| d.as_secs_f64() * 1e3 / self.ticks.max(1) as f64;
        let mut s = format!(
            "soak: {} ticks, {} blocks, {} stored bones\n  {:.1} ticks/s ({:.2} ms a tick), checks {:.2} ms a tick\n",
            self.ticks,
            self.blocks,
            self.stored_bones,
            self.ticks_per_second(),
            per(self.elapsed),
            per(self.checks),
        );
        for (name, d) in PHASES.iter().zip(self.phases) {
            s += &format!("  {name:<12} {:>8.3} ms a tick\n", per(d));
        }
        s += &format!(
            "  rounds fired {}, hits {}, blasts {}, pairs fixed {}, seeds {:.0} a tick\n",
            self.fired,
            self.hits,
            self.blasts,
            self.pairs_fixed,
            self.seeds as f64 / self.ticks.max(1) as f64
        );
        s += &format!(
            "  memory: RSS {:.1} MiB after tick 1, at most {:.1} MiB, {:.1} MiB at the end; peak (VmHWM) {:.1} MiB\n",
            self.rss_first_kib as f64 / 1024.0,
            self.rss_max_kib as f64 / 1024.0,
            self.rss_last_kib as f64 / 1024.0,
            self.peak_kib as f64 / 1024.0,
        );
        s += &format!("  largest bone offset {:.4} m\n", self.largest_offset_m);
        if self.compared > 0 {
            let per = |d: Duration| d.as_secs_f64() * 1e3 / self.compared as f64;
            s += &format!(
                "  no-inversion pass on {} sampled ticks: before issue 12 {:.2} ms a tick ({:.0} seeds), now {:.2} ms, the same bones\n",
                self.compared,
                per(self.old_pass),
                self.old_seeds as f64 / self.compared as f64,
                per(self.new_pass),
            );
        }
        match &self.violation {
            None => s += "  every tick: no NaN, no offset over MaxBoneOffset, no inverted cell\n",
            Some((t, what)) => s += &format!("  VIOLATION after tick {t}: {what}\n"),
        }
        s
    }
}

/// `VmRSS` and `VmHWM` of this process in KiB (0 where `/proc` has none).
pub fn memory_kib() -> (u64, u64) {
    let text = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        text.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// The bones and touched boxes just before the constraint pass, when asked for.
#[derive(Resource, Default)]
struct Capture {
    wanted: bool,
    taken: Option<(BoneStorage, Vec<(IVec3, IVec3)>)>,
}

fn capture(mut c: ResMut<Capture>, grids: Query<&BoneStorage>) {
    if c.wanted {
        c.wanted = false;
        if let Some(b) = grids.iter().next() {
            c.taken = Some((b.clone(), b.touched().to_vec()));
        }
    }
}

/// The deformation-only round the soak fires: small calibre, no damage (so the ship
/// stays whole), every hit a dent.
fn soak_config() -> SimulationConfiguration {
    let mut cfg = SimulationConfiguration::standard();
    let mut round = cfg.projectiles.definitions[0].clone();
    round.name = "soak_round".into();
    round.damage = 0.0;
    cfg.projectiles.definitions.push(round);
    cfg
}

/// Runs the soak; `progress` is called after every tick with the tick number.
pub fn run_soak(p: SoakParams, mut progress: impl FnMut(u64, &SoakReport)) -> SoakReport {
    let cfg = soak_config();
    let max = cfg.bone_deformation.max_bone_offset_m;
    let gap = cfg.bone_deformation.min_bone_gap_m;
    let mut sim = Simulation::new(cfg, p.seed);
    let g = sim.spawn_grid(GridId(0));
    for x in 0..p.ship.x {
        for y in 0..p.ship.y {
            for z in 0..p.ship.z {
                sim.place(g, "light_armor", BlockSize::One, IVec3::new(4 * x, 4 * y, 4 * z))
                    .expect("the ship fits");
            }
        }
    }
    add_phase_clock(&mut sim);
    sim.world.init_resource::<Capture>();
    sim.schedule
        .add_systems(capture.after(TickSystems::Destruction).before(TickSystems::Constraints));
    let size = p.ship.as_vec3();
    let mut rng = Pcg32::new(p.seed, 0x5eed);
    let mut unit = move || (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
    let mut report = SoakReport {
        blocks: sim.grid(g).len(),
        stored_bones: sim.bones(g).stored_bones(),
        ..Default::default()
    };
    let mut in_flight = 0usize;
    for tick in 1..=p.ticks {
        // Refire what stopped: from 1 to 60 m in front of the ship's -x face, at it.
        for _ in in_flight..p.rounds {
            let origin = Vec3::new(-1.0 - 59.0 * unit(), size.y * unit(), size.z * unit());
            let direction = Vec3::new(1.0, 0.2 * (unit() - 0.5), 0.2 * (unit() - 0.5));
            sim.push_event(FireProjectile {
                grid: GridId(0),
                origin_m: origin,
                direction,
                kind: "soak_round".into(),
                speed_mps: None,
            });
            report.fired += 1;
        }
        // The blasts' whole boxes of bones (as the pass before issue 12 logged them).
        let mut blast_boxes = Vec::new();
        for _ in 0..p.blasts {
            let centre_m = Vec3::new(unit(), unit(), unit()) * size;
            let radius_m = 1.0 + (p.max_radius_m - 1.0) * unit();
            blast_boxes.push((
                (centre_m - Vec3::splat(radius_m)).ceil().as_ivec3(),
                (centre_m + Vec3::splat(radius_m)).floor().as_ivec3(),
            ));
            sim.push_event(Explosion {
                grid: GridId(0),
                centre_m,
                radius_m,
                damage: 0.0,
                deformation_intensity: 0.02 + 0.2 * unit(),
                falloff: Falloff::Linear,
            });
        }
        let compare = p.compare_every.is_some_and(|n| n > 0 && tick % n == 0);
        sim.world.resource_mut::<Capture>().wanted = compare;
        let start = Instant::now();
        sim.step();
        report.elapsed += start.elapsed();
        if let Some((before, boxes)) = sim.world.resource_mut::<Capture>().taken.take() {
            let mut old = before.clone();
            let start = Instant::now();
            // The touched log ends with one box per blast, clipped to storage; the old pass
            // had them whole.
            let mut whole = boxes.clone();
            if whole.len() >= blast_boxes.len() {
                whole.truncate(whole.len() - blast_boxes.len());
                whole.extend(&blast_boxes);
            }
            let mut seeds = Vec::new();
            for &(lo, hi) in &whole {
                for z in lo.z..=hi.z {
                    for y in lo.y..=hi.y {
                        for x in lo.x..=hi.x {
                            seeds.push(IVec3::new(x, y, z));
                        }
                    }
                }
            }
            report.old_seeds += seeds.len() as u64;
            enforce_min_gap(&mut old, &seeds, gap);
            report.old_pass += start.elapsed();
            let mut new = before;
            let start = Instant::now();
            enforce_min_gap_in_boxes(&mut new, &boxes, gap);
            report.new_pass += start.elapsed();
            report.compared += 1;
            let bits = |s: &BoneStorage| {
                s.iter_stored().map(|(_, v)| v.to_array().map(f32::to_bits)).collect::<Vec<_>>()
            };
            let now = bits(sim.bones(g));
            if report.violation.is_none() && (bits(&old) != now || bits(&new) != now) {
                report.violation = Some((tick, "the old and the new pass disagree".into()));
            }
        }
        report.ticks = tick;
        let ps = *sim.world.resource::<ProjectileStats>();
        in_flight = (ps.in_flight - ps.despawned) as usize;
        report.hits += ps.hits;
        report.blasts += sim.world.resource::<ExplosionStats>().explosions;
        let c = *sim.world.resource::<ConstraintStats>();
        report.pairs_fixed += c.gaps.pairs_fixed + c.gaps.pairs_zeroed;
        report.seeds += c.bones_checked;
        // The checks, over every stored bone.
        let start = Instant::now();
        let bones = sim.bones(g);
        for (b, v) in bones.iter_stored() {
            let len = v.length();
            report.largest_offset_m = report.largest_offset_m.max(len);
            if report.violation.is_none() {
                if !v.is_finite() {
                    report.violation = Some((tick, format!("bone {b} is {v}")));
                } else if len > max * (1.0 + 1e-6) {
                    report.violation = Some((tick, format!("bone {b} is {len} m long")));
                }
            }
        }
        if report.violation.is_none()
            && let Some((lo, hi, d)) = find_inverted_pair(bones, gap)
        {
            report.violation = Some((tick, format!("bones {lo} and {hi} only {d} m apart")));
        }
        report.checks += start.elapsed();
        let (rss, hwm) = memory_kib();
        if tick == 1 {
            report.rss_first_kib = rss;
        }
        report.rss_max_kib = report.rss_max_kib.max(rss);
        report.rss_last_kib = rss;
        report.peak_kib = hwm;
        report.stored_bones = bones.stored_bones();
        report.phases = sim.world.resource::<PhaseClock>().spent;
        progress(tick, &report);
        if report.violation.is_some() {
            break;
        }
    }
    report
}
