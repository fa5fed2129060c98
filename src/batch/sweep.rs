//! `dentlab sweep`: one scenario under many seeds, on every core, optionally one shard of the
//! seed range; the per-bone statistics of the final offsets, as text and as JSON.
//!
//! Each seed's run is independent: the workers run them and add the final offsets of the
//! bones that moved into their own exact sums ([`super::exact`]), added together at the end;
//! so the statistics do not depend on which thread ran what, nor on how the seeds were split
//! into shards.

use super::exact::{SumF32, SumSquaresF32};
use super::{EXIT_INTERRUPTED, RESULT_VERSION, Shard, Workers};
use crate::runner::{BoneSpread, run_until, sweep_seeds};
use crate::scenario::{BuiltScenario, LoadedScenario, ScenarioError, build_simulation};
use bevy_ecs::prelude::Entity;
use dentlab_systems::prelude::GridId;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What makes two sweeps the same run: shards of one sweep agree on all of it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepIdentity {
    /// The scenario's name.
    pub name: String,
    /// The scenario file, as given.
    pub path: String,
    /// A hash of the scenario and its resolved configuration (`0x…`): the same file on
    /// every machine.
    pub inputs_hash: String,
    /// The first seed (the scenario's own).
    pub first_seed: u64,
    /// Seeds in the whole sweep (all shards).
    pub seeds: u64,
    /// Ticks of each run.
    pub ticks: u64,
}

/// The sums over the runs of one bone's final offset: exact, so they add in any order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoneSums {
    /// Σ offset, per axis, metres.
    pub sum_m: [SumF32; 3],
    /// Σ |offset|², square metres.
    pub sum_squares_m2: SumSquaresF32,
}

impl BoneSums {
    /// Adds one run's offset.
    pub fn add(&mut self, v: [f32; 3]) {
        for (s, c) in self.sum_m.iter_mut().zip(v) {
            s.add_f32(c);
            self.sum_squares_m2.add_square(c);
        }
    }

    /// Adds another shard's sums, or `None` past their range (sums read from a file).
    pub fn checked_add(&self, o: &Self) -> Option<Self> {
        Some(Self {
            sum_m: [
                self.sum_m[0].checked_add(&o.sum_m[0])?,
                self.sum_m[1].checked_add(&o.sum_m[1])?,
                self.sum_m[2].checked_add(&o.sum_m[2])?,
            ],
            sum_squares_m2: self.sum_squares_m2.checked_add(&o.sum_squares_m2)?,
        })
    }

    /// The mean and spread over `runs` runs (a run where the bone stayed at rest added 0).
    pub fn spread(&self, grid: u32, bone: [i32; 3], runs: u64) -> BoneSpread {
        let n = runs.max(1) as f64;
        let mean = self.sum_m.map(|s| s.to_f64() / n);
        let mean_sq: f64 = mean.iter().map(|c| c * c).sum();
        // E|x − mean|² = E|x|² − |mean|².
        let var = (self.sum_squares_m2.to_f64() / n - mean_sq).max(0.0);
        BoneSpread {
            grid,
            bone,
            mean_m: mean.map(|c| c as f32),
            mean_len_m: mean_sq.sqrt() as f32,
            spread_m: var.sqrt() as f32,
        }
    }
}

/// A sweep's results: one run's, one shard's, or the shards' merged.
#[derive(Clone, Debug)]
pub struct SweepRun {
    /// Which sweep.
    pub identity: SweepIdentity,
    /// Which part of its seeds ([`Shard::WHOLE`] for all).
    pub shard: Shard,
    /// Runs done.
    pub runs: u64,
    /// Stopped before all of the shard's runs were done.
    pub partial: bool,
    /// Per bone that moved in any run (grid id, lattice index), in that order.
    pub bones: BTreeMap<(u32, [i32; 3]), BoneSums>,
    /// Wall time of the runs (for merged shards: their times added).
    pub elapsed: Duration,
}

impl SweepRun {
    /// The runs this shard holds (all the seeds for the whole sweep).
    pub fn expected_runs(&self) -> u64 {
        self.shard.len_of(self.identity.seeds)
    }

    /// Per bone, the mean and spread of its final offset over the runs done.
    pub fn spreads(&self) -> Vec<BoneSpread> {
        self.bones.iter().map(|(&(g, b), s)| s.spread(g, b, self.runs)).collect()
    }

    /// The exit status: 0, or [`EXIT_INTERRUPTED`] for a partial run.
    pub fn exit_code(&self) -> u8 {
        if self.partial { EXIT_INTERRUPTED } else { 0 }
    }

