//! Replays that say what they are (issue 12). What broke: a replay had no end marker, so a file
//! cut by a killed process replayed as "reproduces every recorded hash" with no warning; a
//! corrupt line in the middle was called "truncated" and the rest silently dropped; tick
//! numbers were never checked; the truncation warning printed the whole cut line (20 MB) to
//! stderr; a scenario length that fell inside a multi-byte character panicked
//! (`&rest[..len]`). Now: version 2 (`dentlab-replay 2`, `hash-version N`, `end TICKS`),
//! version 1 still loads (with a warning), other versions are refused saying what is needed,
//! and every line out of place is an error `file:line:column: what was expected` (exit 2).

use dentlab::replay::{Ending, check_replay, load_replay, parse_replay, record_scenario};
use dentlab::scenario::load_scenario;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-issue12-versions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The small run of the version-1 fixture, recorded now (version 2).
fn recorded() -> String {
    let loaded = load_scenario(Path::new("tests/fixtures/configure_v1.ron")).unwrap();
    let mut out = Vec::new();
    record_scenario(&loaded, &mut out).unwrap();
    String::from_utf8(out).unwrap()
}

fn dentlab_run(path: &Path) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(path).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn error_of(text: &str) -> String {
    parse_replay(Path::new("r.replay"), text).unwrap_err().to_string()
}

/// The line (1-based) of the first line starting with `prefix`.
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines().position(|l| l.starts_with(prefix)).unwrap() + 1
}

#[test]
fn a_committed_version_1_replay_still_loads_and_checks_with_a_warning() {
    let path = Path::new("tests/fixtures/configure_v1.replay");
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.starts_with("dentlab-replay 1\nscenario 7439\n"), "the fixture is version 1");
    let r = load_replay(path).unwrap();
    assert_eq!((r.version, r.hash_version, r.ticks.len()), (1, 1, 10));
    assert_eq!(r.ending, Ending::Unmarked);
    // The hashes written by hand from the fixture: ticks 1, 2, 7, 8 and 10.
    let h: Vec<u64> = r.ticks.iter().map(|t| t.hash).collect();
    assert_eq!(h[0], 0xc727edbdba69c65f);
    assert_eq!(h[1], 0x9835867cd239ee76);
    assert_eq!(h[6], 0xf2e454f9745d97de);
    assert_eq!(h[7], 0xf186c7d16dbbc0cb);
    assert_eq!(h[9], 0xf186c7d16dbbc0cb);
    // Its configuration change is on tick 6, its inputs on ticks 2, 7 and 8.
    let changed: Vec<u64> = r.ticks.iter().filter(|t| t.config.is_some()).map(|t| t.tick).collect();
    assert_eq!(changed, vec![6]);
    let with_inputs: Vec<u64> =
        r.ticks.iter().filter(|t| !t.events.is_empty()).map(|t| t.tick).collect();
    assert_eq!(with_inputs, vec![2, 7, 8]);
    assert_eq!(check_replay(&r).unwrap().first_divergence, None);
    let (code, stdout, stderr) = dentlab_run(path);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("replay of 10 ticks reproduces every recorded hash"), "{stdout}");
    assert!(stderr.contains("version-1 replay has no end marker"), "{stderr}");
    assert!(stderr.contains("cannot prove it is whole"), "{stderr}");
}

#[test]
fn a_version_1_replay_that_tightens_the_limits_diverges_on_that_tick_and_says_why() {
    // Recorded by the version-1 writer from the scenario of `configure_v1.ron` with
    // `max_bone_offset_m: 0.05` in its `Configure` (lowered from 1.0 before tick 6). Since a
    // lowered limit is re-established over every stored bone on its own tick, tick 6 differs.
    let path = Path::new("tests/fixtures/tightened_v1.replay");
    let r = load_replay(path).unwrap();
    assert_eq!((r.version, r.ticks.len()), (1, 10));
    let d = check_replay(&r).unwrap().first_divergence.expect("the rule changed at tick 6");
    assert_eq!(d.0, 6);
    assert!(r.divergence_note(6).is_some());
    assert!(r.divergence_note(7).is_none(), "no change before tick 7");
    let (code, stdout, _) = dentlab_run(path);
    assert_eq!(code, Some(1), "{stdout}");
    assert!(stdout.contains("diverges at tick 6"), "{stdout}");
    assert!(stdout.contains("note: this version-1 replay lowers MaxBoneOffset"), "{stdout}");
    // The fixture that raises the limit instead replays whole (no note needed).
    let raised = load_replay(Path::new("tests/fixtures/configure_v1.replay")).unwrap();
    assert_eq!(raised.divergence_note(6), None);
}

