//! Batch runs (issue 18): `verify` and `sweep` on several threads (`--jobs N`) report the
//! same text and JSON as on one, apart from the timing figures (checked with 1, 2 and 8);
//! `--shard I/N` splits the sorted scenario list or the seed range (item k to shard
//! k mod N + 1), and `dentlab merge` of a 3-shard run's `--json` files gives the report and
//! the JSON of one run; merge refuses files that are not the shards of one run (exit 2,
//! naming the file); a stop flag (what Ctrl+C sets) ends the runs at a tick boundary with a
//! partial report that says so (exit 130).

use dentlab::batch::sweep::run_sweep;
use dentlab::batch::verify::run_verify;
use dentlab::batch::{Shard, Workers};
use dentlab::runner::run_until;
use dentlab::scenario::{build_simulation, load_scenario};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};

/// Cheap shipped scenarios, sorted as `find_scenarios` sorts them.
const SCENARIOS: [&str; 5] = [
    "scenarios/aligned_corner.ron",
    "scenarios/hole_in_wall.ron",
    "scenarios/interior_block.ron",
    "scenarios/padded_corner.ron",
    "scenarios/repair.ron",
];

/// A small scenario whose random pass spreads the bones: a destroyed block inside a slab.
const SWEPT: &str = "scenarios/interior_block.ron";

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-issue-018-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn dentlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dentlab")).args(args).stdin(Stdio::null()).output().unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The text with its timing figures (`(N ticks, R ticks/s)`) blanked.
fn without_timing_text(text: &str) -> String {
    text.lines()
        .map(|l| match l.rfind(" ticks, ") {
            Some(at) if l.ends_with(" ticks/s)") => format!("{} ticks, R ticks/s)", &l[..at]),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The JSON with every `timing` object taken out.
fn without_timing(json: &str) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.remove("timing");
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_str(json).unwrap();
    strip(&mut v);
    v
}

fn files() -> Vec<PathBuf> {
    SCENARIOS.iter().map(PathBuf::from).collect()
}

#[test]
fn verify_reports_the_same_text_and_json_on_1_2_and_8_threads() {
    let never = AtomicBool::new(false);
    let runs: Vec<_> = [1, 2, 8]
        .into_iter()
        .map(|jobs| {
            let mut lines = Vec::new();
            let run =
                run_verify(&files(), Shard::WHOLE, &Workers::new(jobs).unwrap(), &never, |e| {
                    lines.push(e.line())
                });
            (lines.join("\n") + "\n" + &run.totals_text(), run)
        })
        .collect();
    let (text, one) = &runs[0];
    // Five shipped scenarios, all passing, in list order.
    assert_eq!(one.entries.iter().map(|e| e.index).collect::<Vec<_>>(), [0, 1, 2, 3, 4]);
    assert!(text.ends_with("5 passed, 0 failed, 0 invalid\n"), "{text}");
    assert_eq!(one.exit_code(), 0);
    for (t, r) in &runs[1..] {
        assert_eq!(without_timing_text(t), without_timing_text(text));
        assert_eq!(without_timing(&r.to_json()), without_timing(&one.to_json()));
    }
}

#[test]
fn sweep_statistics_are_the_same_on_1_2_and_8_threads() {
    let loaded = load_scenario(Path::new(SWEPT)).unwrap();
    let never = AtomicBool::new(false);
    let runs: Vec<_> = [1, 2, 8]
        .into_iter()
        .map(|jobs| {
            let w = Workers::new(jobs).unwrap();
            run_sweep(&loaded, 12, Shard::WHOLE, &w, &never, |_| {}).unwrap()
        })
        .collect();
    let one = &runs[0];
    assert_eq!(one.runs, 12);
    assert!(!one.partial);
    assert!(one.spreads().iter().any(|b| b.spread_m > 0.0), "the random pass spreads some bone");
    for r in &runs[1..] {
        assert_eq!(r.bones, one.bones, "exact sums, bit for bit");
        assert_eq!(r.report(15), one.report(15));
        assert_eq!(without_timing(&r.to_json()), without_timing(&one.to_json()));
    }
    // The one-thread library call (`runner::sweep`) gives the same statistics.
    assert_eq!(dentlab::runner::sweep(&loaded, 12).unwrap(), one.spreads());
}

#[test]
fn a_three_shard_verify_merged_equals_one_run() {
    let dir = temp_dir("verify-shards");
    let mut args: Vec<&str> = vec!["verify", "--jobs", "2"];
    args.extend(SCENARIOS);
    let whole_json = dir.join("whole.json");
    let mut whole_args = args.clone();
    whole_args.extend(["--json", s(&whole_json)]);
    let whole = dentlab(&whole_args);
    assert_eq!(whole.status.code(), Some(0), "{}", stderr(&whole));
    let mut shards = Vec::new();
    for i in 1..=3 {
        let out = dir.join(format!("shard{i}.json"));
        let shard = format!("{i}/3");
        let mut a = args.clone();
        a.extend(["--shard", &shard, "--json", s(&out)]);
        let o = dentlab(&a);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        // 5 scenarios in 3 shards: 1/3 runs items 0 and 3, 2/3 items 1 and 4, 3/3 item 2.
        let want = [2, 2, 1][i - 1];
        assert!(
            stdout(&o).contains(&format!("shard {i}/3: {want} of 5 scenarios")),
            "{}",
            stdout(&o)
        );
        assert_eq!(stdout(&o).matches("ok      ").count(), want);
        shards.push(out);
    }
    assert!(
        stdout(&dentlab(&["verify", "--shard", "1/3", SCENARIOS[0], SCENARIOS[1]]))
            .contains(&format!("ok      {}", SCENARIOS[0]))
    );
    let merged_json = dir.join("merged.json");
    // The shards in any order.
    let m = dentlab(&["merge", s(&shards[2]), s(&shards[0]), s(&shards[1]), "-o", s(&merged_json)]);
    assert_eq!(m.status.code(), Some(0), "{}", stderr(&m));
    let (mt, wt) = (stdout(&m), stdout(&whole));
    assert_eq!(
        without_timing_text(&mt.replace(s(&merged_json), "OUT")),
        without_timing_text(&wt.replace(s(&whole_json), "OUT"))
    );
    assert!(mt.contains("5 passed, 0 failed, 0 invalid"), "{mt}");
    let merged = std::fs::read_to_string(&merged_json).unwrap();
    let whole = std::fs::read_to_string(&whole_json).unwrap();
    assert_eq!(without_timing(&merged), without_timing(&whole));
    let v: serde_json::Value = serde_json::from_str(&merged).unwrap();
    assert_eq!(v["shard"], serde_json::json!({ "index": 1, "count": 1 }));
    assert_eq!(v["results"][1]["path"], SCENARIOS[1]);
    assert_eq!(v["results"][1]["ok"], true);
    assert_eq!(v["totals"]["passed"], 5);
}

#[test]
fn a_three_shard_sweep_merged_equals_one_run() {
    let dir = temp_dir("sweep-shards");
    let whole_json = dir.join("whole.json");
    let whole =
        dentlab(&["sweep", SWEPT, "--seeds", "12", "--jobs", "2", "--json", s(&whole_json)]);
    assert_eq!(whole.status.code(), Some(0), "{}", stderr(&whole));
    let mut shards = Vec::new();
    for i in 1..=3 {
        let out = dir.join(format!("shard{i}.json"));
        let shard = format!("{i}/3");
        let o = dentlab(&["sweep", SWEPT, "--seeds", "12", "--shard", &shard, "--json", s(&out)]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        // 12 seeds from 3 in 3 shards: 4 each (shard 2/3: seeds 4, 7, 10, 13).
        assert!(
            stdout(&o).contains(&format!("4 of 12 seeds from 3 (shard {i}/3)")),
            "{}",
            stdout(&o)
        );
        shards.push(out);
    }
    let merged_json = dir.join("merged.json");
    let m = dentlab(&["merge", s(&shards[0]), s(&shards[1]), s(&shards[2]), "-o", s(&merged_json)]);
    assert_eq!(m.status.code(), Some(0), "{}", stderr(&m));
    assert_eq!(
        stdout(&m).replace(s(&merged_json), "OUT"),
        stdout(&whole).replace(s(&whole_json), "OUT")
    );
    assert!(stdout(&m).starts_with("interior block: 12 seeds from 3, "), "{}", stdout(&m));
    let merged = std::fs::read_to_string(&merged_json).unwrap();
    let whole = std::fs::read_to_string(&whole_json).unwrap();
    assert_eq!(without_timing(&merged), without_timing(&whole));
    let v: serde_json::Value = serde_json::from_str(&merged).unwrap();
    assert_eq!(v["runs"], 12);
    assert_eq!(v["scenario"]["seeds"], 12);
    assert!(v["bones"][0]["sum_m"][0].as_str().unwrap().contains("0x"));
}

/// Writes `text` to `dir/name`.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Asserts exit 2 and an error that contains every one of `want`.
fn refused(o: &Output, want: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "stdout: {}\nstderr: {}", stdout(o), stderr(o));
    for w in want {
        assert!(stderr(o).contains(w), "missing {w:?} in:\n{}", stderr(o));
    }
}

#[test]
fn merge_refuses_files_that_are_not_the_shards_of_one_run() {
    let dir = temp_dir("merge-refusals");
    let shard = |name: &str, args: &[&str]| {
        let out = dir.join(name);
        let mut a = args.to_vec();
        a.extend(["--json", s(&out)]);
        let o = dentlab(&a);
        assert!(matches!(o.status.code(), Some(0)), "{}", stderr(&o));
        out
    };
    let v1 = shard("v1.json", &["verify", "--shard", "1/2", SCENARIOS[0], SCENARIOS[1]]);
    let v2 = shard("v2.json", &["verify", "--shard", "2/2", SCENARIOS[0], SCENARIOS[1]]);
    let other = shard("other.json", &["verify", "--shard", "2/2", SCENARIOS[0], SCENARIOS[2]]);
    let thirds = shard("thirds.json", &["verify", "--shard", "2/3", SCENARIOS[0], SCENARIOS[1]]);
    let sw = shard("sweep.json", &["sweep", SWEPT, "--seeds", "2", "--shard", "2/2"]);
    let sw_more = shard("sweep3.json", &["sweep", SWEPT, "--seeds", "3", "--shard", "1/2"]);
    // The two halves merge.
    let ok = dentlab(&["merge", s(&v1), s(&v2)]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    assert!(stdout(&ok).contains("2 passed, 0 failed, 0 invalid"));
    refused(&dentlab(&["merge", s(&v1)]), &["shard(s) 2/2 missing", "v1.json is 1/2"]);
    refused(&dentlab(&["merge", s(&v1), s(&v1)]), &["v1.json: shard 1/2 again (also "]);
    refused(
        &dentlab(&["merge", s(&v1), s(&other)]),
        &["other.json: not a shard of the same run as ", "another list of scenarios"],
    );
    refused(&dentlab(&["merge", s(&v1), s(&thirds)]), &["thirds.json: shard 2/3, but "]);
    refused(&dentlab(&["merge", s(&v1), s(&sw)]), &["sweep.json: sweep results, but "]);
    refused(
        &dentlab(&["merge", s(&sw_more), s(&sw)]),
        &["sweep.json: not a shard of the same run as ", "2 seeds from 3 (", "not 3 from 3"],
    );
    // Not result files at all, and damaged ones: the file, and the line or field.
    let text = write(&dir, "text.json", "hello");
    refused(&dentlab(&["merge", s(&text)]), &["text.json: expected value at line 1 column 1"]);
    let array = write(&dir, "array.json", "[1, 2]");
    refused(&dentlab(&["merge", s(&array)]), &["array.json: not a result file of dentlab"]);
    let original = std::fs::read_to_string(&sw).unwrap();
    let newer =
        write(&dir, "newer.json", &original.replacen("\"version\": 1", "\"version\": 9", 1));
    refused(&dentlab(&["merge", s(&newer)]), &["newer.json: result file version 9"]);
    let at = original.find("\"sum_squares_m2\": \"0x").expect("a bone with sums");
    let mut bad = original.clone();
    bad.replace_range(at..at + 20, "\"sum_squares_m2\": \"1x");
    let bad = write(&dir, "bad-sum.json", &bad);
    refused(&dentlab(&["merge", s(&bad)]), &["bad-sum.json: bones[0].sum_squares_m2: "]);
    let missing = dir.join("nowhere.json");
    refused(&dentlab(&["merge", s(&missing), s(&v2)]), &["nowhere.json: "]);
}

#[test]
fn jobs_and_shards_out_of_range_are_refused() {
    refused(
        &dentlab(&["verify", "--jobs", "0", SCENARIOS[0]]),
        &["--jobs", "0 must be in 1..=1024"],
    );
    refused(&dentlab(&["sweep", SWEPT, "--jobs", "1025"]), &["1025 must be in 1..=1024"]);
    refused(&dentlab(&["verify", "--shard", "4/3", SCENARIOS[0]]), &["must be in 1..=3, not 4"]);
    refused(&dentlab(&["sweep", SWEPT, "--shard", "0/2"]), &["must be in 1..=2, not 0"]);
    refused(&dentlab(&["sweep", SWEPT, "--shard", "1/0"]), &["at least 1"]);
    refused(&dentlab(&["verify", "--shard", "two", SCENARIOS[0]]), &["expected I/N"]);
}

#[test]
fn a_stopped_run_ends_at_a_tick_boundary() {
    let loaded = load_scenario(Path::new(SWEPT)).unwrap();
    let mut built = build_simulation(&loaded, None).unwrap();
    let stop = AtomicBool::new(false);
    let mut last = 0;
    // The flag set after tick 2: tick 3 does not start.
    let finished = run_until(&mut built, 10, &stop, |tick, _| {
        last = tick;
        if tick == 2 {
            stop.store(true, Ordering::Relaxed);
        }
    });
    assert!(!finished);
    assert_eq!(last, 2);
    assert_eq!(built.sim.tick(), 2);
}

#[test]
fn a_stopped_verify_reports_what_it_did_and_says_it_is_partial() {
    let stop = AtomicBool::new(false);
    let mut seen = 0;
    // One thread: stopped after the second scenario, the third does not start.
    let run = run_verify(&files(), Shard::WHOLE, &Workers::serial(), &stop, |_| {
        seen += 1;
        if seen == 2 {
            stop.store(true, Ordering::Relaxed);
        }
    });
    assert!(run.partial);
    assert_eq!(run.entries.len(), 2);
    assert_eq!(run.exit_code(), 130);
    assert_eq!(
        run.totals_text(),
        "PARTIAL: stopped after 2 of 5 scenarios; the totals are over those\n\
         2 passed, 0 failed, 0 invalid\n"
    );
    let json: serde_json::Value = serde_json::from_str(&run.to_json()).unwrap();
    assert_eq!(json["partial"], true);
    assert_eq!(json["totals"]["done"], 2);
    assert_eq!(json["totals"]["to_run"], 5);
    // On 8 threads, stopped before it starts: nothing done, still a report.
    let stopped = AtomicBool::new(true);
    let run = run_verify(&files(), Shard::WHOLE, &Workers::new(8).unwrap(), &stopped, |_| {});
    assert!(run.partial && run.entries.is_empty());
    assert!(run.totals_text().contains("stopped after 0 of 5 scenarios"));
    // A partial result file is not merged.
    let dir = temp_dir("partial");
    let p = write(&dir, "partial.json", &run.to_json());
    refused(&dentlab(&["merge", s(&p)]), &["partial.json: a partial run (stopped after 0 of 5)"]);
}

#[test]
fn a_stopped_sweep_reports_the_runs_done_and_says_it_is_partial() {
    let loaded = load_scenario(Path::new(SWEPT)).unwrap();
    let stop = AtomicBool::new(false);
    let run = run_sweep(&loaded, 12, Shard::WHOLE, &Workers::serial(), &stop, |n| {
        if n == 3 {
            stop.store(true, Ordering::Relaxed);
        }
    })
    .unwrap();
    assert!(run.partial);
    assert_eq!(run.runs, 3);
    assert_eq!(run.exit_code(), 130);
    let text = run.report(3);
    assert!(text.starts_with("interior block: 3 of 12 seeds from 3, "), "{text}");
    assert!(text.contains("PARTIAL: stopped after 3 of 12 runs"), "{text}");
    // The three runs' statistics are those of a sweep of 3 seeds.
    let three = run_sweep(&loaded, 3, Shard::WHOLE, &Workers::serial(), &stop_never(), |_| {});
    assert_eq!(three.unwrap().spreads(), run.spreads());
    // Two threads: stopped after the third, fewer than all were done.
    let stop = AtomicBool::new(false);
    let w = Workers::new(2).unwrap();
    let run = run_sweep(&loaded, 12, Shard::WHOLE, &w, &stop, |n| {
        if n == 3 {
            stop.store(true, Ordering::Relaxed);
        }
    })
    .unwrap();
    assert!(run.partial && (3..12).contains(&run.runs), "{}", run.runs);
    // Seeds are handed out in order: the runs done are some of the first 8, and the sums are
    // exactly theirs (a run stopped on the other thread adds nothing, and loses nothing).
    let never = stop_never();
    let per_seed: Vec<_> = (0..8)
        .map(|k| {
            let mut one = loaded.clone();
            one.scenario.seed = 3 + k;
            run_sweep(&one, 1, Shard::WHOLE, &Workers::serial(), &never, |_| {}).unwrap().bones
        })
        .collect();
    let sum_of = |mask: u32| {
        let mut total = std::collections::BTreeMap::new();
        for (_, bones) in per_seed.iter().enumerate().filter(|(k, _)| mask >> k & 1 == 1) {
            for (key, sums) in bones {
                let slot: &mut dentlab::batch::sweep::BoneSums = total.entry(*key).or_default();
                *slot = slot.checked_add(sums).unwrap();
            }
        }
        total
    };
    let runs = u32::try_from(run.runs).unwrap();
    assert!(
        (0u32..256).filter(|m| m.count_ones() == runs).any(|m| sum_of(m) == run.bones),
        "the partial sums are not those of {runs} of the first 8 seeds"
    );
}

fn stop_never() -> AtomicBool {
    AtomicBool::new(false)
}

#[test]
fn verify_json_names_each_failure_and_each_invalid_scenario() {
    let dir = temp_dir("verify-json");
    let blocks = r#"[Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2, 2, 2))]"#;
    write(
        &dir,
        "a_fails.ron",
        &format!(
            "(name: \"fails\", grids: [(blocks: {blocks})], ticks: 2, \
             expect: [BlockGone(cell: (0, 0, 0))])"
        ),
    );
    write(&dir, "b_invalid.ron", "(name: \"broken\", grids: [(blocks: [)], ticks: 2)");
    write(
        &dir,
        "c_passes.ron",
        &format!("(name: \"passes\", grids: [(blocks: {blocks})], ticks: 2)"),
    );
    let out = dir.join("out/results.json");
    let o = dentlab(&["verify", s(&dir), "--jobs", "8", "--json", s(&out)]);
    // An invalid scenario: exit 2, as before.
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("1 passed, 1 failed, 1 invalid"), "{text}");
    assert!(text.contains(&format!("results written to {}", out.display())), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let r = &v["results"];
    assert_eq!(r[0]["outcome"], "failed");
    assert_eq!(r[0]["ok"], false);
    assert_eq!(r[0]["failures"][0], "a block still covers cell (0, 0, 0) of grid 0");
    assert_eq!(r[0]["ticks"], 2);
    assert!(r[0]["final_hash"].as_str().unwrap().starts_with("0x"));
    assert_eq!(r[1]["outcome"], "invalid");
    assert!(r[1]["error"].as_str().unwrap().contains("b_invalid.ron:1:"), "{}", r[1]);
    assert_eq!(r[1]["final_hash"], serde_json::Value::Null);
    assert_eq!(r[2]["outcome"], "passed");
    assert_eq!(r[2]["ok"], true);
    assert_eq!(
        v["totals"],
        serde_json::json!({"to_run": 3, "done": 3, "passed": 1, "failed": 1, "invalid": 1})
    );
    assert_eq!(v["scenarios"], 3);
}
