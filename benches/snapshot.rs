//! Snapshot size and speed (issue 14). For every shipped scenario at its end: the file's bytes
//! against the budget `24 × deformed bones + 4 × blocks` (deformed: off rest or with any
//! attribution), beside the raw 36 bytes a bone (12 of offset, 24 of attribution) of storing
//! them dense. Then the 100,000-block ship (`scenarios/large_ship.ron`) at its end, after its
//! warhead: save (encode + atomic write) and load (read + decode + check + restore), each
//! against 100 ms, beside the in-run baseline of building the same world from its scenario.
//! Run with `cargo bench --bench snapshot` (`-- --quick`: fewer samples).
#![allow(missing_docs)]

use dentlab::scenario::{build_simulation, load_scenario};
use dentlab::snapshot::{Snapshot, encode, load_state, save_state};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The state of `path` at the end of its run.
fn at_end(path: &Path) -> (Snapshot, dentlab::scenario::LoadedScenario) {
    let loaded = load_scenario(path).expect("scenario loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    built.run(loaded.scenario.ticks, |_, _| {});
    (Snapshot::capture(&mut built.sim), loaded)
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let samples = if quick { 3 } else { 15 };
    let mut paths: Vec<PathBuf> = std::fs::read_dir("scenarios")
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    paths.sort();
    println!(
        "snapshot size at each shipped scenario's end (budget 24 B a deformed bone + 4 B a block)"
    );
    println!(
        "  {:<26} {:>7} {:>8} {:>9} {:>9} {:>10} {:>6}  target",
        "scenario", "blocks", "deformed", "bytes", "budget", "raw 36 B/b", "ratio"
    );
    let mut all_met = true;
    for p in &paths {
        let (snap, _) = at_end(p);
        let bytes = encode(&snap).len() as u64;
        let (deformed, blocks) = (snap.deformed_bones(), snap.block_count());
        let budget = 24 * deformed + 4 * blocks;
        let met = bytes <= budget;
        all_met &= met;
        println!(
            "  {:<26} {:>7} {:>8} {:>9} {:>9} {:>10} {:>6.2}  {}",
            p.file_stem().expect("name").to_string_lossy(),
            blocks,
            deformed,
            bytes,
            budget,
            36 * deformed,
            bytes as f64 / budget.max(1) as f64,
            if met { "met" } else { "NOT met" }
        );
    }
    println!("  every scenario within its budget: {}", if all_met { "met" } else { "NOT met" });

    // The large ship after its warhead: save and load against building it.
    let ship = Path::new("scenarios/large_ship.ron");
    let (snap, loaded) = at_end(ship);
    let dir = std::env::temp_dir().join(format!("dentlab-bench-snapshot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("large_ship.snap");
    let (mut save, mut load, mut build) = (Vec::new(), Vec::new(), Vec::new());
    let (mut read, mut restore) = (Vec::new(), Vec::new());
    let mut bytes = 0;
    for _ in 0..samples {
        let t = Instant::now();
        bytes = save_state(&file, &snap).expect("saved");
        save.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let back = load_state(&file).expect("loads").restore().expect("restores");
        load.push(t.elapsed().as_secs_f64());
        std::hint::black_box(back);
        // The parts of a load: read + decode + check, then restore (which checks again).
        let t = Instant::now();
        let decoded = load_state(&file).expect("loads");
        read.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        std::hint::black_box(decoded.restore().expect("restores"));
        restore.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let built = build_simulation(&loaded, None).expect("builds");
        build.push(t.elapsed().as_secs_f64());
        std::hint::black_box(built);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let (save, load, build) = (median(save), median(load), median(build));
    let (read, restore) = (median(read), median(restore));
    println!(
        "large_ship at tick {} ({} blocks, {} deformed bones, {bytes} bytes): median of {samples}",
        snap.tick,
        snap.block_count(),
        snap.deformed_bones()
    );
    println!("  building the world from its scenario (baseline): {:>8.2} ms", build * 1e3);
    println!(
        "  of a load: read + decode + check {:.2} ms, restore {:.2} ms",
        read * 1e3,
        restore * 1e3
    );
    for (what, t) in
        [("save (encode + atomic write)", save), ("load (read + decode + restore)", load)]
    {
        println!(
            "  {what:<32} {:>8.2} ms  ({:.2}× the build)  < 100 ms: {}",
            t * 1e3,
            t / build,
            if t < 0.1 { "met" } else { "NOT met" }
        );
    }
}
