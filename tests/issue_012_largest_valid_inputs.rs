//! Bounded work for every valid input (issue 12), end to end through `dentlab run`. Before: a
//! valid scenario with an explosion of r = 100 m on the 20 × 8 × 6 m hull took 1.4 s and
//! 200 MB, r = 300 m 33 s and 5 GB, r ≥ 400 m aborted out of memory (the no-inversion pass
//! seeded every lattice point of the explosion's box); a projectile that missed the grid at
//! a speed its cell walk could not advance through hung. Now the largest values the limits
//! allow (docs/limits.md) finish in time bounded by the grid.

use std::process::Command;
use std::time::{Duration, Instant};

/// The 20 × 8 × 6 m hull of 1 m light armour, hit by the largest values the limits accept.
const LARGEST: &str = r#"(
    name: "largest valid inputs",
    seed: 3,
    grids: [(blocks: [Hull(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (20, 8, 6))])],
    events: [
        // The largest radius, a deformation-only blast (damage 0) and a destroying one.
        (tick: 0, event: Explosion(at: (10.0, 4.0, 3.0), kind: "warhead", radius_m: 1000.0, damage: 0.0)),
        // The fastest round, missing the grid.
        (tick: 0, event: Fire(from: (-900.0, 500.0, 3.0), direction: (1.0, 0.0, 0.0), kind: "small_caliber", speed_mps: 100000.0)),
        // The fastest and largest thrown body, aimed at the hull.
        (tick: 0, event: Throw(from: (10.0, 4.0, 60.0), velocity: (0.0, 0.0, -10000.0), mass_kg: 1000.0, radius_m: 5.0)),
        (tick: 1, event: Explosion(at: (10.0, 4.0, 3.0), kind: "warhead", radius_m: 1000.0, damage: 1000000000.0)),
    ],
    ticks: 4,
)"#;

#[test]
fn the_largest_radius_speed_and_body_the_limits_allow_finish_in_bounded_time() {
    let dir = std::env::temp_dir().join(format!("dentlab-issue12-largest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("largest.ron");
    std::fs::write(&path, LARGEST).unwrap();
    let t0 = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&path).output().unwrap();
    let took = t0.elapsed();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    // Four ticks on a 688-block hull: seconds even in a debug build on a busy machine; the
    // unbounded pass took 33 s at r = 300 m in release, and aborted at 400 m.
    assert!(took < Duration::from_secs(30), "took {took:?}");
    assert!(stdout.contains("4 ticks"), "{stdout}");
    // The second blast destroyed every block of the hull: 20·8·6 − 18·6·4 = 960 − 432 = 528.
    let destroyed: Vec<&str> = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("destruction"))
        .map(|l| l.split_whitespace().collect())
        .unwrap_or_default();
    assert_eq!(destroyed.get(1), Some(&"528"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_past_each_largest_value_is_refused_naming_its_field() {
    let dir = std::env::temp_dir().join(format!("dentlab-issue12-past-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (from, to, field) in [
        (
            "radius_m: 1000.0, damage: 0.0",
            "radius_m: 1000.1, damage: 0.0",
            "events[0].event.radius_m",
        ),
        ("speed_mps: 100000.0", "speed_mps: 100001.0", "events[1].event.speed_mps"),
        ("radius_m: 5.0)", "radius_m: 5.01)", "events[2].event.radius_m"),
        ("(0.0, 0.0, -10000.0)", "(0.0, 0.0, -10001.0)", "events[2].event.velocity"),
    ] {
        let path = dir.join("past.ron");
        std::fs::write(&path, LARGEST.replacen(from, to, 1)).unwrap();
        let out =
            Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&path).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{to}: {stderr}");
        assert!(stderr.contains(field), "{to}: expected {field} in {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn events_dropped_at_a_runtime_cap_are_reported_in_the_summary() {
    // 2,000 explosions on one tick: the cap runs 1,024 (MAX_EXPLOSIONS_PER_TICK) and drops
    // 2,000 − 1,024 = 976, which the summary must say rather than pass over in silence.
    let blasts: String = (0..2000)
        .map(|_| r#"(tick: 0, event: Explosion(at: (1.0, 1.0, 1.0), kind: "grenade", damage: 0.0)), "#)
        .collect();
    let text = format!(
        r#"(name: "many blasts", grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2, 2, 2))])], events: [{blasts}], ticks: 1)"#
    );
    let dir = std::env::temp_dir().join(format!("dentlab-issue12-caps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("many.ron");
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("warning: 976 event(s) dropped at the caps"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}
