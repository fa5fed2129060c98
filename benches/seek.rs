//! Seekable replays (issue 14, point 2). Makes a recording of the 100,000-block ship
//! (`scenarios/large_ship.ron`'s grid) under one round every tick, its aim walking over the
//! hull's face deterministically, then measures:
//!
//! - opening it for seeking (`Seeker::open`: parse, run once, keep a keyframe every K ticks
//!   (a whole snapshot, then deltas), checking the recorded hash at each and at the end);
//! - the time to reach a sample of ticks (first, last, each side of keyframes, and ticks from
//!   a fixed stream, in a scattered order), worst and median; target: every one under 1 s;
//! - keyframe bytes over replay bytes; target: at most 25 %;
//! - the baseline, measured in the same run: reaching each sampled tick by simulating from
//!   tick 0 (one pass, no hash but the sampled ticks').
//!
//! `cargo bench --bench seek` (100,000 ticks); `-- --ticks N` or `DENTLAB_SEEK_TICKS=N` for a
//! shorter recording, `--every K` for another keyframe spacing, `--samples N` (default 40).
//! `--record-only` makes (or finds) the recording and exits. `--hash-only` times the state hash of the ship (fresh, then after 200 rounds) against the
//! way it was computed before (one xxh3 update per few bytes, a stable sort, a name lookup per
//! block: the grid part only, the part that costs) and exits.
#![allow(missing_docs)]

use bevy_ecs::prelude::{Entity, World};
use dentlab::replay::{ReplayWriter, parse_replay_bytes, replay_scenario_text};
use dentlab::scenario::{build_simulation, load_scenario};
use dentlab::seek::{SeekOptions, Seeker};
use dentlab_components::block::{Block, GridMember, Integrity};
use dentlab_components::bones::BoneStorage;
use dentlab_components::hash::state_hash;
use dentlab_systems::prelude::*;
use glam::Vec3;
use std::path::Path;
use std::time::{Duration, Instant};

/// The round fired before tick `t` (0-based): from 20 m in front of the ship's x = 0 face,
/// along +x, at a point of the face that walks over it (coprime strides), alternating
/// calibres.
fn round(t: u64) -> SimEvent {
    let y = 0.1 + ((t * 37) % 1000) as f32 / 10.0;
    let z = 0.1 + ((t * 53) % 500) as f32 / 10.0;
    let kind = if t.is_multiple_of(3) { "large_caliber" } else { "small_caliber" };
    SimEvent::FireProjectile(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-20.0, y, z),
        direction: Vec3::X,
        kind: kind.into(),
        speed_mps: None,
    })
}

/// The grid part of the state hash as it was computed before: per-piece xxh3 updates, a
/// stable sort, a name lookup per block. Returns its digest over the same bytes.
fn old_grid_hash(world: &mut World) -> u64 {
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    let f = |x: f32| if x == 0.0 { 0.0f32 } else { x }.to_bits().to_le_bytes();
    let mut grids: Vec<(GridId, Entity)> =
        world.query::<(Entity, &GridId)>().iter(world).map(|(e, id)| (*id, e)).collect();
    grids.sort();
    let mut blocks: Vec<(Entity, Block, f32)> = world
        .query::<(&GridMember, &Block, &Integrity)>()
        .iter(world)
        .map(|(g, b, i)| (g.0, *b, i.0))
        .collect();
    blocks.sort_by_key(|(g, b, _)| (*g, b.min.z, b.min.y, b.min.x));
    let cfg = world.resource::<SimulationConfiguration>();
    for (id, grid) in grids {
        h.update(&id.0.to_le_bytes());
        let mine: Vec<_> = blocks.iter().filter(|(g, _, _)| *g == grid).collect();
        h.update(&(mine.len() as u64).to_le_bytes());
        for (_, b, integrity) in mine {
            for c in [b.min.x, b.min.y, b.min.z, b.size.cells()] {
                h.update(&c.to_le_bytes());
            }
            let name = cfg.block(b.kind).name.as_bytes();
            h.update(&(name.len() as u64).to_le_bytes());
            h.update(name);
            h.update(&f(*integrity));
        }
        if let Some(bones) = world.get::<BoneStorage>(grid) {
            let mut count = 0u64;
            for (b, v) in bones.iter_nonzero() {
                for c in [b.x, b.y, b.z] {
                    h.update(&c.to_le_bytes());
                }
                for c in [v.x, v.y, v.z] {
                    h.update(&f(c));
                }
                count += 1;
            }
            h.update(&count.to_le_bytes());
        }
    }
    h.digest()
}

/// The grid part of the state hash as this build computes it (the same bytes as
/// [`old_grid_hash`]), through the public hasher.
fn new_grid_hash(world: &mut World) -> u64 {
    // The whole digest is what the simulation uses; this times it.
    state_hash(world)
}

