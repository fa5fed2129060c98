//! One validation for every way in (issue 12). Before: replay event lines were not checked at
//! all (`speed_mps: Some(1e30)`, `inf`, `NaN`, an explosion of radius `inf`, a throw of radius
//! 1000 m hung or aborted the replay), the sandbox's tools made whatever event their
//! parameters said, and each reader had its own copy of the checks. Now every event, however
//! it comes in, goes through `SimEvent::check`, made of the same per-kind checks as the
//! scenario's fields; and text files are read bounded by what is read, with the position of
//! invalid UTF-8.

use dentlab::sandbox::tools::{Tool, ToolAction, ToolParams, act};
use dentlab::sandbox::view::Hit;
use dentlab::scenario::{ScenarioError, check_event_line, read_text_file, ron_options};
use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};
use std::path::Path;

/// The problems' paths of one replay `event` line's RON, under the standard configuration.
fn line_problems(ron: &str) -> Vec<String> {
    let e: SimEvent = ron_options().from_str(ron).expect("the line parses");
    let mut issues = Vec::new();
    e.check(&SimulationConfiguration::standard(), "line 7: event", &mut issues);
    issues.into_iter().map(|i| i.path).collect()
}

#[test]
fn replay_lines_with_huge_or_non_finite_values_are_refused_with_their_field() {
    let fire = |speed: &str| {
        format!(
            "FireProjectile((grid:0,origin_m:(0.0,3.1,3.1),direction:(1.0,0.0,0.0),\
             kind:\"large_caliber\",speed_mps:{speed}))"
        )
    };
    assert!(line_problems(&fire("None")).is_empty());
    assert!(line_problems(&fire("Some(300.0)")).is_empty());
    assert_eq!(line_problems(&fire("Some(1e30)")), ["line 7: event.speed_mps"]);
    assert_eq!(line_problems(&fire("Some(inf)")), ["line 7: event.speed_mps"]);
    assert_eq!(line_problems(&fire("Some(NaN)")), ["line 7: event.speed_mps"]);
    let explosion = |r: &str| {
        format!(
            "Explosion((grid:0,centre_m:(1.0,1.0,1.0),radius_m:{r},damage:10.0,\
             deformation_intensity:0.5,falloff:Linear))"
        )
    };
    assert!(line_problems(&explosion("10.0")).is_empty());
    assert_eq!(line_problems(&explosion("inf")), ["line 7: event.radius_m"]);
    let throw = "ThrowImpactor((grid:0,origin_m:(0.0,0.0,5.0),velocity_mps:(0.0,0.0,-10.0),\
                 mass_kg:100.0,radius_m:1000.0,restitution:0.0))";
    assert_eq!(line_problems(throw), ["line 7: event.radius_m"]);
    let grind = "Block((grid:0,cell:(-2147483648,0,0),action:Grind(-1e30)))";
    assert_eq!(line_problems(grind), ["line 7: event.cell", "line 7: event.action"]);
}

#[test]
fn a_bad_replay_line_is_an_error_naming_the_file_the_line_and_the_field() {
    let e: SimEvent = ron_options()
        .from_str("Explosion((grid:0,centre_m:(1.0,1.0,1.0),radius_m:inf,damage:-1.0,deformation_intensity:0.5,falloff:Linear))")
        .unwrap();
    let config = SimulationConfiguration::standard();
    let err = check_event_line(Path::new("run.replay"), 12, 7, &e, &config).unwrap_err();
    assert_eq!(
        err.to_string(),
        "run.replay:12:7: event.radius_m: inf must be a finite number in (0, 1000]; \
         event.damage: -1.0 must be a finite number in [0, 1000000000]"
    );
}

fn hit() -> Hit {
    Hit {
        grid: GridId(0),
        cell: IVec3::new(1, 1, 1),
        point: Vec3::new(0.5, 0.5, 0.0),
        normal: Vec3::NEG_Z,
        distance: 5.0,
    }
}

#[test]
fn sandbox_tools_refuse_what_a_scenario_would_refuse() {
    let config = SimulationConfiguration::standard();
    let eye = Vec3::new(0.5, 0.5, -5.0);
    let mut p = ToolParams::from_config(&config);
    assert!(matches!(act(Tool::Grind, &p, &hit(), eye, &config), ToolAction::Events(_)));
    p.grind = -1e30;
    match act(Tool::Grind, &p, &hit(), eye, &config) {
        ToolAction::Refused(why) => assert!(why.contains("Grind.action"), "{why}"),
        other => panic!("{other:?}"),
    }
    p.explosion_radius = f32::INFINITY;
    assert!(matches!(act(Tool::Explosion, &p, &hit(), eye, &config), ToolAction::Refused(_)));
    p.throw_radius_m = 1000.0;
    assert!(matches!(act(Tool::Throw, &p, &hit(), eye, &config), ToolAction::Refused(_)));
    p.projectile_speed = Some(1e30);
    assert!(matches!(act(Tool::Shoot, &p, &hit(), eye, &config), ToolAction::Refused(_)));
}

#[test]
fn a_text_file_is_read_no_further_than_its_limit_whatever_its_size_says() {
    // Files under /proc report a size of 0 and have content: only the read can tell.
    let p = Path::new("/proc/self/status");
    if p.exists() {
        match read_text_file(p, 10) {
            Err(ScenarioError::Io { message, .. }) => {
                assert_eq!(message, "is over the limit of 10 bytes")
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn invalid_utf8_is_reported_with_its_line_and_column() {
    let dir = std::env::temp_dir().join(format!("dentlab-issue-012-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bad.ron");
    std::fs::write(&p, b"(\n  name: \"\xc3\xa9t\xff\",\n)").unwrap();
    match read_text_file(&p, 1000) {
        Err(ScenarioError::Syntax { line, column, message, .. }) => {
            // Line 2: two spaces, `name: "`, é, t: the bad byte is the 12th character.
            assert_eq!((line, column), (2, 12), "{message}");
            assert!(message.contains("invalid UTF-8 at byte 14"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

/// A recorded replay with its first `event` line replaced by `line`.
fn replay_with_event(line: &str) -> String {
    let loaded =
        dentlab::scenario::load_scenario(Path::new("scenarios/explosion_near_hull.ron")).unwrap();
    let mut out = Vec::new();
    dentlab::replay::record_scenario(&loaded, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut done = false;
    text.lines()
        .map(|l| {
            if !done && l.starts_with("event ") {
                done = true;
                format!("event {line}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn a_replay_whose_event_line_would_hang_a_tick_is_refused_by_the_loader_and_the_binary() {
    let fire = "FireProjectile((grid:0,origin_m:(-50.0,3.1,3.1),direction:(1.0,0.0,0.0),\
                kind:\"large_caliber\",speed_mps:Some(1e30)))";
    let text = replay_with_event(fire);
    let line = text.lines().position(|l| l.starts_with("event ")).unwrap() + 1;
    let err = dentlab::replay::parse_replay(Path::new("r.replay"), &text).unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with(&format!("r.replay:{line}:7: event.speed_mps: ")), "{msg}");
    let path =
        std::env::temp_dir().join(format!("dentlab-issue12-event-{}.replay", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let t0 = std::time::Instant::now();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .arg("run")
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!(":{line}:7: event.speed_mps")), "{stderr}");
    assert!(t0.elapsed() < std::time::Duration::from_secs(20));
    let _ = std::fs::remove_file(&path);
}