#[test]
fn a_replay_is_written_as_version_2_with_its_hash_version_and_an_end_marker() {
    let text = recorded();
    assert!(text.starts_with("dentlab-replay 2\nhash-version 2\nscenario "), "{}", &text[..60]);
    assert!(text.ends_with(" 0\nend 10\n"), "{}", &text[text.len() - 80..]);
    let r = parse_replay(Path::new("r.replay"), &text).unwrap();
    assert_eq!((r.version, r.hash_version, r.ending.clone()), (2, 2, Ending::Whole));
    assert_eq!(r.warning(), None);
    // The same ticks as the version-1 recording of the same run. Its `config` line holds
    // every section, so the default types added since (the missile and its warhead, issue
    // 13) are in it: left out to compare.
    let v1 = load_replay(Path::new("tests/fixtures/configure_v1.replay")).unwrap();
    // Its hashes are state-hash version 2's (issue 13): every tick's differs from version 1's.
    let mut ticks = r.ticks.clone();
    for (t, old) in ticks.iter_mut().zip(&v1.ticks) {
        assert_ne!(t.hash, old.hash, "tick {}", t.tick);
        t.hash = old.hash;
    }
    for c in ticks.iter_mut().filter_map(|t| t.config.as_mut()) {
        c.explosion.types.retain(|x| x.name != "missile_warhead");
        c.projectiles.definitions.retain(|d| d.name != "missile");
    }
    assert_eq!(ticks, v1.ticks);
    assert_eq!(check_replay(&r).unwrap().first_divergence, None);
}

#[test]
fn other_versions_are_refused_saying_which_version_is_needed() {
    let text = recorded();
    let newer = text.replacen("dentlab-replay 2", "dentlab-replay 3", 1);
    let e = error_of(&newer);
    assert!(e.starts_with("r.replay:1:16: "), "{e}");
    assert!(e.contains("version 3") && e.contains("versions 1 and 2"), "{e}");
    assert!(e.contains("newer dentlab is needed"), "{e}");
    let hash = text.replacen("hash-version 2", "hash-version 3", 1);
    let e = error_of(&hash);
    assert!(e.starts_with("r.replay:2:14: "), "{e}");
    assert!(e.contains("state-hash version 3") && e.contains("versions 1 and 2"), "{e}");
    assert!(e.contains("a newer dentlab is needed"), "{e}");
    // Through the command line: exit 2, the file and line named.
    let path = tmp("v3.replay");
    std::fs::write(&path, &newer).unwrap();
    let (code, _, stderr) = dentlab_run(&path);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains(&format!("{}:1:16:", path.display())), "{stderr}");
    // A version-2 file without its hash version says what it expected there.
    let e = error_of(&text.replacen("hash-version 2\n", "", 1));
    assert!(e.starts_with("r.replay:2:1: expected `hash-version N`"), "{e}");
}