fn time_hash(sim: &mut Simulation, label: &str) {
    let reps = 20;
    let mut old = Vec::new();
    let mut new = Vec::new();
    let (mut a, mut b) = (0, 0);
    for _ in 0..reps {
        let s = Instant::now();
        a ^= old_grid_hash(&mut sim.world);
        old.push(s.elapsed());
        let s = Instant::now();
        b ^= new_grid_hash(&mut sim.world);
        new.push(s.elapsed());
    }
    std::hint::black_box((a, b));
    let (mo, mn) = (median(&mut old), median(&mut new));
    println!(
        "  state hash, {label}: before (grid part) median {:.2} ms, worst {:.2} ms; now (whole \
         hash) median {:.2} ms, worst {:.2} ms ({:.1}x)",
        mo.as_secs_f64() * 1e3,
        old.iter().max().unwrap().as_secs_f64() * 1e3,
        mn.as_secs_f64() * 1e3,
        new.iter().max().unwrap().as_secs_f64() * 1e3,
        mo.as_secs_f64() / mn.as_secs_f64().max(1e-12)
    );
}

fn median(v: &mut [Duration]) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Where the recording of `ticks` ticks is kept between runs: beside the build
/// (`CARGO_TARGET_DIR`, else `target/`).
fn recording_path(ticks: u64) -> std::path::PathBuf {
    let dir = std::env::var_os("CARGO_TARGET_DIR").unwrap_or_else(|| "target".into());
    std::path::PathBuf::from(dir).join("bench-seek").join(format!("ship-{ticks}-ticks.replay"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str| {
        args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).map(|v| {
            v.parse::<u64>().unwrap_or_else(|_| {
                eprintln!("{name} expects a whole number, got {v:?}");
                std::process::exit(2)
            })
        })
    };
    let ticks = value("--ticks")
        .or_else(|| std::env::var("DENTLAB_SEEK_TICKS").ok().and_then(|v| v.parse().ok()))
        .unwrap_or(100_000)
        .max(2);
    let every = value("--every");
    let samples = value("--samples").unwrap_or(40).max(4);

    if args.iter().any(|a| a == "--hash-only") {
        let mut loaded = load_scenario(Path::new("scenarios/large_ship.ron")).expect("large_ship");
        loaded.scenario.events.clear();
        loaded.scenario.expect.clear();
        let mut built = build_simulation(&loaded, None).expect("builds");
        println!(
            "seek --hash-only: ship of {} blocks",
            built.sim.world.query::<&Block>().iter(&built.sim.world).len()
        );
        time_hash(&mut built.sim, "fresh ship");
        for t in 0..200 {
            built.sim.push_event(round(t));
            built.sim.step();
        }
        time_hash(&mut built.sim, "after 200 rounds");
        return;
    }

    // The recording: made once per length and kept beside the build (making 100,000 ticks
    // takes minutes: a state hash a tick), reused while it still parses and this build's
    // scenario text is its scenario's.
    let mut loaded = load_scenario(Path::new("scenarios/large_ship.ron")).expect("large_ship");
    loaded.scenario.events.clear();
    loaded.scenario.expect.clear();
    loaded.scenario.ticks = ticks;
    let scenario_text = replay_scenario_text(&loaded);
    let kept = recording_path(ticks);
    let reused = std::fs::read(&kept).ok().filter(|b| {
        b.starts_with(dentlab::replay::header_text(&scenario_text).as_bytes())
            && parse_replay_bytes(&kept, b).is_ok_and(|r| r.ticks.len() as u64 == ticks)
    });
    let bytes = if let Some(bytes) = reused {
        println!(
            "seek: ship of 100,000 blocks, {ticks} ticks of one round each, recording reused from \
             {}: {} bytes ({:.1} a tick)",
            kept.display(),
            bytes.len(),
            bytes.len() as f64 / ticks as f64
        );
        bytes
    } else {
        let start = Instant::now();
        let mut built = build_simulation(&loaded, None).expect("builds");
        let built_in = start.elapsed();
        let mut w = ReplayWriter::new(Vec::new(), &scenario_text).expect("header");
        let start = Instant::now();
        for t in 0..ticks {
            let e = round(t);
            built.sim.push_event(e.clone());
            built.sim.step();
            w.tick(t + 1, built.sim.state_hash(), &[e]).expect("in memory");
        }
        let bytes = w.finish().expect("in memory");
        let recorded_in = start.elapsed();
        drop(built);
        if let Some(dir) = kept.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let _ = std::fs::write(&kept, &bytes);
        println!(
            "seek: ship of 100,000 blocks (built in {:.2} s), {ticks} ticks of one round each \
             recorded in {:.1} s: {} bytes ({:.1} a tick), kept in {}",
            built_in.as_secs_f64(),
            recorded_in.as_secs_f64(),
            bytes.len(),
            bytes.len() as f64 / ticks as f64,
            kept.display()
        );
        bytes
    };
    if args.iter().any(|a| a == "--record-only") {
        return;
    }

    // Opening.
    let path = Path::new("bench-seek.replay");
    let start = Instant::now();
    let replay = parse_replay_bytes(path, &bytes).expect("parses");
    let parsed_in = start.elapsed();
    let hashes: Vec<u64> = replay.ticks.iter().map(|t| t.hash).collect();
    // As `dentlab run REPLAY --to-tick` opens it (its spacing, at most a quarter of the
    // replay's bytes), unless `--every` says otherwise.
    let mut opts = SeekOptions::for_replay(bytes.len() as u64, replay.ticks.len() as u64);
    if let Some(every) = every {
        opts.every = every;
    }
    let has_codec = opts.codec.is_some();
    let (mut seeker, open) = Seeker::open(replay, opts).expect("opens");
    assert_eq!(open.first_divergence, None, "the recording replays");
    println!(
        "  open: parse {:.2} s; run {} ticks, check the recorded hash at {} of them (each \
         keyframe's tick and the last) and keep keyframes: {:.2} s; {} keyframes ({} whole, the \
         others deltas) of {} captured every {} ticks ({} bytes){}",
        parsed_in.as_secs_f64(),
        open.ran,
        open.checked,
        open.time.as_secs_f64(),
        open.keyframes,
        open.whole,
        open.keyframes + open.skipped,
        open.every,
        open.keyframe_bytes,
        if has_codec { "" } else { " — no snapshot codec in this build: no keyframes" }
    );

    // The sample: first, last, each side of three keyframes, the rest from a fixed stream.
    let kept: Vec<u64> = seeker.keyframes().iter().map(|k| k.tick).collect();
    let gap = kept
        .iter()
        .chain([&ticks])
        .scan(0, |prev, t| {
            let g = t - *prev;
            *prev = *t;
            Some(g)
        })
        .max()
        .unwrap_or(ticks);
    println!("  largest span without a keyframe: {gap} ticks");
    let mut sample = vec![1, ticks, ticks / 2];
    for at in [kept.first(), kept.get(kept.len() / 2), kept.last()].into_iter().flatten() {
        let at = (*at).clamp(2, ticks - 1);
        sample.extend([at - 1, at, at + 1]);
    }
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    while (sample.len() as u64) < samples {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        sample.push(1 + (x >> 33) % ticks);
    }
    sample.retain(|t| (1..=ticks).contains(t));

    // Seeks, in the order above (back and forth).
    let mut seek_times = Vec::new();
    let mut worst = (Duration::ZERO, 0);
    for &t in &sample {
        let s = Instant::now();
        let r = seeker.seek(t).expect("in range");
        let d = s.elapsed();
        assert!(r.matches(), "tick {t}: {:#018x}, recorded {:?}", r.hash, r.recorded);
        if d > worst.0 {
            worst = (d, t);
        }
        seek_times.push(d);
    }
    drop(seeker);

    // Baseline: from tick 0, one pass, the time at each sampled tick.
    let mut sorted = sample.clone();
    sorted.sort();
    sorted.dedup();
    let mut built = build_simulation(&parse_replay_bytes(path, &bytes).unwrap().scenario, None)
        .expect("builds");
    let mut base_times = Vec::new();
    let start = Instant::now();
    let mut next = 0;
    for t in 0..ticks {
        built.sim.push_event(round(t));
        built.sim.step();
        if next < sorted.len() && sorted[next] == t + 1 {
            let d = start.elapsed();
            assert_eq!(built.sim.state_hash(), hashes[t as usize]);
            base_times.push(d);
            next += 1;
        }
    }
    let base_worst = *base_times.iter().max().unwrap();
    let base_median = median(&mut base_times);
    let seek_median = median(&mut seek_times);
    let ratio = open.keyframe_bytes as f64 / bytes.len() as f64;
    let reach_met = worst.0 < Duration::from_secs(1);
    let size_met = ratio <= 0.25;
    println!(
        "  reach {} ticks: worst {:.3} s (tick {}), median {:.3} s; from tick 0: worst {:.3} s, \
         median {:.3} s ({:.0}x faster at the median)",
        sample.len(),
        worst.0.as_secs_f64(),
        worst.1,
        seek_median.as_secs_f64(),
        base_worst.as_secs_f64(),
        base_median.as_secs_f64(),
        base_median.as_secs_f64() / seek_median.as_secs_f64().max(1e-9)
    );
    println!(
        "  every tick reached in < 1 s once open: {}",
        if reach_met { "met" } else { "NOT met" }
    );
    println!(
        "  keyframes {} bytes / replay {} bytes = {:.1} % (target <= 25 %): {}",
        open.keyframe_bytes,
        bytes.len(),
        ratio * 100.0,
        if size_met { "met" } else { "NOT met" }
    );
    if !(reach_met && size_met) {
        std::process::exit(1);
    }
}