    /// The report: a header, and the `top` bones of largest spread.
    pub fn report(&self, top: usize) -> String {
        let id = &self.identity;
        let stats = self.spreads();
        let mut out = String::new();
        let runs = if self.shard.is_whole() && !self.partial {
            format!("{} seeds from {}", id.seeds, id.first_seed)
        } else if self.shard.is_whole() {
            format!("{} of {} seeds from {}", self.runs, id.seeds, id.first_seed)
        } else {
            format!(
                "{} of {} seeds from {} (shard {})",
                self.runs, id.seeds, id.first_seed, self.shard
            )
        };
        let _ = writeln!(out, "{}: {runs}, {} bones moved", id.name, stats.len());
        if self.partial {
            let _ = writeln!(
                out,
                "  PARTIAL: stopped after {} of {} runs; the statistics are over those runs",
                self.runs,
                self.expected_runs()
            );
        }
        let mut rows: Vec<_> = stats.iter().collect();
        rows.sort_by(|a, b| b.spread_m.total_cmp(&a.spread_m).then(a.bone.cmp(&b.bone)));
        let _ =
            writeln!(out, "  {:>4} {:>16} {:>10} {:>10}", "grid", "bone", "mean (m)", "spread (m)");
        for r in rows.iter().take(top) {
            let _ = writeln!(
                out,
                "  {:>4} {:>16} {:>10.4} {:>10.4}",
                r.grid,
                format!("{:?}", r.bone),
                r.mean_len_m,
                r.spread_m
            );
        }
        out
    }

    /// The result file (`--json`): the statistics, the exact sums that merge shards, and
    /// what identifies the run; the wall time under `timing`.
    pub fn to_json(&self) -> String {
        let finite = |v: f32| v.is_finite().then_some(v);
        let bones = self
            .bones
            .iter()
            .map(|(&(grid, bone), s)| {
                let st = s.spread(grid, bone, self.runs);
                BoneJson {
                    grid,
                    bone,
                    mean_m: st.mean_m.map(finite),
                    mean_len_m: finite(st.mean_len_m),
                    spread_m: finite(st.spread_m),
                    sum_m: s.sum_m.map(|x| x.to_hex()),
                    sum_squares_m2: s.sum_squares_m2.to_hex(),
                }
            })
            .collect();
        let file = SweepFile {
            command: "sweep".into(),
            version: RESULT_VERSION,
            scenario: self.identity.clone(),
            shard: self.shard,
            runs: self.runs,
            partial: self.partial,
            bones,
            timing: SweepTiming { elapsed_s: self.elapsed.as_secs_f64() },
        };
        serde_json::to_string_pretty(&file).expect("json") + "\n"
    }
}

/// A sweep's result file.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SweepFile {
    pub(crate) command: String,
    pub(crate) version: u32,
    pub(crate) scenario: SweepIdentity,
    pub(crate) shard: Shard,
    pub(crate) runs: u64,
    pub(crate) partial: bool,
    pub(crate) bones: Vec<BoneJson>,
    pub(crate) timing: SweepTiming,
}

/// One bone of a sweep's result file (statistics not finite are `null`).
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BoneJson {
    pub(crate) grid: u32,
    pub(crate) bone: [i32; 3],
    pub(crate) mean_m: [Option<f32>; 3],
    pub(crate) mean_len_m: Option<f32>,
    pub(crate) spread_m: Option<f32>,
    pub(crate) sum_m: [String; 3],
    pub(crate) sum_squares_m2: String,
}

/// The timing figures of a sweep's result file.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SweepTiming {
    pub(crate) elapsed_s: f64,
}

/// What identifies a sweep of `seeds` seeds of `loaded` ([`sweep_seeds`] checks them).
///
/// # Errors
/// `seeds` out of range, or past the largest seed.
pub fn identity(loaded: &LoadedScenario, seeds: u64) -> Result<SweepIdentity, ScenarioError> {
    let range = sweep_seeds(loaded, seeds)?;
    let inputs = ron::to_string(&(&loaded.scenario, &loaded.config))
        .unwrap_or_else(|_| format!("{:?}{:?}", loaded.scenario, loaded.config));
    Ok(SweepIdentity {
        name: loaded.scenario.name.clone(),
        path: loaded.path.display().to_string(),
        inputs_hash: format!("{:#018x}", xxhash_rust::xxh3::xxh3_64(inputs.as_bytes())),
        first_seed: *range.start(),
        seeds,
        ticks: loaded.scenario.ticks,
    })
}