#[test]
fn a_replay_without_its_end_marker_is_cut_off_after_its_last_whole_tick() {
    let text = recorded();
    let no_end = text.strip_suffix("end 10\n").unwrap();
    let r = parse_replay(Path::new("r.replay"), no_end).unwrap();
    assert_eq!(r.ticks.len(), 10);
    let w = r.warning().unwrap();
    assert!(w.starts_with("cut off after tick 10 (line "), "{w}");
    assert!(w.contains("no end marker"), "{w}");
    // Cut inside the header of tick 8: ticks 1 to 7 remain.
    let at = text.find("\ntick 8 ").unwrap() + 8;
    let r = parse_replay(Path::new("r.replay"), &text[..at]).unwrap();
    assert_eq!(r.ticks.len(), 7);
    assert!(r.warning().unwrap().starts_with("cut off after tick 7"), "{:?}", r.warning());
    assert_eq!(check_replay(&r).unwrap().first_divergence, None);
    // Cut after the header of tick 8, before its event: the same.
    let at = text.find("\ntick 8 ").unwrap() + 1;
    let at = at + text[at..].find('\n').unwrap() + 1;
    let r = parse_replay(Path::new("r.replay"), &text[..at]).unwrap();
    let w = r.warning().unwrap();
    assert!(w.starts_with("cut off after tick 7") && w.contains("0 of its 1 events"), "{w}");
    // Cut after a `config` line: the change had no tick yet.
    let at = text.find("\ntick 6 ").unwrap() + 1;
    let r = parse_replay(Path::new("r.replay"), &text[..at]).unwrap();
    assert_eq!(r.ticks.len(), 5);
    assert!(r.warning().unwrap().contains("configuration change with no tick"));
    // Through the command line: a warning, exit 0.
    let path = tmp("cut.replay");
    std::fs::write(&path, no_end).unwrap();
    let (code, stdout, stderr) = dentlab_run(&path);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("cut off after tick 10"), "{stderr}");
    assert!(stdout.contains("replay of 10 ticks reproduces"), "{stdout}");
}

#[test]
fn a_cut_anywhere_in_the_ticks_loads_a_prefix_of_them_and_never_fails() {
    let text = recorded();
    let whole = parse_replay(Path::new("r.replay"), &text).unwrap();
    let body = text.find("\ntick 1 ").unwrap() + 1;
    for at in (body..text.len()).step_by(7).chain([text.len() - 1]) {
        let r = parse_replay(Path::new("r.replay"), &text[..at])
            .unwrap_or_else(|e| panic!("cut at byte {at}: {e}"));
        assert!(r.is_cut_off(), "cut at byte {at}");
        assert_eq!(r.ticks[..], whole.ticks[..r.ticks.len()], "cut at byte {at}");
    }
}

#[test]
fn the_warning_for_a_huge_cut_line_is_short() {
    let text = recorded();
    let no_end = text.strip_suffix("end 10\n").unwrap();
    // A cut-off line of 20 MB (a runaway writer, a corrupt disk).
    let huge = format!("{no_end}tick 11 {}", "7".repeat(20 << 20));
    let path = tmp("huge.replay");
    std::fs::write(&path, huge).unwrap();
    let (code, _, stderr) = dentlab_run(&path);
    assert_eq!(code, Some(0), "{}", &stderr[..stderr.len().min(500)]);
    assert!(stderr.contains("cut off after tick 10"), "{}", &stderr[..stderr.len().min(500)]);
    assert!(stderr.len() < 400, "{} bytes of warning", stderr.len());
    assert!(stderr.contains(&format!("{} bytes", 8 + (20 << 20))), "{stderr}");
}

