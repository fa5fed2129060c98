//! The sandbox's command line without a display: it says so, runs headless, and tells how to
//! open the window; `dentlab calibrate --png` writes the sheet.

use std::process::Command;

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-sandbox-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn without_a_display_the_sandbox_runs_headless_and_says_how_to_open_the_window() {
    let png = temp("fallback.png");
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .args(["sandbox", "--no-journal", "--frames", "1", "--screenshot"])
        .arg(&png)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stderr.contains("no display") && stderr.contains("xvfb-run"), "{stderr}");
    assert!(stdout.contains("sandbox hull: 60 ticks"), "{stdout}");
    assert!(stderr.contains("scenarios/explosion_near_hull.ron --png"), "{stderr}");
    if std::env::var_os("DENTLAB_REQUIRE_ADAPTER").is_some() || stdout.contains("picture:") {
        assert!(stdout.contains("picture:") && png.exists(), "{stdout}\n{stderr}");
    }
}

#[test]
fn the_demo_stays_reachable() {
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).args(["demo"]).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("dentlab demo: 650 blocks, seed 1"));
}

#[test]
fn calibrate_writes_the_sheet() {
    let Some(_) = dentlab::render::gpu_or_skip("calibrate_writes_the_sheet") else { return };
    let png = temp("sheet.png");
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .arg("calibrate")
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (1280, 960));
    let mut colours: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 50, "{} colours", colours.len());
}
