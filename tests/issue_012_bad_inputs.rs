//! Bad inputs through the real binary (issue 12). Before: `dentlab run /dev/zero`, a
//! scenario whose `config_file` is `/dev/zero` and `calibrate --config /dev/zero` read
//! gigabytes (the size limit looked only at the reported size); a FIFO made the reader wait
//! for ever; `Fill` counts whose product overflows 64 bits passed the 2 M-block limit and then
//! allocated until the process aborted; a block at `i32::MIN` was accepted (`abs()`
//! overflows); `Grind(amount: -1e30)` healed a block to 1e30 integrity; an explosion type with
//! `radius_m: 1e30` aborted and a projectile type at 1e9 m/s hung; `--ticks 1000000000000`
//! skipped the 10 M-tick limit; `sweep` from a seed near `u64::MAX` wrapped to 0 runs and
//! exited 0, and `--seeds 0` was accepted; `verify` followed two links to `.` for ever (and
//! one link ran the same file 41 times); `calibrate --config` formatted its errors unlike
//! every other input. Now each is exit 2 with the file, the field path (or line:column) and
//! what was expected, and nothing waits, loops or allocates without bound.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-issue-012-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary with `args`; fails the test if it takes over `limit` (a hang).
fn dentlab_within(args: &[&str], cwd: Option<&Path>, limit: Duration) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dentlab"));
    cmd.args(args).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    if let Some(d) = cwd {
        cmd.current_dir(d);
    }
    let mut child = cmd.spawn().unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            let _ = child.wait();
            panic!("dentlab {args:?} ran past {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn dentlab(args: &[&str]) -> Output {
    dentlab_within(args, None, Duration::from_secs(60))
}

/// Asserts exit code 2 and that stderr contains every one of `want`; returns stderr.
fn refused(out: &Output, want: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "stdout: {}\nstderr: {stderr}", {
        String::from_utf8_lossy(&out.stdout)
    });
    for w in want {
        assert!(stderr.contains(w), "missing {w:?} in:\n{stderr}");
    }
    stderr
}

const BLOCKS: &str = r#"[Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2, 2, 2))]"#;