#[test]
fn a_malformed_line_in_the_middle_is_an_error_naming_its_line() {
    let text = recorded();
    // A tick header without its hash.
    let l = line_of(&text, "tick 4 ");
    let tick4 = text.lines().nth(l - 1).unwrap();
    let bad = text.replacen(tick4, "tick 4 0", 1);
    let e = error_of(&bad);
    assert!(e.starts_with(&format!("r.replay:{l}:1: expected `tick N HASH EVENTS`")), "{e}");
    // A hash that is not one.
    let bad = text.replacen(tick4, "tick 4 0x98358g7cd239ee76 0", 1);
    let e = error_of(&bad);
    assert!(e.starts_with(&format!("r.replay:{l}:8: expected a state hash")), "{e}");
    // An event line that does not parse: the column of the RON error.
    let l = line_of(&text, "event ");
    let ev = text.lines().nth(l - 1).unwrap();
    let broken = ev.replacen("(", "((", 1);
    let e = error_of(&text.replacen(ev, &broken, 1));
    assert!(e.starts_with(&format!("r.replay:{l}:")), "{e}");
    assert!(e.contains("unreadable event of tick 2"), "{e}");
    // A line that is none of the known kinds.
    let bad = text.replacen("tick 5 ", "tock 5 ", 1);
    let e = error_of(&bad);
    let l = line_of(&text, "tick 5 ");
    assert!(e.starts_with(&format!("r.replay:{l}:1: expected")), "{e}");
    // An event line missing where the header promised one.
    let l = line_of(&text, "event ");
    let lines: Vec<&str> = text.lines().collect();
    let without: String = lines
        .iter()
        .enumerate()
        .filter(|(i, _)| *i + 1 != l)
        .map(|(_, s)| format!("{s}\n"))
        .collect();
    let e = error_of(&without);
    assert!(
        e.starts_with(&format!(
            "r.replay:{l}:1: expected `event RON` (event 1 of the 1 of tick 2)"
        )),
        "{e}"
    );
    // Through the command line: exit 2 and no replaying.
    let path = tmp("corrupt.replay");
    std::fs::write(&path, &bad).unwrap();
    let (code, stdout, stderr) = dentlab_run(&path);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        stderr.starts_with(&format!("error: {}:{}:1:", path.display(), line_of(&text, "tick 5 "))),
        "{stderr}"
    );
}

#[test]
fn tick_numbers_must_follow_each_other() {
    let text = recorded();
    let l = line_of(&text, "tick 4 ");
    // A gap: tick 3, then 5.
    let gap = text.replacen("tick 4 ", "tick 5 ", 1);
    let e = error_of(&gap);
    assert!(
        e.starts_with(&format!(
            "r.replay:{l}:6: tick numbers follow each other: expected tick 4, found 5"
        )),
        "{e}"
    );
    // A repeat.
    let again = text.replacen("tick 4 ", "tick 3 ", 1);
    let e = error_of(&again);
    assert!(e.contains(&format!(":{l}:6: ")) && e.contains("expected tick 4, found 3"), "{e}");
    // Not from 1.
    let l = line_of(&text, "tick 1 ");
    let e = error_of(&text.replacen("tick 1 ", "tick 0 ", 1));
    assert!(
        e.starts_with(&format!("r.replay:{l}:6: ")) && e.contains("expected tick 1, found 0"),
        "{e}"
    );
    // The end marker must count the ticks there are, and end the file.
    let e = error_of(&text.replacen("end 10\n", "end 11\n", 1));
    assert!(e.contains("the end marker says 11 ticks, the replay holds 10"), "{e}");
    let e = error_of(&format!("{text}tick 11 0xf186c7d16dbbc0cb 0\n"));
    let l = text.lines().count() + 1;
    assert!(e.starts_with(&format!("r.replay:{l}:1: nothing may follow the end marker")), "{e}");
}

#[test]
fn a_scenario_length_inside_a_multibyte_character_is_an_error_not_a_panic() {
    // The scenario's name holds `é` (2 bytes); the length says to cut after its first byte.
    let scenario = r#"(name: "é", grids: [(blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))])], ticks: 1)"#;
    let cut = scenario.find('é').unwrap() + 1;
    for version in ["dentlab-replay 1\n", "dentlab-replay 2\nhash-version 1\n"] {
        let text = format!("{version}scenario {cut}\n{scenario}\n");
        let e = error_of(&text);
        let header = version.lines().count() + 1;
        assert!(e.starts_with(&format!("r.replay:{header}:10: ")), "{e}");
        assert!(e.contains("inside a character"), "{e}");
    }
    // A length past the end of the file.
    let text = format!("dentlab-replay 2\nhash-version 1\nscenario 100000\n{scenario}\n");
    assert!(error_of(&text).contains("ends inside its scenario"));
    // Through the command line, a file cut inside a character: exit 2 for the header, and a
    // cut like any other when it is the last line's.
    let path = tmp("multibyte.replay");
    std::fs::write(
        &path,
        format!("dentlab-replay 2\nhash-version 1\nscenario {cut}\n{scenario}\n"),
    )
    .unwrap();
    let (code, _, stderr) = dentlab_run(&path);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains(&format!("{}:3:10:", path.display())), "{stderr}");
    let whole = recorded().into_bytes();
    let mut cut_in_char = whole[..whole.len() - "end 10\n".len()].to_vec();
    cut_in_char.extend_from_slice("tick 11 é".as_bytes());
    cut_in_char.pop();
    std::fs::write(&path, &cut_in_char).unwrap();
    let (code, _, stderr) = dentlab_run(&path);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("cut off after tick 10"), "{stderr}");
    // Bytes that are not UTF-8 in the middle: an error naming where.
    let mut bad = whole.clone();
    let at = recorded().find("\ntick 3 ").unwrap() + 3;
    bad[at] = 0xff;
    let l = line_of(&recorded(), "tick 3 ");
    let e =
        dentlab::replay::parse_replay_bytes(Path::new("r.replay"), &bad).unwrap_err().to_string();
    assert_eq!(e, format!("r.replay:{l}:3: expected UTF-8 text"));
}

