//! `dentlab merge`: the result files of a batch's shards (`--shard I/N --json FILE`) put back
//! together into the result one run would have given: the same report and the same JSON,
//! apart from the timing figures.
//!
//! The files must be the shards of one run, each once and each complete: the same command,
//! the same scenario list (verify) or scenario, seeds and inputs (sweep), the same shard
//! count, every index from 1 to N. Anything else is an error naming the file.

use super::exact::{SumF32, SumSquaresF32};
use super::sweep::{BoneSums, SweepFile, SweepRun};
use super::verify::{Totals, VerifyEntry, VerifyFile, VerifyRun, counts};
use super::{RESULT_VERSION, Shard};
use dentlab_components::limits::MAX_SWEEP_SEEDS;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The largest result file `merge` reads.
pub const MAX_RESULT_BYTES: u64 = 1 << 30;

/// A result file that cannot be merged, or shards that do not make one run.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
pub struct MergeError {
    /// The file at fault, where one is.
    pub path: Option<PathBuf>,
    /// What is wrong.
    pub message: String,
}

fn err(path: &Path, message: impl Into<String>) -> MergeError {
    MergeError { path: Some(path.to_path_buf()), message: message.into() }
}

/// One result file, read and checked on its own.
#[derive(Clone, Debug)]
pub enum Results {
    /// Of `dentlab verify`.
    Verify(VerifyRun),
    /// Of `dentlab sweep`.
    Sweep(SweepRun),
}

impl Results {
    fn shard(&self) -> Shard {
        match self {
            Results::Verify(v) => v.shard,
            Results::Sweep(s) => s.shard,
        }
    }

    fn command(&self) -> &'static str {
        match self {
            Results::Verify(_) => "verify",
            Results::Sweep(_) => "sweep",
        }
    }

    /// (done, to do) of a partial run.
    fn progress(&self) -> Option<(u64, u64)> {
        match self {
            Results::Verify(v) if v.partial => Some((v.entries.len() as u64, v.expected())),
            Results::Sweep(s) if s.partial => Some((s.runs, s.expected_runs())),
            _ => None,
        }
    }
}

fn hex_u64(text: &str) -> Option<u64> {
    u64::from_str_radix(text.strip_prefix("0x")?, 16).ok()
}

fn duration(path: &Path, field: &str, s: f64) -> Result<Duration, MergeError> {
    Duration::try_from_secs_f64(s)
        .map_err(|_| err(path, format!("{field}: {s} is not a duration in seconds")))
}

/// Reads one result file (`verify --json` or `sweep --json`) and checks it on its own.
///
/// # Errors
/// It cannot be read, is not a result file of this version, or does not agree with itself
/// (a result outside its shard, totals that do not match, a sum that is not one); the error
/// names the file, and the line and column or the field where there is one.
pub fn read_results(path: &Path) -> Result<Results, MergeError> {
    let bytes = crate::scenario::read_file_bytes(path, MAX_RESULT_BYTES)
        .map_err(|e| MergeError { path: None, message: e.to_string() })?;
    #[derive(serde::Deserialize)]
    struct Head {
        command: Option<String>,
        version: Option<u32>,
    }
    let json = |e: serde_json::Error| err(path, e.to_string());
    let not_results = || err(path, "not a result file of dentlab verify or sweep (--json)");
    let head: Head = serde_json::from_slice(&bytes).map_err(|e| match e.classify() {
        serde_json::error::Category::Data => not_results(),
        _ => json(e),
    })?;
    match head.version {
        Some(RESULT_VERSION) => {}
        Some(v) => {
            return Err(err(
                path,
                format!(
                    "result file version {v}; this dentlab reads version {RESULT_VERSION} \
                     (merge the files with the dentlab that wrote them)"
                ),
            ));
        }
        None => return Err(not_results()),
    }
    match head.command.as_deref() {
        Some("verify") => verify_results(path, serde_json::from_slice(&bytes).map_err(json)?),
        Some("sweep") => sweep_results(path, serde_json::from_slice(&bytes).map_err(json)?),
        _ => Err(not_results()),
    }
}

fn shard_of(path: &Path, index: u64, count: u64) -> Result<Shard, MergeError> {
    Shard::new(index, count).map_err(|e| err(path, format!("shard: {e}")))
}

