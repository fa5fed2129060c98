//! Running a scenario headless: hashes, expectations, a per-trigger summary, bone dumps.

use crate::scenario::{
    BuiltScenario, Expectation, LoadedScenario, MAX_FILE_BYTES, ScenarioError, build_simulation,
    parse_hash, read_text_file,
};
use bevy_ecs::prelude::*;
use dentlab_components::config::FieldIssue;
use dentlab_components::limits::{self, MAX_SWEEP_SEEDS};
use dentlab_systems::prelude::*;
use glam::IVec3;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Options of one run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Ticks to run instead of the scenario's.
    pub ticks: Option<u64>,
    /// Seed instead of the scenario's.
    pub seed: Option<u64>,
    /// Record the state hash every this many ticks (expectation ticks are always recorded).
    pub hash_every: Option<u64>,
}

impl RunOptions {
    /// Appends every problem with the options to `issues`, each under the command-line flag
    /// that sets it (`--ticks`: at most [`limits::MAX_TICKS`], like a scenario's `ticks`).
    pub fn check(&self, issues: &mut Vec<FieldIssue>) {
        if let Some(t) = self.ticks {
            limits::ticks(issues, "--ticks", t);
        }
    }

    /// [`Self::check`] as an input error naming the scenario they were given with.
    pub fn validate(&self, loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        let mut issues = Vec::new();
        self.check(&mut issues);
        if issues.is_empty() {
            Ok(())
        } else {
            Err(ScenarioError::Invalid { path: loaded.path.clone(), issues })
        }
    }
}

/// Per trigger: events, bones moved, time spent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriggerSummary {
    /// Phase name.
    pub name: &'static str,
    /// Events handled (block events, projectile hits, explosions, impacts, destructions).
    pub events: u64,
    /// Bone writes.
    pub bones_moved: u64,
    /// Wall time spent in the phase.
    pub time: Duration,
}

/// What a run produced.
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    /// Ticks run.
    pub ticks: u64,
    /// `(tick, hash)` recorded.
    pub hashes: Vec<(u64, u64)>,
    /// Golden pair of the final state.
    pub final_digest: (u64, u64),
    /// Expectations that failed, described.
    pub failures: Vec<String>,
    /// For a failed hash expectation, the first tick whose hash differed.
    pub first_divergent_tick: Option<u64>,
    /// One row per phase.
    pub summary: Vec<TriggerSummary>,
    /// Largest bone offset at the end, metres.
    pub largest_offset_m: f32,
    /// Wall time of the ticks.
    pub elapsed: Duration,
    /// Events dropped at a runtime cap (bodies in flight, explosions and impacts per tick,
    /// warhead detonations beyond the explosions per tick; docs/limits.md), over the run.
    pub dropped: u64,
    /// Bodies in flight despawned because their position or velocity stopped being finite.
    pub invalid: u64,
    /// Projectile warheads detonated (on a hit or at their fuse), over the run.
    pub detonations: u64,
    /// What the run would cost to send to clients (`crate::wire`); its measuring time is
    /// left out of [`Self::elapsed`].
    pub wire: crate::wire::WireTotals,
}

