//! Every example in the docs runs (issue 18, point 5): each ```ron block of `README.md` and of
//! every Markdown file under `docs/` (recursively) is taken as what its content says it is, and
//! run or loaded as dentlab would:
//!
//! - a **scenario** (its top-level fields include `ticks` or `name`) is written to a file,
//!   loaded (`dentlab::scenario::load_scenario`: parsed and validated), built
//!   (`build_simulation`) and run for its ticks (`dentlab::runner::run_scenario`); every one
//!   of its expectations must hold, and its `models` map, if it names one, must load;
//! - a **configuration** (only configuration sections: `bone_deformation`, `explosion`, …, as
//!   `assets/configs/*.ron`) is validated (`dentlab::scenario::load_config`);
//! - a **model map** (only `models`) is loaded with every model it names
//!   (`dentlab::render::model::ModelSet::load`);
//! - a **blueprint map** (`rules`, with `kinds` and `fallback`) is parsed and checked against
//!   the standard configuration (`dentlab::import::BlueprintMap`);
//! - anything else must say on its first line that it is a **fragment**
//!   (`// fragment: what it is`); a fragment is still parsed as one RON value (`ron::Value`),
//!   so a syntax slip fails.
//!
//! Where an example stands: as a file in its doc's folder (so `../assets/…` in an example of
//! `docs/` is the repository's `assets/`), unless its first line names the file it stands for,
//! relative to the repository root (`// assets/my_models.ron: …`). Relative paths in it
//! (`config_file`, `models`, `start_from`, a blueprint's `file` and `map`, a map's `obj`)
//! resolve against that folder. Each example runs in a scratch copy of the repository made of
//! links (nothing is written into the working tree), after the commands its comment lines give
//! as `// $ dentlab ARGS…` (plain words, no quoting), run in the example's folder: e.g. the
//! `--save-state` run that makes the snapshot a `start_from` example continues from.
//!
//! The last tests check that the check itself fails where a doc would be wrong.

use dentlab::import::BlueprintMap;
use dentlab::render::model::ModelSet;
use dentlab::runner::{RunOptions, run_scenario};
use dentlab::scenario::{load_config, load_scenario, ron_options};
use dentlab_components::config::SimulationConfiguration;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The repository root.
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// One ```ron block of a doc.
#[derive(Clone, Debug)]
struct Example {
    /// The doc, relative to the repository root.
    doc: PathBuf,
    /// The 1-based line of the opening fence.
    line: usize,
    /// The block's text, its fence's indent removed.
    text: String,
}

impl Example {
    fn name(&self) -> String {
        format!("{}:{}", self.doc.display(), self.line)
    }
}

/// What an example is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Scenario,
    Configuration,
    ModelMap,
    BlueprintMap,
    Fragment,
}

/// The docs whose examples are checked: `README.md` and every `*.md` under `docs/`, sorted.
fn docs() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut out);
    out.into_iter().map(|p| p.strip_prefix(root()).unwrap().to_path_buf()).collect()
}

/// The ```ron blocks of Markdown `text` (fences of ``` or ~~~, indented or not; the info
/// string's first word is the language).
fn ron_blocks(doc: &Path, text: &str) -> Vec<Example> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let trimmed = lines[i].trim_start();
        let indent = lines[i].len() - trimmed.len();
        let fence_char = match trimmed.chars().next() {
            Some(c @ ('`' | '~')) => c,
            _ => {
                i += 1;
                continue;
            }
        };
        let fence_len = trimmed.chars().take_while(|&c| c == fence_char).count();
        if fence_len < 3 {
            i += 1;
            continue;
        }
        let lang = trimmed[fence_len..].split_whitespace().next().unwrap_or("").to_string();
        let is_close = |l: &str| {
            let t = l.trim();
            t.len() >= fence_len && t.chars().all(|c| c == fence_char)
        };
        let mut j = i + 1;
        while j < lines.len() && !is_close(lines[j]) {
            j += 1;
        }
        if lang == "ron" {
            let body: Vec<&str> = lines[i + 1..j.min(lines.len())]
                .iter()
                .map(|l| {
                    let n = l.len() - l.trim_start().len();
                    &l[n.min(indent)..]
                })
                .collect();
            out.push(Example { doc: doc.to_path_buf(), line: i + 1, text: body.join("\n") + "\n" });
        }
        i = j + 1;
    }
    out
}