fn verify_results(path: &Path, f: VerifyFile) -> Result<Results, MergeError> {
    let shard = shard_of(path, f.shard.index, f.shard.count)?;
    let list_hash = hex_u64(&f.list_hash)
        .ok_or_else(|| err(path, format!("list_hash: {:?} is not a 0x… hash", f.list_hash)))?;
    let mut entries = Vec::with_capacity(f.results.len());
    let mut last = None;
    for (j, r) in f.results.into_iter().enumerate() {
        let at = |m: String| err(path, format!("results[{j}]: {m}"));
        if r.index >= f.scenarios || !shard.holds(r.index) {
            return Err(at(format!(
                "index {} is not one of shard {shard}'s {} scenarios",
                r.index, f.scenarios
            )));
        }
        if last.is_some_and(|l| r.index <= l) {
            return Err(at(format!("index {} is out of order or repeated", r.index)));
        }
        last = Some(r.index);
        let expected = match (&r.error, r.failures.is_empty()) {
            (Some(_), true) => "invalid",
            (Some(_), false) => return Err(at("an invalid scenario with failures".into())),
            (None, false) => "failed",
            (None, true) => "passed",
        };
        if r.outcome != expected || r.ok != (expected == "passed") {
            return Err(at(format!(
                "outcome {:?} (ok: {}) does not match its error and failures ({expected})",
                r.outcome, r.ok
            )));
        }
        let final_digest = match (&r.final_hash, r.final_state_bytes) {
            (None, None) => None,
            (Some(h), Some(b)) => Some((
                b,
                hex_u64(h).ok_or_else(|| at(format!("final_hash: {h:?} is not a 0x… hash")))?,
            )),
            _ => return Err(at("final_hash and final_state_bytes go together".into())),
        };
        duration(path, &format!("results[{j}].timing.elapsed_s"), r.timing.elapsed_s)?;
        entries.push(VerifyEntry {
            index: r.index,
            path: r.path,
            invalid: r.error,
            failures: r.failures,
            first_divergent_tick: r.first_divergent_tick,
            ticks: r.ticks,
            final_digest,
            elapsed_s: r.timing.elapsed_s,
            ticks_per_second: r.timing.ticks_per_second,
        });
    }
    let run = VerifyRun {
        scenarios: f.scenarios,
        list_hash,
        shard,
        partial: f.partial,
        entries,
        elapsed: duration(path, "timing.elapsed_s", f.timing.elapsed_s)?,
    };
    let done = run.entries.len() as u64;
    if (!run.partial && done != run.expected()) || (run.partial && done >= run.expected()) {
        return Err(err(
            path,
            format!(
                "{done} results for shard {shard}'s {} scenarios, partial: {}",
                run.expected(),
                run.partial
            ),
        ));
    }
    // The totals it wrote are the ones its results give.
    let (passed, failed, invalid) = counts(&run.entries);
    let again = Totals { to_run: run.expected(), done, passed, failed, invalid };
    if f.totals != again {
        return Err(err(path, format!("totals {:?} do not match its results", f.totals)));
    }
    Ok(Results::Verify(run))
}

fn sweep_results(path: &Path, f: SweepFile) -> Result<Results, MergeError> {
    let shard = shard_of(path, f.shard.index, f.shard.count)?;
    let id = f.scenario;
    if !(1..=MAX_SWEEP_SEEDS).contains(&id.seeds) {
        return Err(err(
            path,
            format!("scenario.seeds: {} is not in 1..={MAX_SWEEP_SEEDS}", id.seeds),
        ));
    }
    if id.first_seed.checked_add(id.seeds - 1).is_none() {
        return Err(err(path, "scenario.first_seed: the seeds go past the largest seed"));
    }
    let expected = shard.len_of(id.seeds);
    if (!f.partial && f.runs != expected) || (f.partial && f.runs >= expected) {
        return Err(err(
            path,
            format!(
                "runs: {} for shard {shard}'s {expected} seeds, partial: {}",
                f.runs, f.partial
            ),
        ));
    }
    let mut bones = BTreeMap::new();
    let mut last = None;
    for (j, b) in f.bones.into_iter().enumerate() {
        let at = |m: String| err(path, format!("bones[{j}].{m}"));
        let key = (b.grid, b.bone);
        if last.is_some_and(|l| key <= l) {
            return Err(at(format!(
                "bone: grid {} bone {:?} out of order or repeated",
                b.grid, b.bone
            )));
        }
        last = Some(key);
        let mut sums = BoneSums::default();
        for (a, s) in b.sum_m.iter().enumerate() {
            sums.sum_m[a] = SumF32::parse(s).map_err(|e| at(format!("sum_m[{a}]: {e}")))?;
        }
        sums.sum_squares_m2 = SumSquaresF32::parse(&b.sum_squares_m2)
            .map_err(|e| at(format!("sum_squares_m2: {e}")))?;
        bones.insert(key, sums);
    }
    Ok(Results::Sweep(SweepRun {
        identity: id,
        shard,
        runs: f.runs,
        partial: f.partial,
        bones,
        elapsed: duration(path, "timing.elapsed_s", f.timing.elapsed_s)?,
    }))
}