impl RunReport {
    /// Ticks per second of wall time.
    pub fn ticks_per_second(&self) -> f64 {
        self.ticks as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// The phase names, in schedule order.
pub const PHASES: [&str; 7] =
    ["events", "projectiles", "explosions", "impacts", "destruction", "constraints", "advance"];

/// Wall time per phase, stamped by systems placed between the phases (app side: the
/// simulation crates never read a clock).
#[derive(Resource, Default)]
pub struct PhaseClock {
    last: Option<Instant>,
    /// Wall time spent per phase since the clock was added.
    pub spent: [Duration; 7],
}

fn stamp<const PHASE: usize>(mut clock: ResMut<PhaseClock>) {
    let now = Instant::now();
    if PHASE > 0
        && let Some(last) = clock.last
    {
        clock.spent[PHASE - 1] += now - last;
    }
    clock.last = Some(now);
}

/// Adds a [`PhaseClock`] to `sim`: wall time per phase (never part of the state hash).
pub fn add_phase_clock(sim: &mut Simulation) {
    use TickSystems as T;
    sim.world.init_resource::<PhaseClock>();
    let sets = T::ORDER;
    sim.schedule.add_systems(stamp::<0>.before(sets[0]));
    sim.schedule.add_systems(stamp::<1>.after(sets[0]).before(sets[1]));
    sim.schedule.add_systems(stamp::<2>.after(sets[1]).before(sets[2]));
    sim.schedule.add_systems(stamp::<3>.after(sets[2]).before(sets[3]));
    sim.schedule.add_systems(stamp::<4>.after(sets[3]).before(sets[4]));
    sim.schedule.add_systems(stamp::<5>.after(sets[4]).before(sets[5]));
    sim.schedule.add_systems(stamp::<6>.after(sets[5]).before(sets[6]));
    sim.schedule.add_systems(stamp::<7>.after(sets[6]));
}

/// What the last tick did, per phase ([`PHASES`] order): (events handled, bone writes).
pub fn tick_counts(w: &World) -> [(u64, u64); 7] {
    let mut counts = [(0u64, 0u64); 7];
    let ev = w.resource::<EventStats>();
    counts[0].0 += ev.applied;
    counts[0].1 += ev.repaired_bones;
    let p = w.resource::<ProjectileStats>();
    counts[1].0 += p.hits;
    counts[1].1 += p.bones_moved;
    let x = w.resource::<ExplosionStats>();
    counts[2].0 += x.explosions;
    counts[2].1 += x.bones_moved;
    let i = w.resource::<ImpactStats>();
    counts[3].0 += i.cosmetic + i.damaging;
    counts[3].1 += i.bones_moved;
    let d = &w.resource::<DestructionLog>().0;
    counts[4].0 += d.len() as u64;
    counts[4].1 +=
        d.iter().map(|r| (r.pattern_bone_writes + r.random_bone_writes) as u64).sum::<u64>();
    let c = w.resource::<ConstraintStats>();
    counts[5].0 += c.gaps.pairs_fixed + c.gaps.pairs_zeroed;
    counts
}

/// Runs a loaded scenario.
pub fn run_scenario(
    loaded: &LoadedScenario,
    opts: &RunOptions,
) -> Result<RunReport, ScenarioError> {
    let never = AtomicBool::new(false);
    Ok(run_scenario_until(loaded, opts, &never)?.expect("never stopped"))
}

/// Runs `ticks` ticks of `built` (as [`BuiltScenario::run`]), checking `stop` before each:
/// `false` if it was set and the run stopped at a tick boundary.
pub fn run_until(
    built: &mut BuiltScenario,
    ticks: u64,
    stop: &AtomicBool,
    mut each: impl FnMut(u64, &mut Simulation),
) -> bool {
    for t in 0..ticks {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        built.run_range(t, t + 1, &mut each);
    }
    true
}

/// [`run_scenario`], stopping at the next tick boundary once `stop` is set: `None` then (a
/// run cut short reports nothing).
pub fn run_scenario_until(
    loaded: &LoadedScenario,
    opts: &RunOptions,
    stop: &AtomicBool,
) -> Result<Option<RunReport>, ScenarioError> {
    opts.validate(loaded)?;
    let mut built = build_simulation(loaded, opts.seed)?;
    add_phase_clock(&mut built.sim);
    let mut wire = crate::wire::WireMeasurer::new(&mut built.sim);
    // The timeline again, for the measurer (the run consumes it tick by tick).
    let given = built.timeline.clone();
    let mut next_given = 0;
    let s = &loaded.scenario;
    let ticks = opts.ticks.unwrap_or(s.ticks);
    let expected: Vec<(u64, u64)> = s
        .expect
        .iter()
        .filter_map(|x| match x {
            Expectation::Hash { tick, hash } => parse_hash(hash).map(|h| (*tick, h)),
            _ => None,
        })
        .collect();
    // The ticks whose hash an expectation checks, for a lookup per tick whatever their number.
    let expected_ticks: std::collections::BTreeSet<u64> = expected.iter().map(|e| e.0).collect();
    let mut report = RunReport { ticks, ..Default::default() };
    let mut counts = [(0u64, 0u64); 7];
    if expected_ticks.contains(&0) || opts.hash_every.is_some() {
        report.hashes.push((0, built.sim.state_hash()));
    }
    let start = Instant::now();
    let (mut dropped, mut invalid, mut detonations) = (0u64, 0u64, 0u64);
    let finished = run_until(&mut built, ticks, stop, |tick, sim| {
        let w = &sim.world;
        dropped += w.resource::<EventStats>().dropped
            + w.resource::<ExplosionStats>().dropped
            + w.resource::<ImpactStats>().dropped
            + w.resource::<ProjectileStats>().dropped;
        detonations += w.resource::<ProjectileStats>().detonations;
        invalid += w.resource::<ProjectileStats>().invalid + w.resource::<ImpactStats>().invalid;
        for (c, t) in counts.iter_mut().zip(tick_counts(&sim.world)) {
            c.0 += t.0;
            c.1 += t.1;
        }
        let from = next_given;
        while next_given < given.len() && given[next_given].0 < tick {
            next_given += 1;
        }
        let events: Vec<SimEvent> =
            given[from..next_given].iter().map(|(_, e)| e.clone()).collect();
        wire.after_tick(sim, tick, &events);
        let every = opts.hash_every.is_some_and(|n| n > 0 && tick % n == 0);
        if every || expected_ticks.contains(&tick) {
            report.hashes.push((tick, sim.state_hash()));
        }
    });
    if !finished {
        return Ok(None);
    }
    // The wire measurer works between ticks: its time is not the simulation's.
    report.elapsed = start.elapsed().saturating_sub(wire.totals.time);
    report.wire = wire.totals;
    (report.dropped, report.invalid, report.detonations) = (dropped, invalid, detonations);
    let sim = &mut built.sim;
    report.final_digest = state_digest(&mut sim.world);
    let spent = sim.world.resource::<PhaseClock>().spent;
    report.summary = PHASES
        .iter()
        .zip(counts)
        .zip(spent)
        .map(|((name, (events, bones_moved)), time)| TriggerSummary {
            name,
            events,
            bones_moved,
            time,
        })
        .collect();
    let grids: Vec<(GridId, Entity)> = {
        let mut q = sim.world.query::<(Entity, &GridId)>();
        let mut v: Vec<_> = q.iter(&sim.world).map(|(e, id)| (*id, e)).collect();
        v.sort();
        v
    };
    report.largest_offset_m = grids
        .iter()
        .flat_map(|(_, e)| {
            sim.bones(*e).iter_nonzero().map(|(_, v)| v.length()).collect::<Vec<_>>()
        })
        .fold(0.0, f32::max);
    // Expectations.
    for (tick, want) in &expected {
        if let Some(got) = hash_after(&report.hashes, *tick)
            && got != *want
        {
            report
                .failures
                .push(format!("hash after tick {tick}: expected {want:#018x}, got {got:#018x}"));
            report.first_divergent_tick =
                Some(report.first_divergent_tick.map_or(*tick, |t: u64| t.min(*tick)));
        }
    }
    let grid_of = |id: u32| grids.iter().find(|(g, _)| g.0 == id).map(|(_, e)| *e);
    for x in &s.expect {
        match x {
            Expectation::Hash { .. } => {}
            Expectation::BoneMovedAtLeast { grid, bone, metres } => {
                let b = IVec3::new(bone.0, bone.1, bone.2);
                let got = grid_of(*grid).map(|e| sim.bones(e).get(b).length()).unwrap_or(0.0);
                if got < *metres {
                    report.failures.push(format!("bone {bone:?} of grid {grid} moved {got:.4} m, expected at least {metres} m"));
                }
            }
            Expectation::BonePushedBy { grid, bone, trigger, metres } => {
                let b = IVec3::new(bone.0, bone.1, bone.2);
                let got = grid_of(*grid)
                    .map(|e| sim.bones(e).cause(b).moved_m[trigger.lane()])
                    .unwrap_or(0.0);
                if got < *metres {
                    report.failures.push(format!(
                        "bone {bone:?} of grid {grid} was pushed {got:.4} m by {trigger:?}, \
                         expected at least {metres} m"
                    ));
                }
            }
            Expectation::BoneAtRest { grid, bone } => {
                let b = IVec3::new(bone.0, bone.1, bone.2);
                let got = grid_of(*grid).map(|e| sim.bones(e).get(b).length()).unwrap_or(0.0);
                if got > 1e-6 {
                    report.failures.push(format!(
                        "bone {bone:?} of grid {grid} is {got:.4} m off rest, expected at rest"
                    ));
                }
            }
            Expectation::BlockGone { grid, cell } => {
                let c = IVec3::new(cell.0, cell.1, cell.2);
                if grid_of(*grid).is_some_and(|e| sim.grid(e).is_occupied(c)) {
                    report
                        .failures
                        .push(format!("a block still covers cell {cell:?} of grid {grid}"));
                }
            }
            Expectation::BlockPresent { grid, cell } => {
                let c = IVec3::new(cell.0, cell.1, cell.2);
                if !grid_of(*grid).is_some_and(|e| sim.grid(e).is_occupied(c)) {
                    report.failures.push(format!("no block covers cell {cell:?} of grid {grid}"));
                }
            }
        }
    }
    Ok(Some(report))
}

/// The hash recorded after `tick` (the hashes are in tick order).
fn hash_after(hashes: &[(u64, u64)], tick: u64) -> Option<u64> {
    hashes.binary_search_by_key(&tick, |(t, _)| *t).ok().map(|i| hashes[i].1)
}

/// Every non-zero bone of every grid, as JSON.
pub fn dump_bones_json(
    loaded: &LoadedScenario,
    opts: &RunOptions,
) -> Result<String, ScenarioError> {
    opts.validate(loaded)?;
    let mut built = build_simulation(loaded, opts.seed)?;
    built.run(opts.ticks.unwrap_or(loaded.scenario.ticks), |_, _| {});
    let sim = &mut built.sim;
    let mut grids: Vec<(GridId, Entity)> =
        sim.world.query::<(Entity, &GridId)>().iter(&sim.world).map(|(e, id)| (*id, e)).collect();
    grids.sort();
    let mut out = Vec::new();
    for (id, e) in grids {
        for (b, v) in sim.bones(e).iter_nonzero() {
            out.push(serde_json::json!({ "grid": id.0, "bone": [b.x, b.y, b.z], "offset_m": [v.x, v.y, v.z] }));
        }
    }
    Ok(serde_json::to_string_pretty(
        &serde_json::json!({ "scenario": loaded.scenario.name, "bones": out }),
    )
    .expect("json"))
}

/// The human summary of a run.
pub fn format_report(loaded: &LoadedScenario, r: &RunReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} ticks in {:.3} s ({:.0} ticks/s); final state {:#018x} ({} bytes)",
        loaded.scenario.name,
        r.ticks,
        r.elapsed.as_secs_f64(),
        r.ticks_per_second(),
        r.final_digest.1,
        r.final_digest.0
    );
    let _ = writeln!(
        out,
        "  {:<12} {:>9} {:>12} {:>10}",
        "phase", "events", "bones moved", "time (ms)"
    );
    for t in &r.summary {
        let _ = writeln!(
            out,
            "  {:<12} {:>9} {:>12} {:>10.3}",
            t.name,
            t.events,
            t.bones_moved,
            t.time.as_secs_f64() * 1e3
        );
    }
    let _ = writeln!(out, "  largest bone offset: {:.4} m", r.largest_offset_m);
    for line in r.wire.lines() {
        let _ = writeln!(out, "{line}");
    }
    if r.detonations > 0 {
        let _ = writeln!(out, "  warheads detonated: {}", r.detonations);
    }
    if r.dropped > 0 {
        let _ = writeln!(
            out,
            "  warning: {} event(s) dropped at the caps on work per tick (docs/limits.md, \
             Runtime caps)",
            r.dropped
        );
    }
    if r.invalid > 0 {
        let _ = writeln!(
            out,
            "  warning: {} body/bodies in flight despawned: position or velocity not finite",
            r.invalid
        );
    }
    for (t, h) in &r.hashes {
        let _ = writeln!(out, "  hash after tick {t:>6}: {h:#018x}");
    }
    for f in &r.failures {
        let _ = writeln!(out, "  FAILED: {f}");
    }
    out
}

/// Per-bone statistics of a seed sweep.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BoneSpread {
    /// Grid id.
    pub grid: u32,
    /// Lattice index.
    pub bone: [i32; 3],
    /// Mean offset over the seeds, metres.
    pub mean_m: [f32; 3],
    /// Length of the mean offset.
    pub mean_len_m: f32,
    /// Spread: root mean square distance of the offsets from their mean, metres.
    pub spread_m: f32,
}

