//! `dentlab verify`: the expectations (and goldens) of many scenarios, on every core,
//! optionally one shard of the sorted list; a line per scenario in list order, the totals,
//! and the results as JSON.

use super::{EXIT_INTERRUPTED, RESULT_VERSION, Shard, Workers};
use crate::runner::{RunOptions, check_golden_ticks, run_scenario_until};
use crate::scenario::load_scenario;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// One scenario's result.
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyEntry {
    /// Its place in the whole sorted list (0-based).
    pub index: u64,
    /// The file, as found.
    pub path: String,
    /// Why it could not be run, for an invalid scenario.
    pub invalid: Option<String>,
    /// The expectations (and golden hashes) that failed, described.
    pub failures: Vec<String>,
    /// For a hash that differed, the first tick it did.
    pub first_divergent_tick: Option<u64>,
    /// Ticks run (0 for an invalid scenario).
    pub ticks: u64,
    /// `(bytes, hash)` of the final state (none for an invalid scenario).
    pub final_digest: Option<(u64, u64)>,
    /// Wall time of the ticks, seconds (a timing figure).
    pub elapsed_s: f64,
    /// Ticks per second of wall time (a timing figure).
    pub ticks_per_second: f64,
}

impl VerifyEntry {
    /// Whether it ran and every expectation held.
    pub fn ok(&self) -> bool {
        self.invalid.is_none() && self.failures.is_empty()
    }

    /// `passed`, `failed` or `invalid`.
    pub fn outcome(&self) -> &'static str {
        match (&self.invalid, self.failures.is_empty()) {
            (Some(_), _) => "invalid",
            (None, false) => "failed",
            (None, true) => "passed",
        }
    }

    /// Its line of the report (`ok`, `FAIL` with each failure below, or `INVALID`).
    pub fn line(&self) -> String {
        if let Some(e) = &self.invalid {
            return format!("INVALID {e}");
        }
        if !self.failures.is_empty() {
            let first = self
                .first_divergent_tick
                .map(|t| format!(" (first divergent tick: {t})"))
                .unwrap_or_default();
            let details: Vec<String> =
                self.failures.iter().map(|x| format!("\n          {x}")).collect();
            return format!("FAIL    {}{first}{}", self.path, details.concat());
        }
        format!(
            "ok      {} ({} ticks, {:.0} ticks/s)",
            self.path, self.ticks, self.ticks_per_second
        )
    }
}

/// A verify's results: one run's, one shard's, or the shards' merged.
#[derive(Clone, Debug)]
pub struct VerifyRun {
    /// Scenarios in the whole sorted list (all shards).
    pub scenarios: u64,
    /// A hash of the whole list's paths, in order: shards of one run agree on it.
    pub list_hash: u64,
    /// Which part of the list ([`Shard::WHOLE`] for all).
    pub shard: Shard,
    /// Stopped before all of the shard's scenarios were run.
    pub partial: bool,
    /// The scenarios run, in list order.
    pub entries: Vec<VerifyEntry>,
    /// Wall time (for merged shards: their times added).
    pub elapsed: Duration,
}

/// The counts of a report: (passed, failed, invalid).
pub(crate) fn counts(entries: &[VerifyEntry]) -> (u64, u64, u64) {
    let mut c = (0, 0, 0);
    for e in entries {
        match e.outcome() {
            "passed" => c.0 += 1,
            "failed" => c.1 += 1,
            _ => c.2 += 1,
        }
    }
    c
}

/// The hash of a sorted scenario list that shards of one run share.
pub fn list_hash(files: &[PathBuf]) -> u64 {
    let mut text = String::new();
    for f in files {
        text.push_str(&f.display().to_string());
        text.push('\n');
    }
    xxhash_rust::xxh3::xxh3_64(text.as_bytes())
}

impl VerifyRun {
    /// The scenarios this shard holds (all of them for the whole run).
    pub fn expected(&self) -> u64 {
        self.shard.len_of(self.scenarios)
    }

    /// The lines after the scenarios': the shard, whether partial, the totals.
    pub fn totals_text(&self) -> String {
        let mut out = String::new();
        let done = self.entries.len() as u64;
        if !self.shard.is_whole() {
            let _ = writeln!(
                out,
                "shard {}: {} of {} scenarios",
                self.shard,
                self.expected(),
                self.scenarios
            );
        }
        if self.partial {
            let _ = writeln!(
                out,
                "PARTIAL: stopped after {done} of {} scenarios; the totals are over those",
                self.expected()
            );
        }
        let (p, f, i) = counts(&self.entries);
        let _ = writeln!(out, "{p} passed, {f} failed, {i} invalid");
        out
    }

    /// The whole report: each scenario's line, then [`Self::totals_text`].
    pub fn report(&self) -> String {
        let mut out = String::new();
        for e in &self.entries {
            let _ = writeln!(out, "{}", e.line());
        }
        out + &self.totals_text()
    }

    /// The exit status: [`EXIT_INTERRUPTED`] if partial, else 2 with an invalid scenario, 1
    /// with a failed one, 0.
    pub fn exit_code(&self) -> u8 {
        let (_, f, i) = counts(&self.entries);
        if self.partial {
            EXIT_INTERRUPTED
        } else if i > 0 {
            2
        } else if f > 0 {
            1
        } else {
            0
        }
    }

