//! Golden replays: every scenario in `scenarios/`, run to its end under its own seed and under
//! seed + 1, must reproduce the stored `(byte length, digest)` of its final canonical state
//! (`scenarios/golden/NAME.seedN.golden`). A change here means replays recorded before it no
//! longer reproduce: re-bless only on purpose, with `DENTLAB_BLESS=1 cargo test --test
//! golden_scenarios`, and say why in the CHANGELOG. Every scenario's own expectations must hold
//! too.

use dentlab::runner::{RunOptions, golden_hash_interval, run_scenario};
use dentlab::scenario::{find_scenarios, load_scenario};
use std::path::{Path, PathBuf};

fn golden_path(scenario: &Path, seed: u64) -> PathBuf {
    let stem = scenario.file_stem().unwrap().to_string_lossy();
    PathBuf::from("scenarios/golden").join(format!("{stem}.seed{seed}.golden"))
}

#[test]
fn every_scenario_replays_to_its_golden_state_and_meets_its_expectations() {
    let bless = std::env::var_os("DENTLAB_BLESS").is_some();
    let files = find_scenarios(&[PathBuf::from("scenarios")]);
    assert!(files.len() >= 10, "expected at least 10 scenarios, found {}", files.len());
    let mut problems = Vec::new();
    for f in &files {
        let loaded = load_scenario(f).unwrap_or_else(|e| panic!("{e}"));
        for seed in [loaded.scenario.seed, loaded.scenario.seed + 1] {
            let report = run_scenario(
                &loaded,
                &RunOptions {
                    seed: Some(seed),
                    hash_every: Some(golden_hash_interval(loaded.scenario.ticks)),
                    ..Default::default()
                },
            )
            .unwrap_or_else(|e| panic!("{e}"));
            if seed == loaded.scenario.seed {
                for x in &report.failures {
                    problems.push(format!("{}: {x}", f.display()));
                }
            }
            let (len, digest) = report.final_digest;
            // First line: the golden pair. Then the hash after every tick, so a mismatch can be
            // traced to the first tick that differs (`dentlab verify` reads them too).
            let mut line = format!("{len} {digest:#018x}\n");
            for (t, h) in &report.hashes {
                line.push_str(&format!("tick {t} {h:#018x}\n"));
            }
            let path = golden_path(f, seed);
            if bless {
                std::fs::write(&path, &line).unwrap();
                continue;
            }
            match std::fs::read_to_string(&path) {
                Ok(want) if want == line => {}
                Ok(want) => {
                    let first = want
                        .lines()
                        .zip(line.lines())
                        .skip(1)
                        .find(|(a, b)| a != b)
                        .map(|(a, _)| a.to_string())
                        .unwrap_or_default();
                    problems.push(format!(
                        "{}: seed {seed}: final state {} but golden {} says {} (first difference: {first})",
                        f.display(),
                        line.lines().next().unwrap_or(""),
                        path.display(),
                        want.lines().next().unwrap_or("")
                    ))
                }
                Err(_) => problems.push(format!(
                    "{}: no golden {} (run with DENTLAB_BLESS=1 to create it)",
                    f.display(),
                    path.display()
                )),
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn seeds_change_a_scenario_only_through_the_random_pass() {
    let text = std::fs::read_to_string("scenarios/interior_block.ron").unwrap();
    let run = |text: &str, seed: u64| {
        let loaded = dentlab::scenario::parse_scenario(Path::new("scenarios/x.ron"), text).unwrap();
        run_scenario(&loaded, &RunOptions { seed: Some(seed), ..Default::default() })
            .unwrap()
            .final_digest
    };
    assert_ne!(run(&text, 1), run(&text, 2), "the random pass depends on the seed");
    let still = text.replacen(
        "    seed: 3,",
        "    seed: 3,\n    config: Some((random_deformation: Some((min_intensity: 0.0, max_intensity: 0.0)))),",
        1,
    );
    assert_ne!(still, text);
    assert_eq!(run(&still, 1), run(&still, 2), "with the random range at zero seeds do not matter");
}
