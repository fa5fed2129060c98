//! Atomic outputs (issue 12). What broke: `--dump-bones`, `--png`, `--record` (and sweep
//! `--json`, the sandbox's exports, screenshots and saved configurations) truncated the
//! existing file and wrote in place, so a failed write (a full disk) left it cut off — a good
//! replay overwritten by half a replay; `--record`'s error named the scenario, not the output;
//! `--record` ignored `--ticks` and `--seed`. Now every output is written to a temporary file
//! beside it and renamed into place once whole; a failure leaves the old file and names the
//! output; the recorded run is the run asked for.
//!
//! A real failure mid-write: the command runs under a file-size limit (`ulimit -f 1`: 512
//! bytes, SIGXFSZ ignored, so a write past it fails with EFBIG as on a full disk). Root is not
//! stopped by read-only folders, so a folder that cannot take a file is a path under a
//! regular file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dir(name: &str) -> PathBuf {
    let d =
        std::env::temp_dir().join(format!("dentlab-issue12-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn dentlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dentlab")).args(args).output().unwrap()
}

/// `dentlab ARGS` with writes past 512 bytes failing.
fn dentlab_with_small_disk(args: &[&str]) -> Output {
    let mut script = String::from("ulimit -f 1; trap '' XFSZ; exec \"$0\"");
    for i in 1..=args.len() {
        script.push_str(&format!(" \"${i}\""));
    }
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_dentlab"))
        .args(args)
        .output()
        .unwrap()
}