    /// The result file (`--json`): each scenario (path, ok, failures, ticks, final hash), the
    /// totals and what identifies the run; the timing figures under `timing`.
    pub fn to_json(&self) -> String {
        let results = self
            .entries
            .iter()
            .map(|e| EntryJson {
                index: e.index,
                path: e.path.clone(),
                ok: e.ok(),
                outcome: e.outcome().into(),
                error: e.invalid.clone(),
                failures: e.failures.clone(),
                first_divergent_tick: e.first_divergent_tick,
                ticks: e.ticks,
                final_hash: e.final_digest.map(|d| format!("{:#018x}", d.1)),
                final_state_bytes: e.final_digest.map(|d| d.0),
                timing: EntryTiming {
                    elapsed_s: e.elapsed_s,
                    ticks_per_second: e.ticks_per_second,
                },
            })
            .collect();
        let (passed, failed, invalid) = counts(&self.entries);
        let file = VerifyFile {
            command: "verify".into(),
            version: RESULT_VERSION,
            scenarios: self.scenarios,
            list_hash: format!("{:#018x}", self.list_hash),
            shard: self.shard,
            partial: self.partial,
            results,
            totals: Totals {
                to_run: self.expected(),
                done: self.entries.len() as u64,
                passed,
                failed,
                invalid,
            },
            timing: RunTiming { elapsed_s: self.elapsed.as_secs_f64() },
        };
        serde_json::to_string_pretty(&file).expect("json") + "\n"
    }
}

/// A verify's result file.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct VerifyFile {
    pub(crate) command: String,
    pub(crate) version: u32,
    pub(crate) scenarios: u64,
    pub(crate) list_hash: String,
    pub(crate) shard: Shard,
    pub(crate) partial: bool,
    pub(crate) results: Vec<EntryJson>,
    pub(crate) totals: Totals,
    pub(crate) timing: RunTiming,
}

/// One scenario of a verify's result file.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EntryJson {
    pub(crate) index: u64,
    pub(crate) path: String,
    pub(crate) ok: bool,
    pub(crate) outcome: String,
    pub(crate) error: Option<String>,
    pub(crate) failures: Vec<String>,
    pub(crate) first_divergent_tick: Option<u64>,
    pub(crate) ticks: u64,
    pub(crate) final_hash: Option<String>,
    pub(crate) final_state_bytes: Option<u64>,
    pub(crate) timing: EntryTiming,
}

/// The counts of a verify's result file.
#[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct Totals {
    pub(crate) to_run: u64,
    pub(crate) done: u64,
    pub(crate) passed: u64,
    pub(crate) failed: u64,
    pub(crate) invalid: u64,
}

/// The timing figures of one scenario.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EntryTiming {
    pub(crate) elapsed_s: f64,
    pub(crate) ticks_per_second: f64,
}

/// The timing figures of a run.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RunTiming {
    pub(crate) elapsed_s: f64,
}

/// Runs one scenario as `verify` does (a hash every tick, checked against its golden where
/// there is one); `None` if `stop` was set before it finished.
pub fn verify_one(index: u64, path: &std::path::Path, stop: &AtomicBool) -> Option<VerifyEntry> {
    let mut entry = VerifyEntry {
        index,
        path: path.display().to_string(),
        invalid: None,
        failures: Vec::new(),
        first_divergent_tick: None,
        ticks: 0,
        final_digest: None,
        elapsed_s: 0.0,
        ticks_per_second: 0.0,
    };
    let opts = RunOptions { hash_every: Some(1), ..RunOptions::default() };
    let outcome = load_scenario(path).and_then(|l| Ok((run_scenario_until(&l, &opts, stop)?, l)));
    match outcome {
        Err(e) => entry.invalid = Some(e.to_string()),
        Ok((None, _)) => return None,
        Ok((Some(mut r), l)) => {
            // With a golden beside the scenario, every tick's hash is checked too.
            check_golden_ticks(path, l.scenario.seed, &mut r);
            entry.failures = r.failures.clone();
            entry.first_divergent_tick = r.first_divergent_tick;
            entry.ticks = r.ticks;
            entry.final_digest = Some(r.final_digest);
            entry.elapsed_s = r.elapsed.as_secs_f64();
            entry.ticks_per_second = r.ticks_per_second();
        }
    }
    Some(entry)
}

/// Runs `shard`'s part of the sorted list `files` on `workers`, calling `each(entry)` for
/// every scenario in list order (one call at a time) as soon as the ones before it are done;
/// once `stop` is set the runs in progress stop at their next tick and the result is partial.
pub fn run_verify(
    files: &[PathBuf],
    shard: Shard,
    workers: &Workers,
    stop: &AtomicBool,
    mut each: impl FnMut(&VerifyEntry) + Send,
) -> VerifyRun {
    let start = Instant::now();
    let total = files.len() as u64;
    let mine: Vec<u64> = shard.items(total).collect();
    let mut entries = Vec::with_capacity(mine.len());
    workers.for_each_in_order(
        mine.len(),
        |i| {
            let k = mine[i];
            if stop.load(std::sync::atomic::Ordering::Relaxed) {
                return None;
            }
            verify_one(k, &files[k as usize], stop)
        },
        |_, entry| {
            if let Some(e) = entry {
                each(&e);
                entries.push(e);
            }
        },
    );
    VerifyRun {
        scenarios: total,
        list_hash: list_hash(files),
        shard,
        partial: (entries.len() as u64) < shard.len_of(total),
        entries,
        elapsed: start.elapsed(),
    }
}