/// Every example of every doc.
fn all_examples() -> Vec<Example> {
    docs()
        .iter()
        .flat_map(|d| ron_blocks(d, &std::fs::read_to_string(root().join(d)).unwrap()))
        .collect()
}

/// The file an example's first line says it stands for (`// assets/my_models.ron: …`).
fn named_file(text: &str) -> Option<PathBuf> {
    let first = text.lines().next()?.trim();
    let rest = first.strip_prefix("// ")?;
    let (path, _) = rest.split_once(": ")?;
    let ok = path.ends_with(".ron")
        && !path.starts_with('/')
        && !path.split('/').any(|c| c == ".." || c.is_empty())
        && path.chars().all(|c| c.is_ascii_alphanumeric() || "._-/".contains(c));
    ok.then(|| PathBuf::from(path))
}

/// Whether the first line marks a fragment (`// fragment: what it is`).
fn is_fragment(text: &str) -> bool {
    text.lines()
        .next()
        .and_then(|l| l.trim().strip_prefix("// fragment:"))
        .is_some_and(|what| !what.trim().is_empty())
}

/// The field names of the outermost `( … )` of RON text (comments and strings skipped), or
/// `None` if the text does not start with one.
fn top_level_fields(text: &str) -> Option<Vec<String>> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut depth = 0usize;
    let mut fields = Vec::new();
    let mut started = false;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    i += 1;
                }
                i += 2;
                continue;
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'(' | b'[' | b'{' => {
                if !started && b[i] != b'(' {
                    return None;
                }
                started = true;
                depth += 1;
            }
            b')' | b']' | b'}' => {
                depth = depth.checked_sub(1)?;
                if depth == 0 {
                    return Some(fields);
                }
            }
            c if c.is_ascii_whitespace() => {}
            // Before the outermost parenthesis only a struct name (`Name(…)`) may stand.
            c if !started && !c.is_ascii_alphanumeric() && c != b'_' => return None,
            c if depth == 1 && (c.is_ascii_alphabetic() || c == b'_') => {
                let start = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                let word = &text[start..i];
                let mut k = i;
                while k < b.len() && b[k].is_ascii_whitespace() {
                    k += 1;
                }
                if b.get(k) == Some(&b':') {
                    fields.push(word.to_string());
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// The sections a configuration file may give.
const CONFIG_SECTIONS: [&str; 7] = [
    "bone_deformation",
    "random_deformation",
    "cube_grid_deformation",
    "explosion",
    "projectiles",
    "grid_impact_damage_settings",
    "blocks",
];

/// What an example is, by its content (see the module docs).
fn kind_of(text: &str) -> Result<Kind, String> {
    if is_fragment(text) {
        return Ok(Kind::Fragment);
    }
    let Some(fields) = top_level_fields(text) else {
        return Err("not one `( … )` of fields: say what it is with `// fragment: WHAT` on its \
                    first line"
            .into());
    };
    let has = |f: &str| fields.iter().any(|x| x == f);
    if has("ticks") || has("name") {
        Ok(Kind::Scenario)
    } else if has("models") && fields.len() == 1 {
        Ok(Kind::ModelMap)
    } else if has("rules") && fields.iter().all(|f| ["kinds", "rules", "fallback"].contains(&&**f))
    {
        Ok(Kind::BlueprintMap)
    } else if !fields.is_empty() && fields.iter().all(|f| CONFIG_SECTIONS.contains(&&**f)) {
        Ok(Kind::Configuration)
    } else {
        Err(format!(
            "cannot tell what it is from its fields {fields:?} (a scenario has `ticks` or \
             `name`, a model map only `models`, a blueprint map `rules`, a configuration only \
             its sections): say what it is with `// fragment: WHAT` on its first line"
        ))
    }
}

/// A scratch copy of the repository made of links, real folders only along `folder` (relative
/// to the root), removed when dropped.
struct Scratch {
    dir: PathBuf,
}

impl Scratch {
    fn new(folder: &Path) -> Scratch {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "dentlab-i18-docs-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut real = root().to_path_buf();
        let mut copy = dir.clone();
        let mut chain = folder.components().map(|c| c.as_os_str().to_owned()).peekable();
        loop {
            let next = chain.next();
            for e in std::fs::read_dir(&real).unwrap() {
                let e = e.unwrap();
                if Some(e.file_name()) == next {
                    continue;
                }
                link(&e.path(), &copy.join(e.file_name()));
            }
            let Some(next) = next else { break };
            real = real.join(&next);
            copy = copy.join(&next);
            std::fs::create_dir_all(&copy).unwrap();
        }
        Scratch { dir }
    }

    /// A message with the scratch folder's paths written relative to the repository root.
    fn tidy(&self, message: &str) -> String {
        message.replace(&format!("{}/", self.dir.display()), "")
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[cfg(unix)]
fn link(from: &Path, to: &Path) {
    std::os::unix::fs::symlink(from, to).unwrap();
}

#[cfg(not(unix))]
fn link(from: &Path, to: &Path) {
    if from.is_dir() {
        std::os::windows::fs::symlink_dir(from, to).unwrap();
    } else {
        std::fs::copy(from, to).unwrap();
    }
}

/// The `// $ dentlab ARGS…` commands of an example's comment lines.
fn commands(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("// $ dentlab "))
        .map(|args| args.split_whitespace().map(str::to_string).collect())
        .collect()
}

/// Checks one example (see the module docs); `Ok` says what it was and did.
fn check(ex: &Example) -> Result<String, String> {
    let kind = kind_of(&ex.text)?;
    if kind == Kind::Fragment {
        ron_options().from_str::<ron::Value>(&ex.text).map_err(|e| {
            // The block's first line is the doc's line after the fence.
            let line = ex.line + e.span.start.line;
            format!(
                "a fragment that is not one RON value: {} at the doc's line {line}, column {}",
                e.code, e.span.start.col
            )
        })?;
        return Ok("a fragment, parsed as RON".into());
    }
    let file = named_file(&ex.text).unwrap_or_else(|| {
        let stem = ex.doc.file_stem().unwrap().to_string_lossy().into_owned();
        ex.doc.with_file_name(format!("{stem}_example_{}.ron", ex.line))
    });
    let folder = file.parent().unwrap_or(Path::new("")).to_path_buf();
    let scratch = Scratch::new(&folder);
    let path = scratch.dir.join(&file);
    // An example standing for a file of the repository replaces (the link to) it.
    if path.symlink_metadata().is_ok() {
        std::fs::remove_file(&path).unwrap();
    }
    std::fs::write(&path, &ex.text).unwrap();
    let tidy = |m: String| scratch.tidy(&m);
    for args in commands(&ex.text) {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_dentlab"))
            .args(&args)
            .current_dir(scratch.dir.join(&folder))
            .output()
            .unwrap();
        if !out.status.success() {
            return Err(tidy(format!(
                "`dentlab {}` failed ({}): {}",
                args.join(" "),
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
    }
    match kind {
        Kind::Scenario => {
            let loaded = load_scenario(&path).map_err(|e| tidy(e.to_string()))?;
            let report =
                run_scenario(&loaded, &RunOptions::default()).map_err(|e| tidy(e.to_string()))?;
            if !report.failures.is_empty() {
                return Err(format!(
                    "{} expectation(s) failed:\n  {}",
                    report.failures.len(),
                    report.failures.join("\n  ")
                ));
            }
            if let Some(map) = loaded.models_path() {
                ModelSet::load(&map).map_err(|e| tidy(format!("its models: {e}")))?;
            }
            Ok(format!(
                "a scenario: {} ticks run, {} expectation(s) held",
                report.ticks,
                loaded.scenario.expect.len()
            ))
        }
        Kind::Configuration => {
            load_config(&path).map_err(|e| tidy(e.to_string()))?;
            Ok("a configuration, valid".into())
        }
        Kind::ModelMap => {
            let set = ModelSet::load(&path).map_err(|e| tidy(e.to_string()))?;
            Ok(format!("a model map: {} model(s) loaded", set.models.len()))
        }
        Kind::BlueprintMap => {
            let map = BlueprintMap::parse(&path, &ex.text).map_err(|e| tidy(e.to_string()))?;
            let issues = map.check(&SimulationConfiguration::standard());
            if !issues.is_empty() {
                let list: Vec<String> = issues.iter().map(|i| i.to_string()).collect();
                return Err(format!("a blueprint map with problems:\n  {}", list.join("\n  ")));
            }
            Ok(format!("a blueprint map: {} rule(s), valid", map.rules.len()))
        }
        Kind::Fragment => unreachable!("handled above"),
    }
}

#[test]
fn every_ron_example_in_the_docs_runs() {
    let examples = all_examples();
    let mut failures = Vec::new();
    for ex in &examples {
        match check(ex) {
            Ok(what) => eprintln!("{}: {what}", ex.name()),
            Err(why) => failures.push(format!("{}: {why}", ex.name())),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} doc example(s) fail:\n{}",
        failures.len(),
        examples.len(),
        failures.join("\n")
    );
}

#[test]
fn the_docs_hold_examples_of_each_kind_the_check_knows() {
    // Counted by hand from the docs: if the scan found none of a kind, it would be reading
    // nothing (a changed fence, a moved folder) and passing vacuously.
    let examples = all_examples();
    let count = |k: Kind| examples.iter().filter(|e| kind_of(&e.text) == Ok(k)).count();
    assert!(count(Kind::Scenario) >= 4, "scenarios: {}", count(Kind::Scenario));
    assert!(count(Kind::ModelMap) >= 1);
    assert!(count(Kind::BlueprintMap) >= 1);
    assert!(count(Kind::Fragment) >= 1);
    assert!(examples.iter().any(|e| e.doc == Path::new("docs/scenarios.md") && e.line == 11));
}

/// An example of `docs/scenarios.md` at line `line` with `text`.
fn example(line: usize, text: &str) -> Example {
    Example { doc: PathBuf::from("docs/scenarios.md"), line, text: text.into() }
}

#[test]
fn fences_are_found_indented_and_with_attributes() {
    let md = "text\n\n```ron\n(a: 1)\n```\n\n- item\n\n  ```ron linenos\n  (b: 2)\n  ```\n\n```sh\nls\n```\n";
    let found = ron_blocks(Path::new("docs/x.md"), md);
    assert_eq!(found.len(), 2);
    assert_eq!((found[0].line, found[0].text.as_str()), (3, "(a: 1)\n"));
    assert_eq!((found[1].line, found[1].text.as_str()), (9, "(b: 2)\n"));
}

#[test]
fn examples_are_told_apart_by_their_fields() {
    assert_eq!(kind_of("// A scenario.\n(name: \"x\", ticks: 1)"), Ok(Kind::Scenario));
    assert_eq!(kind_of("(models: [])"), Ok(Kind::ModelMap));
    assert_eq!(kind_of("(rules: [], fallback: \"rigid\")"), Ok(Kind::BlueprintMap));
    assert_eq!(kind_of("(bone_deformation: (max_bone_offset_m: 0.5))"), Ok(Kind::Configuration));
    assert_eq!(kind_of("// fragment: one event\n(tick: 0, event: X)"), Ok(Kind::Fragment));
    // A field inside a string or a nested struct is not a top-level field.
    assert_eq!(
        kind_of("(bone_deformation: (ticks: 1), // name: no\n explosion: (n: \"ticks: 2\"))"),
        Ok(Kind::Configuration)
    );
    assert!(kind_of("(tick: 0, event: X)").unwrap_err().contains("fragment"));
    assert!(kind_of("grids: [(id: 0)]").unwrap_err().contains("fragment"));
    assert_eq!(
        named_file("// assets/my_models.ron: a map\n()"),
        Some("assets/my_models.ron".into())
    );
    assert_eq!(named_file("// ../outside.ron: no\n()"), None);
    assert_eq!(named_file("// What it shows: a wall\n()"), None);
}

#[test]
fn a_scenario_example_whose_blocks_overlap_fails() {
    // The commented example of docs/scenarios.md as it was: its 1 m Fill of 5 × 5 × 5 blocks
    // covers cells 0..20 on each axis, and its 2.5 m Block at (3, 2, 0) cells 3..13, 2..12 and
    // 0..10 inside it.
    let text = "// Overlapping.\n(\n    name: \"overlap\",\n    grids: [(blocks: [\n        \
                Block(kind: \"light_armor\", size: 2.5, at: (3, 2, 0)),\n        \
                Fill(kind: \"light_armor\", size: 1.0, from: (0, 0, 0), count: (5, 5, 5)),\n    \
                ])],\n    ticks: 1,\n)\n";
    let why = check(&example(11, text)).unwrap_err();
    assert!(why.contains("docs/scenarios_example_11.ron"), "{why}");
    assert!(why.contains("grids[0].blocks[1]"), "{why}");
}

#[test]
fn a_scenario_example_whose_expectation_does_not_hold_fails() {
    let text = "// One block, at rest.\n(\n    name: \"one block\",\n    \
                grids: [(blocks: [Block(kind: \"light_armor\", size: 1.0, at: (0, 0, 0))])],\n    \
                ticks: 1,\n    expect: [BlockGone(cell: (0, 0, 0))],\n)\n";
    let why = check(&example(20, text)).unwrap_err();
    assert!(why.contains("1 expectation(s) failed"), "{why}");
    assert!(why.contains("a block still covers cell (0, 0, 0)"), "{why}");
}

#[test]
fn a_scenario_example_resolves_its_paths_against_its_docs_folder() {
    // From docs/, `../assets/configs/stiff.ron` is the shipped configuration; `stiff.ron`
    // alone is not there.
    let good = "// Stiff.\n(name: \"s\", config_file: \"../assets/configs/stiff.ron\", ticks: 1)\n";
    assert!(check(&example(30, good)).is_ok());
    let bad = "// Stiff.\n(name: \"s\", config_file: \"configs/stiff.ron\", ticks: 1)\n";
    let why = check(&example(31, bad)).unwrap_err();
    assert!(why.contains("docs/configs/stiff.ron"), "{why}");
}

#[test]
fn a_command_an_example_needs_that_fails_fails_the_example() {
    let text = "// After a run that cannot work.\n// $ dentlab run no_such_file.ron\n\
                (name: \"s\", ticks: 1)\n";
    let why = check(&example(40, text)).unwrap_err();
    assert!(why.contains("`dentlab run no_such_file.ron` failed"), "{why}");
}

#[test]
fn a_fragment_with_a_syntax_slip_fails() {
    let good =
        "// fragment: one entry of a model map\n(kind: \"light_armor\", obj: \"a.obj\", up: Y)\n";
    assert!(check(&example(50, good)).is_ok());
    let slip = "// fragment: one entry of a model map\n(kind: \"light_armor\" obj: \"a.obj\")\n";
    let why = check(&example(51, slip)).unwrap_err();
    // The slip (no comma after `"light_armor"`) is on the block's line 2: the doc's line
    // 51 + 2 = 53.
    assert!(why.contains("not one RON value"), "{why}");
    assert!(why.contains("the doc's line 53"), "{why}");
}

#[test]
fn a_model_map_example_naming_a_missing_model_fails() {
    let text = "// assets/doc_example_map.ron: a map\n(models: [(kind: \"light_armor\", \
                obj: \"models/no_such_model.obj\")])\n";
    let why = check(&example(60, text)).unwrap_err();
    assert!(why.contains("assets/models/no_such_model.obj"), "{why}");
}

#[test]
fn a_blueprint_map_example_naming_an_unknown_kind_fails() {
    let text = "(rules: [(subtype: \"*\", kind: \"no_such_kind\")], fallback: \"rigid\")\n";
    let why = check(&example(70, text)).unwrap_err();
    assert!(why.contains("rules[0].kind"), "{why}");
}
