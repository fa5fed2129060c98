//! Recording and replay: a recorded run replays bit for bit; a cut-off file replays up to its
//! last whole tick and says where it was cut; a changed hash is reported at its tick. Also the CLI's `--hash`,
//! `--dump-bones` and `sweep`.

use dentlab::replay::{Ending, check_replay, load_replay, record_scenario};
use dentlab::runner::sweep;
use dentlab::scenario::load_scenario;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn record(scenario: &str, name: &str) -> PathBuf {
    let loaded = load_scenario(Path::new(scenario)).unwrap();
    let path = tmp(name);
    record_scenario(&loaded, std::fs::File::create(&path).unwrap()).unwrap();
    path
}

#[test]
fn a_recorded_run_replays_every_hash() {
    let path = record("scenarios/projectile_burst.ron", "burst.replay");
    let replay = load_replay(&path).unwrap();
    assert_eq!(replay.ticks.len(), 60);
    assert_eq!(replay.ending, Ending::Whole);
    assert!(replay.ticks.iter().map(|t| t.events.len()).sum::<usize>() == 5);
    let check = check_replay(&replay).unwrap();
    assert_eq!(check.ticks, 60);
    assert_eq!(check.first_divergence, None);
}

#[test]
fn a_cut_off_replay_loads_up_to_its_last_whole_tick_and_says_so() {
    let path = record("scenarios/light_impacts.ron", "impacts.replay");
    let text = std::fs::read_to_string(&path).unwrap();
    let cut = tmp("cut.replay");
    std::fs::write(&cut, &text[..text.len() - 30]).unwrap();
    let replay = load_replay(&cut).unwrap();
    assert!(replay.is_cut_off());
    assert!(replay.ticks.len() < 60 && replay.ticks.len() > 50);
    assert_eq!(check_replay(&replay).unwrap().first_divergence, None);
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&cut).output().unwrap();
    assert!(out.status.success());
    let n = replay.ticks.len();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&format!("cut off after tick {n}")), "{stderr}");
}

#[test]
fn a_changed_hash_is_reported_at_its_tick() {
    let path = record("scenarios/interior_block.ron", "interior.replay");
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text.lines().find(|l| l.starts_with("tick 4 ")).unwrap().to_string();
    let tampered = text.replace(&line, "tick 4 0x0000000000000001 0");
    let bad = tmp("tampered.replay");
    std::fs::write(&bad, tampered).unwrap();
    let check = check_replay(&load_replay(&bad).unwrap()).unwrap();
    assert_eq!(check.first_divergence.map(|d| d.0), Some(4));
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("diverges at tick 4"));
}

#[test]
fn run_prints_hashes_and_dumps_bones() {
    let json = tmp("bones.json");
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .args(["run", "scenarios/interior_block.ron", "--hash", "5", "--dump-bones"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("hash after tick      5"), "{stdout}");
    assert!(stdout.contains("destruction"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let bones = v["bones"].as_array().unwrap();
    assert!(!bones.is_empty());
    assert_eq!(bones[0]["bone"].as_array().unwrap().len(), 3);
}

#[test]
fn a_sweep_shows_the_random_pass_as_spread() {
    let loaded = load_scenario(Path::new("scenarios/interior_block.ron")).unwrap();
    let stats = sweep(&loaded, 6).unwrap();
    assert!(stats.iter().any(|s| s.spread_m > 1e-4), "the random pass spreads bones");
    let mut still = loaded.clone();
    still.config.random_deformation.min_intensity = 0.0;
    still.config.random_deformation.max_intensity = 0.0;
    assert!(
        sweep(&still, 6).unwrap().iter().all(|s| s.spread_m < 1e-6),
        "no random pass, no spread"
    );
}
