//! What deformation costs to send, per shipped scenario: the events-only and bone-state
//! encodings (`dentlab::wire`) against SE1's dense 3-byte boxes for the same changes, the
//! mean over each run with every header counted; and what measuring costs the simulation.
//! Run with `cargo bench --bench wire` (`DENTLAB_BENCH_QUICK=1` skips the timing runs).
//!
//! Targets (issue 14): at most 3 bytes per changed bone on `large_ship` and
//! `explosion_near_hull`; at most half of SE1's bytes on every shipped scenario.
#![allow(missing_docs)]

use dentlab::runner::run_scenario;
use dentlab::scenario::{build_simulation, find_scenarios, load_scenario};
use dentlab::wire::WireTotals;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let quick = std::env::var_os("DENTLAB_BENCH_QUICK").is_some();
    let files = find_scenarios(&[PathBuf::from("scenarios")]);
    println!(
        "{:<24} {:>6} {:>6} {:>8} {:>9} {:>9} {:>10} {:>9} {:>9} {:>10} {:>8} {:>7}",
        "scenario",
        "ticks",
        "events",
        "changed",
        "ev B/tick",
        "ev B/ev",
        "bones B",
        "B/bone",
        "raw B/bone",
        "SE1 B",
        "SE1 B/bn",
        "vs SE1"
    );
    let mut all_half = true;
    let mut big_3 = true;
    let mut rows = Vec::new();
    for f in &files {
        let loaded = load_scenario(f).unwrap_or_else(|e| panic!("{e}"));
        let r = run_scenario(&loaded, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        let w = r.wire;
        let s = w.sum;
        let name = f.file_stem().unwrap().to_string_lossy().to_string();
        let per_bone = WireTotals::per(s.bone_bytes, s.changed_bones);
        let ratio = WireTotals::per(s.bone_bytes, s.se1_bytes);
        let half = ratio <= 0.5;
        all_half &= half;
        let big = name == "large_ship" || name == "explosion_near_hull";
        if big {
            big_3 &= per_bone <= 3.0;
        }
        println!(
            "{:<24} {:>6} {:>6} {:>8} {:>9.1} {:>9.1} {:>10} {:>9.2} {:>9.2} {:>10} {:>8.2} {:>6.1}% {:>10} {:>7.1}%{}",
            name,
            w.ticks,
            s.events,
            s.changed_bones,
            WireTotals::per(s.event_bytes, w.ticks),
            WireTotals::per(s.event_bytes, s.events),
            s.bone_bytes,
            per_bone,
            WireTotals::per(s.bone_raw_bytes, s.changed_bones),
            s.se1_bytes,
            WireTotals::per(s.se1_bytes, s.changed_bones),
            100.0 * ratio,
            s.se1_changed_bytes,
            100.0 * WireTotals::per(s.bone_bytes, s.se1_changed_bytes),
            if half { "" } else { "  (over half)" }
        );
        rows.push((name, r.elapsed, w.time, w.ticks));
    }
    println!();
    println!(
        "B/bone: bytes per changed bone (a bone whose exact offset changed that tick); raw: without the range coder"
    );
    println!(
        "SE1: dense 3-byte boxes over the tick's dirty regions, zeros included (the baseline); SE1': its boxes of the changed bones alone"
    );
    println!(
        "target: <= 3 B per changed bone on large_ship and explosion_near_hull: {}",
        if big_3 { "met" } else { "NOT met" }
    );
    println!(
        "target: bone state <= half of SE1's dense boxes on every shipped scenario: {}",
        if all_half { "met" } else { "NOT met" }
    );
    if quick {
        return;
    }
    // What measuring costs: the same runs without the measurer, in the same process.
    println!();
    println!(
        "{:<24} {:>14} {:>14} {:>14}",
        "scenario", "ticks/s bare", "ticks/s (run)", "measuring ms"
    );
    for (f, (name, elapsed, wire_time, ticks)) in files.iter().zip(rows) {
        let loaded = load_scenario(f).unwrap();
        let mut built = build_simulation(&loaded, None).unwrap();
        let start = Instant::now();
        built.run(ticks, |_, _| {});
        let bare = start.elapsed();
        println!(
            "{:<24} {:>14.0} {:>14.0} {:>14.1}",
            name,
            ticks as f64 / bare.as_secs_f64(),
            ticks as f64 / elapsed.as_secs_f64().max(1e-9),
            wire_time.as_secs_f64() * 1e3
        );
    }
}