/// A small valid scenario with `extra` fields and `blocks` as its grid.
fn scenario(dir: &Path, name: &str, blocks: &str, extra: &str) -> PathBuf {
    let p = dir.join(name);
    let text = format!("(name: \"{name}\", grids: [(blocks: {blocks})], ticks: 2, {extra})");
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn run_refuses_a_character_device_a_directory_and_a_fifo_without_reading_them() {
    refused(&dentlab(&["run", "/dev/zero"]), &["/dev/zero", "character device"]);
    let dir = temp_dir("special");
    refused(&dentlab(&["run", s(&dir)]), &[s(&dir), "is a directory"]);
    let fifo = dir.join("pipe.ron");
    let made = Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
    if made {
        // Opening a FIFO waits for a writer: it must be refused before it is opened.
        refused(&dentlab(&["run", s(&fifo)]), &[s(&fifo), "FIFO"]);
        // `verify` lists it as invalid (on stdout, with the others) and exits 2.
        let out = dentlab(&["verify", s(&fifo)]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(2), "{stdout}");
        assert!(stdout.contains(&format!("INVALID {}: is a FIFO", fifo.display())), "{stdout}");
    }
}

#[test]
fn a_config_file_of_dev_zero_is_refused_naming_it() {
    let dir = temp_dir("config-zero");
    let p = scenario(&dir, "zero.ron", BLOCKS, r#"config_file: "/dev/zero""#);
    refused(&dentlab(&["run", s(&p)]), &["/dev/zero", "character device"]);
}

#[test]
fn a_config_files_errors_name_the_file_they_are_in_and_the_scenario_naming_it() {
    let dir = temp_dir("config-named");
    std::fs::write(dir.join("bad.ron"), "(bone_deformation: (max_bone_offset_m: -1.0))").unwrap();
    // A value out of range in the configuration file: the file's own name and field path.
    let p = scenario(&dir, "uses.ron", BLOCKS, r#"config_file: "bad.ron""#);
    let err = refused(&dentlab(&["run", s(&p)]), &["bone_deformation.max_bone_offset_m"]);
    let bad = dir.join("bad.ron");
    assert!(err.contains(&format!("error: {}: 1 problem", bad.display())), "{err}");
    assert!(!err.contains("config.bone_deformation"), "not the scenario's field: {err}");
    // The same section given inline is the scenario's: `config.` and the scenario's name.
    let inline = r#"config_file: "bad.ron", config: (bone_deformation: (max_bone_offset_m: -2.0))"#;
    let p = scenario(&dir, "inline.ron", BLOCKS, inline);
    let err = refused(&dentlab(&["run", s(&p)]), &["config.bone_deformation.max_bone_offset_m"]);
    assert!(err.contains(&format!("error: {}:", p.display())), "{err}");
    // A missing file: its path, and which scenario named it.
    let p = scenario(&dir, "missing.ron", BLOCKS, r#"config_file: "nowhere.ron""#);
    refused(&dentlab(&["run", s(&p)]), &["nowhere.ron", "the config_file of", s(&p)]);
}

#[test]
fn calibrate_config_errors_look_like_every_other_input_error() {
    refused(&dentlab(&["calibrate", "--config", "/dev/zero"]), &["/dev/zero", "character device"]);
    let dir = temp_dir("calibrate");
    let syntax = dir.join("syntax.ron");
    std::fs::write(&syntax, "(\n  bone_deformation: (max_bone_offset_m: ),\n)").unwrap();
    let err = refused(&dentlab(&["calibrate", "--config", s(&syntax)]), &[]);
    assert!(err.contains(&format!("error: {}:2:", syntax.display())), "{err}");
    let invalid = dir.join("invalid.ron");
    std::fs::write(&invalid, "(explosion: (types: [(name: \"big\", radius_m: 1e30, damage: 1.0, deformation_intensity: 0.5)]))").unwrap();
    refused(
        &dentlab(&["calibrate", "--config", s(&invalid)]),
        &[s(&invalid), "explosion.types[0].radius_m", "(0, 1000]"],
    );
}

#[test]
fn a_file_over_the_size_limit_is_refused() {
    let dir = temp_dir("big");
    let p = dir.join("big.ron");
    // Sparse: 64 MiB + 1 byte of zeros, nothing written.
    std::fs::File::create(&p).unwrap().set_len((64 << 20) + 1).unwrap();
    refused(&dentlab(&["run", s(&p)]), &[s(&p), "over the limit of 67108864 bytes"]);
}

#[test]
fn block_counts_whose_product_overflows_64_bits_are_refused() {
    let dir = temp_dir("counts");
    // 2^22 · 2^21 · 2^21 = 2^64: the product wrapped to 0 before.
    let fill = r#"[Fill(kind: "light_armor", size: 0.25, from: (0, 0, 0), count: (4194304, 2097152, 2097152))]"#;
    let p = scenario(&dir, "fill.ron", fill, "");
    refused(&dentlab(&["run", s(&p)]), &["grids[0].blocks[0].count: more than 2^64 blocks"]);
    let hull = r#"[Hull(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2147483647, 2147483647, 2147483647))]"#;
    let p = scenario(&dir, "hull.ron", hull, "");
    refused(&dentlab(&["run", s(&p)]), &["grids[0].blocks[0].count", "over the limit of 2000000"]);
}

#[test]
fn a_zero_count_does_not_walk_the_other_axes() {
    let dir = temp_dir("zero");
    let fill = r#"[
        Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (0, 2147483647, 2147483647)),
        Hull(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2147483647, 2147483647, 0)),
        Wall(kind: "light_armor", size: 1.0, from: (0, 0, 0), normal: Z, count: (0, 2147483647)),
        Block(kind: "light_armor", size: 1.0, at: (0, 0, 0)),
    ]"#;
    let p = scenario(&dir, "zero.ron", fill, "");
    let out = dentlab_within(&["run", s(&p)], None, Duration::from_secs(30));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_row_running_past_the_coordinate_limit_is_refused() {
    let dir = temp_dir("row");
    let row = r#"[Row(kind: "light_armor", size: 1.0, from: (1048570, 0, 0), axis: X, count: 10)]"#;
    let p = scenario(&dir, "row.ron", row, "");
    refused(&dentlab(&["run", s(&p)]), &["grids[0].blocks[0].count", "beyond 1048576"]);
}

#[test]
fn a_block_at_i32_min_is_refused() {
    let dir = temp_dir("min");
    let block = r#"[Block(kind: "light_armor", size: 1.0, at: (-2147483648, 0, 0))]"#;
    let p = scenario(&dir, "min.ron", block, "");
    refused(
        &dentlab(&["run", s(&p)]),
        &[s(&p), "grids[0].blocks[0].at", "(-2147483648, 0, 0) must be within ±1048576 cells"],
    );
}

#[test]
fn a_negative_grind_is_refused() {
    let dir = temp_dir("grind");
    let ev = r#"events: [(tick: 0, event: Grind(cell: (1, 1, 1), amount: -1e30))]"#;
    let p = scenario(&dir, "grind.ron", BLOCKS, ev);
    refused(&dentlab(&["run", s(&p)]), &["events[0].event.amount", "-1e30", "[0, 1000000000]"]);
}

#[test]
fn config_types_are_bounded_like_the_scenario_fields() {
    let dir = temp_dir("types");
    let x = r#"config: (explosion: (types: [(name: "warhead", radius_m: 1e30, damage: 5000.0, deformation_intensity: 0.5)]))"#;
    let p = scenario(&dir, "explosion.ron", BLOCKS, x);
    refused(&dentlab(&["run", s(&p)]), &["config.explosion.types[0].radius_m"]);
    let f = r#"config: (projectiles: (definitions: [(name: "fast", damage: 1.0, speed_mps: 1e9, deformation_coefficient: 0.1, soft_radius_m: 1.0, max_range_m: 100.0)]))"#;
    let p = scenario(&dir, "fast.ron", BLOCKS, f);
    refused(&dentlab(&["run", s(&p)]), &["config.projectiles.definitions[0].speed_mps"]);
}

#[test]
fn ticks_on_the_command_line_obey_the_tick_limit() {
    let dir = temp_dir("ticks");
    let p = scenario(&dir, "ticks.ron", BLOCKS, "");
    refused(
        &dentlab(&["run", s(&p), "--ticks", "1000000000000"]),
        &[s(&p), "--ticks", "over the limit of 10000000 ticks"],
    );
    let ok = dentlab(&["run", s(&p), "--ticks", "3"]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
}

#[test]
fn sweep_refuses_zero_seeds_and_seeds_past_u64_max() {
    let dir = temp_dir("sweep");
    let p = scenario(&dir, "sweep.ron", BLOCKS, "");
    refused(&dentlab(&["sweep", s(&p), "--seeds", "0"]), &["--seeds", "0 must be in 1..=1000000"]);
    refused(&dentlab(&["sweep", s(&p), "--seeds", "1000001"]), &["--seeds"]);
    let high = scenario(&dir, "high.ron", BLOCKS, "seed: 18446744073709551615");
    refused(
        &dentlab(&["sweep", s(&high), "--seeds", "2"]),
        &[s(&high), "seed: 18446744073709551615 and the 1 seeds after it go past"],
    );
    // The very last seed alone is fine.
    let out = dentlab(&["sweep", s(&high), "--seeds", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("1 seeds from 18446744073709551615"));
}

#[cfg(unix)]
#[test]
fn verify_runs_each_file_once_through_links_and_does_not_loop() {
    let dir = temp_dir("links");
    scenario(&dir, "one.ron", BLOCKS, "");
    std::os::unix::fs::symlink(".", dir.join("loop_a")).unwrap();
    std::os::unix::fs::symlink(".", dir.join("loop_b")).unwrap();
    std::os::unix::fs::symlink("one.ron", dir.join("same.ron")).unwrap();
    let out = dentlab_within(&["verify", s(&dir)], None, Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("1 passed, 0 failed, 0 invalid"), "{stdout}");
    assert_eq!(stdout.matches("ok ").count(), 1, "{stdout}");
    // A link given on the command line is followed.
    let out = dentlab_within(&["verify", "loop_a"], Some(&dir), Duration::from_secs(60));
    assert!(String::from_utf8_lossy(&out.stdout).contains("1 passed"), "{out:?}");
}

#[test]
fn too_many_grids_are_refused_before_any_pairwise_check() {
    let dir = temp_dir("grids");
    let p = dir.join("grids.ron");
    let grids: Vec<String> = (0..1025).map(|i| format!("(id: {i}, blocks: [])")).collect();
    std::fs::write(&p, format!("(name: \"g\", grids: [{}], ticks: 1)", grids.join(", "))).unwrap();
    refused(&dentlab(&["run", s(&p)]), &["grids: 1025 entries is over the limit of 1024"]);
}

#[test]
fn blocks_spread_far_apart_in_many_grids_are_refused_before_any_index_is_made() {
    // Before: each grid indexes the box of its blocks, so two 0.25 m blocks 3,000 cells apart
    // reserved ~36 MB, and 1,024 such grids (within the grid limit) ~37 GB. Now the boxes
    // are summed before anything is placed: 4000 cells / 16 = 250 chunks a side, 251³ =
    // 15,813,251 index slots a grid, so the fifth grid passes 2²⁶ = 67,108,864 (5 · 15.8 M).
    let dir = temp_dir("spread");
    let grids: String = (0..5)
        .map(|i| {
            format!(
                r#"(id: {i}, blocks: [Block(kind: "light_armor", size: 0.25, at: (0, 0, 0)),
                   Block(kind: "light_armor", size: 0.25, at: (4000, 4000, 4000))]), "#
            )
        })
        .collect();
    let p = dir.join("spread.ron");
    std::fs::write(&p, format!("(name: \"spread\", grids: [{grids}], ticks: 1)")).unwrap();
    let out = dentlab_within(&["run", s(&p)], None, Duration::from_secs(20));
    refused(&out, &["grids[4]: the grids' blocks spread over more than 67108864 chunks"]);
    // Four such grids fit (4 · 15.8 M < 67.1 M slots).
    let four: String = grids.rsplit_once("(id: 4").unwrap().0.to_string();
    std::fs::write(&p, format!("(name: \"spread\", grids: [{four}], ticks: 1)")).unwrap();
    let out = dentlab_within(&["run", s(&p)], None, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}
