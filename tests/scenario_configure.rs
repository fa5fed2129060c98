//! `Configure` events: a configuration change at tick T is part of the timeline. It changes
//! nothing before T and the run from T on; it survives a replay (a `config` line) and reports
//! its syntax and semantic errors like every other event.

use dentlab::replay::{check_replay, load_replay, record_scenario};
use dentlab::runner::{RunOptions, run_scenario};
use dentlab::scenario::{ScenarioError, ScenarioEvent, parse_scenario};
use std::path::{Path, PathBuf};

/// Two destructions, at ticks 1 and 6; `{configure}` is spliced into the timeline between.
fn scenario(configure: &str) -> String {
    format!(
        r#"(
    name: "configure",
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (6, 6, 3))])],
    events: [
        (tick: 1, event: DestroyByDamage(cell: (9, 9, 9))),
{configure}
        (tick: 6, event: DestroyByDamage(cell: (13, 13, 9))),
        (tick: 7, event: Explosion(at: (3.0, 3.0, 4.0), kind: "grenade")),
    ],
    ticks: 10,
)"#
    )
}

const CONFIGURE_AT_5: &str = r#"        (tick: 5, event: Configure(config: (
            bone_deformation: (max_bone_offset_m: 0.05),
            random_deformation: (min_intensity: 0.0, max_intensity: 0.0),
        ))),"#;

fn hashes(text: &str) -> Vec<(u64, u64)> {
    let loaded = parse_scenario(Path::new("configure.ron"), text).unwrap();
    run_scenario(&loaded, &RunOptions { hash_every: Some(1), ..Default::default() })
        .unwrap()
        .hashes
        .into_iter()
        .filter(|(t, _)| *t > 0)
        .collect()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-configure-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn a_configure_event_changes_the_hash_from_its_tick_on_and_not_before() {
    let plain = hashes(&scenario(""));
    let configured = hashes(&scenario(CONFIGURE_AT_5));
    assert_eq!(plain.len(), 10);
    assert_eq!(configured.len(), 10);
    // Hash after tick k (1-based): ticks 1..=5 (0-based 0..=4) move bones the same way; the
    // change applies at 0-based tick 5 (the 6th) and lowers `MaxBoneOffset`, which clamps
    // every stored bone at once (spec §2, issue 12); tick 6 destroys under it.
    for k in 0..5 {
        assert_eq!(plain[k], configured[k], "before the change, tick {}", plain[k].0);
    }
    for k in 5..10 {
        assert_ne!(plain[k].1, configured[k].1, "after the change, tick {}", plain[k].0);
    }
}

#[test]
fn a_configure_event_replays_from_its_config_line_at_every_tick() {
    let text = scenario(CONFIGURE_AT_5);
    let path = tmp("configure.ron");
    std::fs::write(&path, &text).unwrap();
    let loaded = dentlab::scenario::load_scenario(&path).unwrap();
    let rec = tmp("configure.replay");
    record_scenario(&loaded, std::fs::File::create(&rec).unwrap()).unwrap();
    let journal = std::fs::read_to_string(&rec).unwrap();
    // One `config` line, just before the header of tick 6 (the tick at 0-based index 5).
    let lines: Vec<&str> = journal.lines().collect();
    let at: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].starts_with("config ")).collect();
    assert_eq!(at.len(), 1, "{journal}");
    assert!(lines[at[0] + 1].starts_with("tick 6 "), "{}", lines[at[0] + 1]);
    let replay = load_replay(&rec).unwrap();
    assert_eq!(replay.ending, dentlab::replay::Ending::Whole);
    let changed: Vec<u64> =
        replay.ticks.iter().filter(|t| t.config.is_some()).map(|t| t.tick).collect();
    assert_eq!(changed, vec![6]);
    assert_eq!(replay.ticks[5].config.as_ref().unwrap().bone_deformation.max_bone_offset_m, 0.05);
    // Every tick's hash: the replay's equal the scenario run's.
    let run = hashes(&text);
    let recorded: Vec<(u64, u64)> = replay.ticks.iter().map(|t| (t.tick, t.hash)).collect();
    assert_eq!(recorded, run);
    let check = check_replay(&replay).unwrap();
    assert_eq!((check.ticks, check.first_divergence), (10, None));
    // Without the `config` line the replay no longer reproduces the run, from the tick the
    // change applies on (its lower `MaxBoneOffset` clamps the bones at once).
    let stripped: String =
        lines.iter().filter(|l| !l.starts_with("config ")).map(|l| format!("{l}\n")).collect();
    let bad = tmp("stripped.replay");
    std::fs::write(&bad, stripped).unwrap();
    let check = check_replay(&load_replay(&bad).unwrap()).unwrap();
    assert_eq!(check.first_divergence.map(|d| d.0), Some(6));
    // An unreadable `config` line is an error saying where (file:line:column).
    let broken = journal.replace("config (", "config (nonsense: 1, ");
    let bad = tmp("broken.replay");
    std::fs::write(&bad, broken).unwrap();
    let why = load_replay(&bad).unwrap_err().to_string();
    assert!(why.starts_with(&format!("{}:{}:", bad.display(), at[0] + 1)), "{why}");
    assert!(why.contains("nonsense"), "{why}");
}