/// The seeds a sweep of `seeds` runs from the scenario's own: `seeds` in
/// `1..=MAX_SWEEP_SEEDS`, and the last one (`first + seeds − 1`) within `u64`. An input error
/// naming the scenario (and the `seed` or `--seeds` at fault) otherwise.
pub fn sweep_seeds(
    loaded: &LoadedScenario,
    seeds: u64,
) -> Result<std::ops::RangeInclusive<u64>, ScenarioError> {
    let first = loaded.scenario.seed;
    let bad = |path: &str, message: String| ScenarioError::Invalid {
        path: loaded.path.clone(),
        issues: vec![FieldIssue { path: path.into(), message }],
    };
    if !(1..=MAX_SWEEP_SEEDS).contains(&seeds) {
        return Err(bad("--seeds", format!("{seeds} must be in 1..={MAX_SWEEP_SEEDS}")));
    }
    match first.checked_add(seeds - 1) {
        Some(last) => Ok(first..=last),
        None => Err(bad(
            "seed",
            format!(
                "{first} and the {} seeds after it go past the largest seed, {}",
                seeds - 1,
                u64::MAX
            ),
        )),
    }
}

/// Runs the scenario under `seeds` consecutive seeds from its own and reports, for every bone
/// that moved in any run, the mean and spread of its final offset: what the random pass adds.
pub fn sweep(loaded: &LoadedScenario, seeds: u64) -> Result<Vec<BoneSpread>, ScenarioError> {
    sweep_with_progress(loaded, seeds, |_| {})
}