/// Per bone that moved (grid id, lattice index), its sums.
type Sums = BTreeMap<(u32, [i32; 3]), BoneSums>;

enum SeedRun {
    Done,
    /// Stopped, or not started after a stop or an error.
    NotRun,
    Failed(ScenarioError),
}

/// Runs `shard`'s seeds of a sweep of `seeds` from the scenario's own on `workers`, calling
/// `done(runs)` after each run (one call at a time, in order); once `stop` is set the runs in
/// progress stop at their next tick and the result is partial. Memory is, per thread, one
/// [`BoneSums`] per bone that moved, whatever the number of seeds, and up to two simulations.
///
/// # Errors
/// `seeds` out of range ([`sweep_seeds`]), or a run that cannot be built (the first, in seed
/// order; no run is started after it).
pub fn run_sweep(
    loaded: &LoadedScenario,
    seeds: u64,
    shard: Shard,
    workers: &Workers,
    stop: &AtomicBool,
    mut done: impl FnMut(u64) + Send,
) -> Result<SweepRun, ScenarioError> {
    let identity = identity(loaded, seeds)?;
    let first = identity.first_seed;
    let ticks = loaded.scenario.ticks;
    let total = shard.len_of(seeds);
    let start = Instant::now();
    let failed = AtomicBool::new(false);
    // The sums each thread adds its runs into (one set per thread at work), added together
    // at the end, each with the thread's last simulation.
    let spare: Mutex<Vec<(Sums, Option<BuiltScenario>)>> = Mutex::new(Vec::new());
    let work = |i: usize| {
        if stop.load(Ordering::Relaxed) || failed.load(Ordering::Relaxed) {
            return SeedRun::NotRun;
        }
        // The i-th seed of the shard: index − 1 + i · count from the first (within the
        // range `sweep_seeds` checked, so no overflow).
        let k = shard.index - 1 + i as u64 * shard.count;
        // This thread's sums, and the simulation of its last run, dropped only once the
        // next one is built: the allocator reuses its memory rather than returning it and
        // taking it again (a tenth of a small run's time).
        let (mut sums, last) =
            spare.lock().unwrap_or_else(|e| e.into_inner()).pop().unwrap_or_default();
        let built = build_simulation(loaded, Some(first + k));
        drop(last);
        let give_back = |slot| spare.lock().unwrap_or_else(|e| e.into_inner()).push(slot);
        let mut built = match built {
            Ok(b) => b,
            Err(e) => {
                failed.store(true, Ordering::Relaxed);
                give_back((sums, None));
                return SeedRun::Failed(e);
            }
        };
        if !run_until(&mut built, ticks, stop, |_, _| {}) {
            give_back((sums, None));
            return SeedRun::NotRun;
        }
        let sim = &mut built.sim;
        let grids: Vec<(GridId, Entity)> = sim
            .world
            .query::<(Entity, &GridId)>()
            .iter(&sim.world)
            .map(|(e, id)| (*id, e))
            .collect();
        // Added on this thread, into sums no other thread is adding to: exact, so which
        // thread adds which run does not matter.
        for (id, e) in grids {
            for (b, v) in sim.bones(e).iter_nonzero() {
                sums.entry((id.0, b.to_array())).or_default().add(v.into());
            }
        }
        give_back((sums, Some(built)));
        SeedRun::Done
    };
    let mut run = SweepRun {
        identity,
        shard,
        runs: 0,
        partial: false,
        bones: BTreeMap::new(),
        elapsed: Duration::ZERO,
    };
    let mut error = None;
    let n = usize::try_from(total).unwrap_or(usize::MAX);
    workers.for_each_in_order(n, work, |_, r| match r {
        SeedRun::Done => {
            run.runs += 1;
            done(run.runs);
        }
        SeedRun::NotRun => {}
        SeedRun::Failed(e) => {
            error.get_or_insert(e);
        }
    });
    if let Some(e) = error {
        return Err(e);
    }
    for (sums, _) in spare.into_inner().unwrap_or_else(|e| e.into_inner()) {
        if run.bones.is_empty() {
            run.bones = sums;
            continue;
        }
        for (key, s) in sums {
            let slot = run.bones.entry(key).or_default();
            // At most 2²⁰ runs of f32 offsets: far inside the sums' range.
            *slot = slot.checked_add(&s).expect("runs stay inside the sums' range");
        }
    }
    run.partial = run.runs < total;
    run.elapsed = start.elapsed();
    Ok(run)
}