/// Reads the result files of a batch's shards and merges them into the result of one run.
///
/// # Errors
/// A file that [`read_results`] refuses; files of different commands or runs, of different
/// shard counts, a shard given twice or missing, a partial shard; sums past their range.
pub fn merge_files(paths: &[PathBuf]) -> Result<Results, MergeError> {
    let Some(first_path) = paths.first() else {
        return Err(MergeError { path: None, message: "no result files to merge".into() });
    };
    let files: Vec<(&PathBuf, Results)> =
        paths.iter().map(|p| Ok((p, read_results(p)?))).collect::<Result<_, MergeError>>()?;
    let first = &files[0].1;
    let count = first.shard().count;
    let mut seen: BTreeMap<u64, &PathBuf> = BTreeMap::new();
    for (p, r) in &files {
        if r.command() != first.command() {
            return Err(err(
                p,
                format!(
                    "{} results, but {} holds {} results: merge shards of one run",
                    r.command(),
                    first_path.display(),
                    first.command()
                ),
            ));
        }
        let differs = match (first, r) {
            (Results::Verify(a), Results::Verify(b)) => {
                if a.scenarios != b.scenarios {
                    Some(format!("{} scenarios, not {}", b.scenarios, a.scenarios))
                } else if a.list_hash != b.list_hash {
                    Some("another list of scenarios (list_hash)".into())
                } else {
                    None
                }
            }
            (Results::Sweep(a), Results::Sweep(b)) => {
                let (a, b) = (&a.identity, &b.identity);
                if a.path != b.path || a.name != b.name {
                    Some(format!(
                        "scenario {:?} ({}), not {:?} ({})",
                        b.name, b.path, a.name, a.path
                    ))
                } else if a.inputs_hash != b.inputs_hash {
                    Some("the scenario or its configuration differs (inputs_hash)".into())
                } else if (a.first_seed, a.seeds, a.ticks) != (b.first_seed, b.seeds, b.ticks) {
                    Some(format!(
                        "{} seeds from {} ({} ticks), not {} from {} ({} ticks)",
                        b.seeds, b.first_seed, b.ticks, a.seeds, a.first_seed, a.ticks
                    ))
                } else {
                    None
                }
            }
            _ => None,
        };
        if let Some(d) = differs {
            return Err(err(
                p,
                format!("not a shard of the same run as {}: {d}", first_path.display()),
            ));
        }
        let shard = r.shard();
        if shard.count != count {
            return Err(err(
                p,
                format!(
                    "shard {shard}, but {} is shard {}: merge shards of one split",
                    first_path.display(),
                    first.shard()
                ),
            ));
        }
        if let Some(other) = seen.insert(shard.index, p) {
            return Err(err(p, format!("shard {shard} again (also {})", other.display())));
        }
        if let Some((done, of)) = r.progress() {
            return Err(err(
                p,
                format!(
                    "a partial run (stopped after {done} of {of}): run shard {shard} again to \
                     completion"
                ),
            ));
        }
    }
    if (seen.len() as u64) < count {
        let missing: Vec<String> = (1..=count)
            .filter(|i| !seen.contains_key(i))
            .take(5)
            .map(|i| format!("{i}/{count}"))
            .collect();
        let left = count - seen.len() as u64;
        let more = if left > 5 { format!(" and {} more", left - 5) } else { String::new() };
        let given: Vec<String> =
            files.iter().map(|(p, r)| format!("{} is {}", p.display(), r.shard())).collect();
        return Err(MergeError {
            path: None,
            message: format!(
                "shard(s) {}{more} missing (given: {})",
                missing.join(", "),
                given.join(", ")
            ),
        });
    }
    let mut elapsed = Duration::ZERO;
    Ok(match first {
        Results::Verify(v) => {
            let mut entries = Vec::new();
            for (_, r) in &files {
                if let Results::Verify(r) = r {
                    entries.extend(r.entries.iter().cloned());
                    elapsed = elapsed.saturating_add(r.elapsed);
                }
            }
            entries.sort_by_key(|e| e.index);
            Results::Verify(VerifyRun {
                shard: Shard::WHOLE,
                partial: false,
                entries,
                elapsed,
                ..v.clone()
            })
        }
        Results::Sweep(s) => {
            let mut bones: BTreeMap<(u32, [i32; 3]), BoneSums> = BTreeMap::new();
            let mut runs = 0u64;
            for (p, r) in &files {
                let Results::Sweep(r) = r else { continue };
                runs = runs.checked_add(r.runs).ok_or_else(|| err(p, "runs: too many"))?;
                elapsed = elapsed.saturating_add(r.elapsed);
                for (key, sums) in &r.bones {
                    let slot = bones.entry(*key).or_default();
                    *slot = slot.checked_add(sums).ok_or_else(|| {
                        err(
                            p,
                            format!(
                                "grid {} bone {:?}: the sums pass their range added to the other \
                                 shards'",
                                key.0, key.1
                            ),
                        )
                    })?;
                }
            }
            Results::Sweep(SweepRun {
                identity: s.identity.clone(),
                shard: Shard::WHOLE,
                runs,
                partial: false,
                bones,
                elapsed,
            })
        }
    })
}