/// [`sweep`], calling `done(runs)` after each run. Memory is one accumulator per bone that
/// moved, whatever the number of seeds (at most [`MAX_SWEEP_SEEDS`], see [`sweep_seeds`]).
/// On one thread; `crate::batch::sweep::run_sweep` runs the seeds on several, or a shard of
/// them, with the same statistics.
pub fn sweep_with_progress(
    loaded: &LoadedScenario,
    seeds: u64,
    done: impl FnMut(u64) + Send,
) -> Result<Vec<BoneSpread>, ScenarioError> {
    use crate::batch::{Shard, Workers, sweep::run_sweep};
    let never = AtomicBool::new(false);
    let run = run_sweep(loaded, seeds, Shard::WHOLE, &Workers::serial(), &never, done)?;
    Ok(run.spreads())
}

/// How often goldens record the state hash: every tick for short runs, about 20 times a run
/// for long ones (hashing a large state every tick would dominate the run).
pub fn golden_hash_interval(ticks: u64) -> u64 {
    (ticks / 20).max(1)
}

/// Compares the run's per-tick hashes with `golden/NAME.seedN.golden` beside the scenario, if
/// there is one, and records a failure naming the first tick that differs.
pub fn check_golden_ticks(scenario: &std::path::Path, seed: u64, report: &mut RunReport) {
    let Some(stem) = scenario.file_stem() else { return };
    let path = scenario
        .parent()
        .unwrap_or(std::path::Path::new("."))
        .join("golden")
        .join(format!("{}.seed{seed}.golden", stem.to_string_lossy()));
    if std::fs::symlink_metadata(&path).is_err() {
        return;
    }
    let text = match read_text_file(&path, MAX_FILE_BYTES) {
        Ok(t) => t,
        Err(e) => {
            report.failures.push(format!("golden: {e}"));
            return;
        }
    };
    for line in text.lines().skip(1) {
        let mut parts = line.split_whitespace();
        let (Some("tick"), Some(t), Some(h)) = (parts.next(), parts.next(), parts.next()) else {
            continue;
        };
        let (Ok(t), Some(want)) = (t.parse::<u64>(), parse_hash(h)) else { continue };
        if let Some(got) = hash_after(&report.hashes, t)
            && got != want
        {
            report.failures.push(format!(
                "hash after tick {t}: golden {want:#018x}, got {got:#018x} ({})",
                path.display()
            ));
            report.first_divergent_tick =
                Some(report.first_divergent_tick.map_or(t, |f: u64| f.min(t)));
            return;
        }
    }
}
