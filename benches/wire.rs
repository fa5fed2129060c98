//! What deformation costs to send, per shipped scenario: the events-only and bone-state
//! encodings (`dentlab::wire`) against SE1's dense 3-byte boxes for the same changes, the
//! mean over each run with every header counted; and what measuring costs the simulation.
//! Run with `cargo bench --bench wire` (`DENTLAB_BENCH_QUICK=1` skips the timing runs).
//!
//! Targets (issue 14): at most 3 bytes per changed bone on `large_ship` and
//! `explosion_near_hull`; at most half of SE1's bytes on every shipped scenario.
#![allow(missing_docs)]

use dentlab::runner::{add_phase_clock, run_scenario};
use dentlab::scenario::{build_simulation, find_scenarios, load_scenario};
use dentlab::wire::{WireMeasurer, WireTotals};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn main() {
    let quick = std::env::var_os("DENTLAB_BENCH_QUICK").is_some();
    let files = find_scenarios(&[PathBuf::from("scenarios")]);
    println!(
        "{:<24} {:>6} {:>6} {:>8} {:>9} {:>9} {:>10} {:>9} {:>9} {:>10} {:>8} {:>7} {:>10} {:>8}",
        "scenario",
        "ticks",
        "events",
        "changed",
        "ev B/tick",
        "ev B/ev",
        "bones B",
        "B/bone",
        "raw B/bn",
        "SE1 B",
        "SE1 B/bn",
        "vs SE1",
        "SE1' B",
        "vs SE1'"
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
    // What measuring costs: each run bare, with the runner's phase clock (what `dentlab run`
    // timed before the measurer), and with the clock and the measurer (its time between the
    // ticks left out, as `dentlab run` does); median of 5 runs each, interleaved.
    println!();
    println!(
        "{:<24} {:>13} {:>13} {:>13} {:>13}",
        "scenario", "bare ticks/s", "clock ticks/s", "+wire ticks/s", "measuring ms"
    );
    for (f, (name, _, _, ticks)) in files.iter().zip(rows) {
        let loaded = load_scenario(f).unwrap();
        let mut samples = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for _ in 0..5 {
            for variant in 0..3 {
                let mut built = build_simulation(&loaded, None).unwrap();
                if variant > 0 {
                    add_phase_clock(&mut built.sim);
                }
                let mut wire = (variant == 2).then(|| WireMeasurer::new(&mut built.sim));
                let timeline = built.timeline.clone();
                let start = Instant::now();
                built.run(ticks, |tick, sim| {
                    if let Some(w) = &mut wire {
                        let given: Vec<_> = timeline
                            .iter()
                            .filter(|(t, _)| *t + 1 == tick)
                            .map(|(_, e)| e.clone())
                            .collect();
                        w.after_tick(sim, tick, &given);
                    }
                });
                let measuring = wire.as_ref().map_or(Duration::ZERO, |w| w.totals.time);
                let t = start.elapsed().saturating_sub(measuring);
                samples[variant].push(ticks as f64 / t.as_secs_f64().max(1e-9));
                if variant == 2 {
                    samples[3].push(measuring.as_secs_f64() * 1e3);
                }
            }
        }
        let [a, b, c, m] = samples.map(|mut v| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        });
        println!("{name:<24} {a:>13.0} {b:>13.0} {c:>13.0} {m:>13.1}");
    }
}