fn entries(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An output the failing command must leave as it was.
const OLD: &str = "a good old file, which a failed write must not touch\n";

#[test]
fn a_record_that_fails_mid_write_leaves_the_old_replay_and_names_the_output() {
    let d = dir("record");
    let out = d.join("good.replay");
    let o = dentlab(&["run", "scenarios/interior_block.ron", "--record", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let good = std::fs::read(&out).unwrap();
    assert!(good.len() > 4096, "the replay is larger than the limit");
    let o = dentlab_with_small_disk(&[
        "run",
        "scenarios/light_impacts.ron",
        "--record",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.starts_with(&format!("error: {}: ", out.display())), "{e}");
    assert!(!e.contains("light_impacts"), "the error names the output, not the scenario: {e}");
    assert_eq!(std::fs::read(&out).unwrap(), good, "the old replay is untouched");
    assert_eq!(entries(&d), ["good.replay"], "no temporary file is left");
    // And it still replays.
    let o = dentlab(&["run", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bone_dumps_and_sweep_statistics_that_fail_mid_write_leave_the_old_file() {
    let d = dir("json");
    let bones = d.join("bones.json");
    let stats = d.join("stats.json");
    std::fs::write(&bones, OLD).unwrap();
    std::fs::write(&stats, OLD).unwrap();
    let o = dentlab_with_small_disk(&[
        "run",
        "scenarios/interior_block.ron",
        "--dump-bones",
        bones.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).starts_with(&format!("error: {}: ", bones.display())), "{}", stderr(&o));
    let o = dentlab_with_small_disk(&[
        "sweep",
        "scenarios/interior_block.ron",
        "--seeds",
        "2",
        "--json",
        stats.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).starts_with(&format!("error: {}: ", stats.display())), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&bones).unwrap(), OLD);
    assert_eq!(std::fs::read_to_string(&stats).unwrap(), OLD);
    assert_eq!(entries(&d), ["bones.json", "stats.json"]);
    // Without the limit, both are replaced whole.
    let o =
        dentlab(&["run", "scenarios/interior_block.ron", "--dump-bones", bones.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&bones).unwrap()).unwrap();
    assert!(!v["bones"].as_array().unwrap().is_empty());
    assert_eq!(entries(&d), ["bones.json", "stats.json"]);
}

#[test]
fn an_output_that_cannot_be_written_is_an_error_naming_it() {
    let d = dir("unwritable");
    let plain = d.join("plain-file");
    std::fs::write(&plain, OLD).unwrap();
    let under = plain.join("out.replay");
    for flag in ["--record", "--dump-bones"] {
        let o = dentlab(&["run", "scenarios/interior_block.ron", flag, under.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.starts_with(&format!("error: {}: ", under.display())), "{flag}: {e}");
    }
    // A full disk written in place (a device: nothing there to keep).
    if Path::new("/dev/full").exists() {
        let o = dentlab(&["run", "scenarios/interior_block.ron", "--record", "/dev/full"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).starts_with("error: /dev/full: "), "{}", stderr(&o));
    }
    // A folder is not replaced.
    let o = dentlab(&["run", "scenarios/interior_block.ron", "--record", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&plain).unwrap(), OLD);
}

/// `hash after tick N: 0x…` lines of `dentlab run … --hash 1`.
fn hashes(stdout: &[u8]) -> Vec<(u64, u64)> {
    String::from_utf8_lossy(stdout)
        .lines()
        .filter_map(|l| l.trim().strip_prefix("hash after tick"))
        .map(|r| {
            let (t, h) = r.split_once(':').unwrap();
            let h = h.trim().trim_start_matches("0x");
            (t.trim().parse().unwrap(), u64::from_str_radix(h, 16).unwrap())
        })
        .collect()
}

#[test]
fn record_honours_ticks_and_seed_and_the_recording_replays() {
    let d = dir("ticks-seed");
    let out = d.join("seeded.replay");
    let args =
        ["run", "scenarios/interior_block.ron", "--ticks", "7", "--seed", "5", "--hash", "1"];
    let mut with_record = args.to_vec();
    with_record.extend(["--record", out.to_str().unwrap()]);
    let o = dentlab(&with_record);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("replay of 7 ticks written"));
    let run = hashes(&o.stdout);
    assert_eq!(run.len(), 8, "ticks 0 to 7");
    let r = dentlab::replay::load_replay(&out).unwrap();
    assert_eq!(r.scenario.scenario.seed, 5);
    assert_eq!(r.ticks.len(), 7);
    let recorded: Vec<(u64, u64)> = r.ticks.iter().map(|t| (t.tick, t.hash)).collect();
    assert_eq!(recorded, run[1..]);
    // Under the scenario's own seed the run is another one: the seed was honoured.
    let own = dentlab(&["run", "scenarios/interior_block.ron", "--ticks", "7", "--hash", "1"]);
    assert_ne!(hashes(&own.stdout), run, "the seed changes the run");
    let o = dentlab(&["run", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("replay of 7 ticks reproduces"));
    assert!(stderr(&o).is_empty(), "a whole replay: no warning: {}", stderr(&o));
    // More ticks than the scenario's: recorded too.
    let long = d.join("long.replay");
    let o = dentlab(&[
        "run",
        "scenarios/interior_block.ron",
        "--ticks",
        "40",
        "--record",
        long.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(dentlab::replay::load_replay(&long).unwrap().ticks.len(), 40);
}

#[test]
fn a_picture_that_cannot_be_written_leaves_the_old_one() {
    let d = dir("png");
    let png = d.join("hull.png");
    std::fs::write(&png, OLD).unwrap();
    let img = image::RgbaImage::from_pixel(64, 64, image::Rgba([10, 20, 30, 255]));
    // The folder cannot take it.
    let plain = d.join("plain-file");
    std::fs::write(&plain, "").unwrap();
    let e = dentlab::output::write_png(&plain.join("x.png"), &img).unwrap_err();
    assert_eq!(e.path, plain.join("x.png"));
    dentlab::output::write_png(&png, &img).unwrap();
    let back = image::open(&png).unwrap().to_rgba8();
    assert_eq!(back, img);
    // Through `dentlab run --png` under a file-size limit (with an adapter).
    if dentlab::render::gpu_or_skip("a_picture_that_cannot_be_written_leaves_the_old_one").is_none()
    {
        return;
    }
    std::fs::write(&png, OLD).unwrap();
    let o = dentlab_with_small_disk(&[
        "run",
        "scenarios/interior_block.ron",
        "--png",
        png.to_str().unwrap(),
        "--size",
        "320x200",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&png.display().to_string()), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&png).unwrap(), OLD);
    assert_eq!(entries(&d), ["hull.png", "plain-file"]);
}

#[test]
fn the_sandboxs_saved_configurations_and_exports_are_written_whole() {
    use dentlab::sandbox::{default_scenario, session::Session, ui::SandboxUi};
    let d = dir("sandbox");
    let s = Session::new(default_scenario(), None, Some(d.join("j.replay"))).unwrap();
    let mut ui = SandboxUi::new(s, None);
    let cfg = d.join("tuned.ron");
    std::fs::write(&cfg, OLD).unwrap();
    ui.config_path = cfg.display().to_string();
    ui.save_config();
    let saved = std::fs::read_to_string(&cfg).unwrap();
    dentlab_components::config::SimulationConfiguration::from_ron_str(&saved).unwrap();
    // Where it cannot go: the status names the file, and nothing else changed.
    let plain = d.join("plain-file");
    std::fs::write(&plain, OLD).unwrap();
    let bad = plain.join("c.ron");
    ui.config_path = bad.display().to_string();
    ui.save_config();
    assert!(ui.status.starts_with(&format!("save failed: {}: ", bad.display())), "{}", ui.status);
    ui.session.step();
    let export = ui.export().unwrap();
    assert_eq!(export, d.join("session-tick1.ron"));
    dentlab::scenario::load_scenario(&export).unwrap();
    assert_eq!(entries(&d), ["j.replay", "plain-file", "session-tick1.ron", "tuned.ron"]);
    assert_eq!(std::fs::read_to_string(&plain).unwrap(), OLD);
}

#[test]
fn an_output_that_cannot_be_written_is_refused_before_the_run_not_after_it() {
    // Before: `--record regular/out.replay` and `--dump-bones regular/out.json` failed only
    // after every tick had run (a 10 M-tick run lost at its end), and `--png regular/x.png`
    // said `regular: File exists (os error 17)`. Now all three are checked before the first
    // tick and say that the folder is a file.
    let dir =
        std::env::temp_dir().join(format!("dentlab-issue12-preflight-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let regular = dir.join("regular");
    std::fs::write(&regular, "a file, not a folder").unwrap();
    for flag in ["--record", "--dump-bones", "--png"] {
        let out_path = regular.join("out");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_dentlab"))
            .args(["run", "scenarios/hole_in_wall.ron", flag])
            .arg(&out_path)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {stderr}");
        assert!(stdout.is_empty(), "{flag}: nothing ran, yet: {stdout}");
        let want = format!("{}: its folder {} is a file", out_path.display(), regular.display());
        assert!(stderr.contains(&want), "{flag}: expected {want:?} in {stderr}");
    }
    // A missing folder is made, for every output alike.
    let made = dir.join("new").join("bones.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .args(["run", "scenarios/hole_in_wall.ron", "--dump-bones"])
        .arg(&made)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(made.is_file());
    let _ = std::fs::remove_dir_all(&dir);
}