/// `text` with its embedded scenario edited (and its length set to match).
fn with_scenario(text: &str, edit: impl Fn(&str) -> String) -> String {
    let (head, rest) = text.split_once("\nscenario ").unwrap();
    let (len, rest) = rest.split_once('\n').unwrap();
    let len: usize = len.parse().unwrap();
    let s = edit(&rest[..len]);
    format!("{head}\nscenario {}\n{s}{}", s.len(), &rest[len..])
}

#[test]
fn a_syntax_error_in_the_embedded_scenario_names_the_replays_own_line() {
    let text = recorded();
    let l = line_of(&text, "    tick_rate: ");
    let e = error_of(&with_scenario(&text, |s| {
        s.replacen("    tick_rate: 60,", "    tick_rat: 60,", 1)
    }));
    assert!(e.starts_with(&format!("r.replay:{l}:5: in the replay's scenario: ")), "{e}");
    // A replay carries its configuration inline, never in a file it would read.
    let e = error_of(&with_scenario(&text, |s| {
        s.replacen("config_file: None", "config_file: Some(\"/dev/zero\")", 1)
    }));
    assert!(e.contains("config_file") && e.contains("inline"), "{e}");
}

#[test]
fn only_regular_files_are_taken_for_replays() {
    let path = tmp("is.replay");
    std::fs::write(&path, "dentlab-replay 9\n").unwrap();
    assert!(dentlab::replay::is_replay(&path), "any version: the loader says what is needed");
    assert!(!dentlab::replay::is_replay(Path::new("/dev/zero")));
    assert!(!dentlab::replay::is_replay(Path::new("scenarios")));
    assert!(!dentlab::replay::is_replay(Path::new("scenarios/sandbox.ron")));
}

#[test]
fn a_version_2_replay_recorded_under_state_hash_1_checks_against_version_1() {
    // The version-1 fixture's ticks under a version-2 header that says `hash-version 1` (as
    // this format was written before state-hash version 2) and its end marker: its hashes are
    // compared under version 1, so it reproduces; the same file claiming version 2 does not.
    let text = std::fs::read_to_string("tests/fixtures/configure_v1.replay").unwrap();
    let v2 = format!(
        "{}end 10\n",
        text.replacen("dentlab-replay 1\n", "dentlab-replay 2\nhash-version 1\n", 1)
    );
    let r = parse_replay(Path::new("r.replay"), &v2).unwrap();
    assert_eq!((r.version, r.hash_version, r.ending.clone()), (2, 1, Ending::Whole));
    assert_eq!(check_replay(&r).unwrap().first_divergence, None);
    let path = tmp("hash1.replay");
    std::fs::write(&path, &v2).unwrap();
    let (code, stdout, stderr) = dentlab_run(&path);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("replay of 10 ticks reproduces every recorded hash"), "{stdout}");
    let claimed = v2.replacen("hash-version 1", "hash-version 2", 1);
    let r = parse_replay(Path::new("r.replay"), &claimed).unwrap();
    let (tick, want, _) = check_replay(&r).unwrap().first_divergence.unwrap();
    assert_eq!((tick, want), (1, 0xc727edbdba69c65f));
}
