//! Batch runs on every core: the speed-up of `--jobs N` over `--jobs 1`, measured in the
//! same run, for (a) a 64-seed sweep of `scenarios/explosion_near_hull.ron` and (b) `verify`
//! over 16 scenarios of similar cost (that hull under one warhead each, written to a
//! temporary folder). Target: at least 1.8× with 2 threads on 2 cores. It prints the
//! ratios and whether the target was met; it never fails on a clock.
//!
//! Run with `cargo bench --bench batch` (`-- --quick`, as CI does: the same 64 seeds and 16
//! scenarios, fewer repetitions). Each timing is the best of several runs, the thread counts interleaved, so that a
//! machine whose speed drifts slows them alike.
#![allow(missing_docs)]

use dentlab::batch::sweep::run_sweep;
use dentlab::batch::verify::run_verify;
use dentlab::batch::{Shard, Workers, default_jobs};
use dentlab::scenario::{find_scenarios, load_scenario};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The target ratio with 2 threads on 2 cores.
const TARGET: f64 = 1.8;

/// Best seconds of `reps` runs of `run(jobs)` for each of `jobs`, interleaved.
fn best_of(reps: usize, jobs: &[usize], mut run: impl FnMut(&Workers)) -> Vec<f64> {
    let workers: Vec<Workers> = jobs.iter().map(|&j| Workers::new(j).unwrap()).collect();
    let mut best = vec![f64::INFINITY; jobs.len()];
    for _ in 0..reps {
        for (w, b) in workers.iter().zip(&mut best) {
            let start = Instant::now();
            run(w);
            *b = b.min(start.elapsed().as_secs_f64());
        }
    }
    best
}

/// A table of the timings: per thread count, seconds, `count / seconds` in `unit` and the
/// ratio against one thread; then the target.
fn print_rows(what: &str, unit: &str, count: usize, jobs: &[usize], secs: &[f64]) {
    println!("{what}");
    println!("  {:>6} {:>10} {:>12} {:>8}", "jobs", "seconds", unit, "ratio");
    for (j, s) in jobs.iter().zip(secs) {
        println!("  {j:>6} {s:>10.3} {:>12.2} {:>7.2}×", count as f64 / s, secs[0] / s);
    }
    match jobs.iter().position(|&j| j == 2) {
        Some(i) => {
            let r = secs[0] / secs[i];
            let verdict = if r >= TARGET { "met" } else { "MISSED" };
            println!("  target: at least {TARGET}× with 2 threads: {r:.3}×, {verdict}");
        }
        None => println!("  target: at least {TARGET}× with 2 threads: not measured (1 core)"),
    }
}

/// Writes `count` scenarios of about the cost of `explosion_near_hull` (the same hull, one
/// warhead each at another place along it) into `dir`.
fn write_scenarios(dir: &Path, count: usize) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    for i in 0..count {
        let x = 4.0 + 12.0 * i as f64 / count as f64;
        let text = format!(
            "(name: \"warhead {i}\", seed: {seed}, \
             grids: [(blocks: [Hull(kind: \"light_armor\", size: 1.0, from: (0, 0, 0), \
             count: (20, 8, 6))])], \
             events: [(tick: 1, event: Explosion(at: ({x:.2}, -2.0, 3.0), kind: \"warhead\", \
             damage: 600.0))], ticks: 30)",
            seed = 11 + i
        );
        std::fs::write(dir.join(format!("warhead_{i:02}.ron")), text).unwrap();
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick")
        || std::env::var_os("DENTLAB_BENCH_QUICK").is_some_and(|v| v != "0");
    let cores = default_jobs();
    let mut jobs = vec![1];
    if cores >= 2 {
        jobs.push(2);
    }
    if cores > 2 {
        jobs.push(cores);
    }
    // The quick run measures the same batches (they take well under a second), fewer times.
    let (seeds, scenarios, reps) = if quick { (64, 16, 5) } else { (64, 16, 9) };
    println!("batch runs: {cores} core(s) available; best of {reps} run(s) per thread count");
    // Other processes on the cores lower the ratios: say how busy the machine was.
    if let Some(load) = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .as_deref()
        .and_then(|l| l.split(' ').next().map(str::to_owned))
    {
        println!("load average before the runs (1 min): {load}");
    }
    println!();
    let never = AtomicBool::new(false);

    let hull = load_scenario(Path::new("scenarios/explosion_near_hull.ron")).unwrap();
    let mut results = Vec::new();
    let secs = best_of(reps, &jobs, |w| {
        let run = run_sweep(&hull, seeds, Shard::WHOLE, w, &never, |_| {}).unwrap();
        results.push(run.bones);
    });
    assert!(
        results.windows(2).all(|p| p[0] == p[1]),
        "the statistics differ between thread counts"
    );
    print_rows(
        &format!("(a) sweep of {seeds} seeds of explosion_near_hull (30 ticks each)"),
        "seeds/s",
        seeds as usize,
        &jobs,
        &secs,
    );
    println!();

    let dir: PathBuf =
        std::env::temp_dir().join(format!("dentlab-bench-batch-{}", std::process::id()));
    write_scenarios(&dir, scenarios);
    let files = find_scenarios(std::slice::from_ref(&dir));
    let mut passed = Vec::new();
    let secs = best_of(reps, &jobs, |w| {
        let run = run_verify(&files, Shard::WHOLE, w, &never, |_| {});
        passed.push(run.entries.iter().filter(|e| e.ok()).count());
    });
    assert!(passed.iter().all(|&p| p == files.len()), "every generated scenario passes");
    print_rows(
        &format!(
            "(b) verify over {} generated scenarios (the hull under one warhead each)",
            files.len()
        ),
        "scenarios/s",
        files.len(),
        &jobs,
        &secs,
    );
    let _ = std::fs::remove_dir_all(&dir);
}