#[test]
fn a_syntax_error_in_a_configure_event_reports_file_line_column() {
    // Line 6 of the file: `max_bone_ofset_m` is no field of `bone_deformation`.
    let typo = CONFIGURE_AT_5.replace("max_bone_offset_m", "max_bone_ofset_m");
    let text = scenario(&typo);
    let line = text.lines().position(|l| l.contains("max_bone_ofset_m")).unwrap() + 1;
    let col = text.lines().nth(line - 1).unwrap().find("max_bone_ofset_m").unwrap() + 1;
    match parse_scenario(Path::new("configure.ron"), &text) {
        Err(e @ ScenarioError::Syntax { .. }) => {
            let ScenarioError::Syntax { line: l, column, ref message, .. } = e else {
                unreachable!()
            };
            assert_eq!(l, line, "{message}");
            assert!(column >= col, "{column} < {col}: {message}");
            assert!(message.contains("max_bone_ofset_m"), "{message}");
            assert!(e.to_string().starts_with(&format!("configure.ron:{line}:")), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // A missing parenthesis too.
    let open = CONFIGURE_AT_5.replace("))),", ")),");
    assert!(matches!(
        parse_scenario(Path::new("configure.ron"), &scenario(&open)),
        Err(ScenarioError::Syntax { .. })
    ));
}

#[test]
fn an_invalid_configure_event_is_listed_with_its_field_path() {
    let bad = CONFIGURE_AT_5.replace("0.05", "-1.0");
    let Err(ScenarioError::Invalid { issues, .. }) =
        parse_scenario(Path::new("configure.ron"), &scenario(&bad))
    else {
        panic!("expected invalid")
    };
    let paths: Vec<&str> = issues.iter().map(|i| i.path.as_str()).collect();
    assert!(
        paths.contains(&"events[1].event.config.bone_deformation.max_bone_offset_m"),
        "{paths:?}"
    );
    // Past the run's end, like every event.
    let late = CONFIGURE_AT_5.replace("tick: 5", "tick: 50");
    let text =
        scenario(&late).replace("(tick: 6,", "(tick: 50,").replace("(tick: 7,", "(tick: 50,");
    let Err(ScenarioError::Invalid { issues, .. }) =
        parse_scenario(Path::new("configure.ron"), &text)
    else {
        panic!("expected invalid")
    };
    assert!(issues.iter().any(|i| i.path == "events[1].tick"), "{issues:?}");
}

#[test]
fn events_after_a_configure_event_resolve_their_types_under_it() {
    // A grenade made bigger from tick 5: the explosion at tick 7 takes the new radius. (The
    // section is replaced whole, so it keeps the type the default missile's warhead names.)
    let bigger = r#"        (tick: 5, event: Configure(config: (explosion: (types: [
            (name: "grenade", radius_m: 9.0, damage: 10.0, deformation_intensity: 0.2, falloff: Linear),
            (name: "missile_warhead", radius_m: 4.0, damage: 400.0, deformation_intensity: 0.3),
        ])))),"#;
    let text = scenario(bigger);
    let loaded = parse_scenario(Path::new("configure.ron"), &text).unwrap();
    assert!(matches!(loaded.scenario.events[1].event, ScenarioEvent::Configure { .. }));
    let built = dentlab::scenario::build_simulation(&loaded, None).unwrap();
    assert_eq!(built.configs.len(), 1);
    let radius = built.timeline.iter().find_map(|(_, e)| match e {
        dentlab_systems::prelude::SimEvent::Explosion(x) => Some(x.radius_m),
        _ => None,
    });
    assert_eq!(radius, Some(9.0));
    // An event of the same tick listed before the change runs under it too (the change
    // applies at the start of its tick).
    let before = format!(
        "        (tick: 5, event: Explosion(at: (3.0, 3.0, 4.0), kind: \"grenade\")),\n{bigger}"
    );
    let loaded = parse_scenario(Path::new("configure.ron"), &scenario(&before)).unwrap();
    let built = dentlab::scenario::build_simulation(&loaded, None).unwrap();
    let radii: Vec<(u64, f32)> = built
        .timeline
        .iter()
        .filter_map(|(t, e)| match e {
            dentlab_systems::prelude::SimEvent::Explosion(x) => Some((*t, x.radius_m)),
            _ => None,
        })
        .collect();
    assert_eq!(radii, vec![(5, 9.0), (7, 9.0)]);
    // And an unknown explosion type after a change that removes it is an error at that event.
    let none = r#"        (tick: 5, event: Configure(config: (explosion: (types: [
            (name: "mine", radius_m: 2.0, damage: 10.0, deformation_intensity: 0.2, falloff: Linear),
        ])))),"#;
    let Err(ScenarioError::Invalid { issues, .. }) =
        parse_scenario(Path::new("configure.ron"), &scenario(none))
    else {
        panic!("expected invalid")
    };
    assert!(issues.iter().any(|i| i.path == "events[3].event.kind"), "{issues:?}");
}
