//! Soak under load (issue 12): the 100,000-block ship (a solid 20 × 100 × 50 m block of 1 m
//! light armour), 10,000 deformation-only rounds kept in flight (each one that stops is
//! refired), 100 deformation-only blasts (damage 0, r ≤ 10 m, positions from a seeded
//! stream) every tick, for 10,000 ticks. After every tick: no NaN, no offset over
//! `MaxBoneOffset`, no inverted cell (spec §2, over every stored bone), and the resident
//! memory sampled. It prints ticks per second, the time per phase and the peak memory, and
//! exits 1 if a rule broke or the memory grew. Not part of `.ci/run`.
//!
//! `cargo bench --bench soak -- --ticks 500` runs a shorter soak (`DENTLAB_SOAK_TICKS` too);
//! `--rounds N` and `--blasts N` change the load; `--compare-every N` (default 100, 0: never)
//! times the no-inversion pass as it was before issue 12 beside the current one on every
//! N-th tick's bones.
#![allow(missing_docs)]

#[path = "../tests/soak_support/mod.rs"]
mod soak_support;

use soak_support::{SoakParams, run_soak};
use std::time::Instant;

fn main() {
    let mut p = SoakParams::FULL;
    if let Some(t) = std::env::var("DENTLAB_SOAK_TICKS").ok().and_then(|v| v.parse().ok()) {
        p.ticks = t;
    }
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str| {
        args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).map(|v| {
            v.parse::<u64>().unwrap_or_else(|_| {
                eprintln!("{name} expects a whole number, got {v:?}");
                std::process::exit(2)
            })
        })
    };
    if let Some(t) = value("--ticks") {
        p.ticks = t;
    }
    if let Some(r) = value("--rounds") {
        p.rounds = r as usize;
    }
    if let Some(b) = value("--blasts") {
        p.blasts = b as usize;
    }
    // Every this many ticks, time the no-inversion pass as it was before issue 12 beside the
    // current one (on copies of that tick's bones).
    p.compare_every = value("--compare-every").or(Some(100));
    println!(
        "soak: ship {}, {} rounds in flight, {} blasts of r <= {} m a tick, {} ticks",
        p.ship, p.rounds, p.blasts, p.max_radius_m, p.ticks
    );
    let start = Instant::now();
    let every = (p.ticks / 10).max(1);
    let report = run_soak(p, |tick, r| {
        if tick % every == 0 {
            println!(
                "  tick {tick:>6}: {:.1} ticks/s so far, RSS {:.1} MiB, {:.0} s",
                r.ticks_per_second(),
                r.rss_last_kib as f64 / 1024.0,
                start.elapsed().as_secs_f64()
            );
        }
    });
    print!("{}", report.describe());
    println!(
        "  wall time {:.1} s (ship building and checks included)",
        start.elapsed().as_secs_f64()
    );
    // Flat: after the first tick (all storage allocated, the rounds spawned) the resident
    // memory may wobble with the allocator, but not grow with the ticks.
    let growth = report.rss_max_kib.saturating_sub(report.rss_first_kib);
    let flat = growth <= 16 * 1024 + report.rss_first_kib / 10;
    println!(
        "  memory growth after tick 1: {:.1} MiB ({})",
        growth as f64 / 1024.0,
        if flat { "flat" } else { "GROWING" }
    );
    if report.violation.is_some() || !flat {
        std::process::exit(1);
    }
}
