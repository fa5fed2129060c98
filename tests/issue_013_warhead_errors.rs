//! Issue 13, point 1, bad input: a projectile definition whose warhead names an explosion type
//! that does not exist (in the scenario's configuration, or after a `Configure` that replaces
//! the explosion types) is a validation error with its field path, and `dentlab run` exits 2
//! naming the file and the path. Also: the shipped `missile` is in the default configuration
//! and `dentlab run` says how many warheads detonated.

use std::path::PathBuf;
use std::process::Command;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-issue13-warhead-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn run(path: &PathBuf) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(path).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const ROCKET: &str = r#"(name: "rocket", damage: 10.0, speed_mps: 200.0,
    deformation_coefficient: 0.0, soft_radius_m: 1.0, max_range_m: 500.0,
    warhead: Some((explosion: "napalm", fuse: Distance(40.0))))"#;

#[test]
fn a_warhead_naming_an_unknown_explosion_exits_2_with_the_field_path() {
    let text = format!(
        r#"(
    name: "bad warhead",
    config: (projectiles: (definitions: [{ROCKET}])),
    grids: [(blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))])],
    ticks: 2,
)"#
    );
    let path = write("bad_warhead.ron", &text);
    let (code, _, stderr) = run(&path);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("bad_warhead.ron"), "{stderr}");
    assert!(
        stderr.contains(
            "config.projectiles.definitions[0].warhead.explosion: no explosion type \"napalm\""
        ),
        "{stderr}"
    );
}

#[test]
fn a_configure_that_drops_the_missiles_explosion_type_exits_2_with_the_event_path() {
    // `explosion` replaces the section whole: `missile_warhead` is gone, the missile names it.
    let text = r#"(
    name: "configure drops the warhead's explosion",
    grids: [(blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))])],
    events: [(tick: 1, event: Configure(config: (explosion: (types: [
        (name: "warhead", radius_m: 10.0, damage: 5000.0, deformation_intensity: 0.5),
    ]))))],
    ticks: 3,
)"#;
    let path = write("configure_drops.ron", text);
    let (code, _, stderr) = run(&path);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "events[0].event.config.projectiles.definitions[2].warhead.explosion: no explosion \
             type \"missile_warhead\""
        ),
        "{stderr}"
    );
}

#[test]
fn the_shipped_missile_strike_reports_its_detonation() {
    let (code, stdout, stderr) = run(&PathBuf::from("scenarios/missile_strike.ron"));
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("warheads detonated: 1"), "{stdout}");
    assert!(!stdout.contains("FAILED"), "{stdout}");
}
