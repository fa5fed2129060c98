//! Scenario files: a grid, a configuration, a timeline of events and expectations, in RON.
//!
//! `docs/scenarios.md` is the format's reference. Loading reports a syntax error with
//! `file:line:column`, and every semantic error at once with its field path; nothing in a
//! scenario can make the loader panic or allocate without bound (sizes and counts have limits).

mod build;
mod spec;

pub use build::{BuiltScenario, build_simulation};
pub use spec::*;

use dentlab_components::config::{FieldIssue, SimulationConfiguration};
use std::path::{Path, PathBuf};

/// The most blocks a scenario may place.
pub const MAX_BLOCKS: u64 = 2_000_000;
/// The most 0.25 m cells a scenario's blocks may cover (4 bytes of occupancy each: 256 MiB).
pub const MAX_CELLS: u64 = 1 << 26;
/// The most ticks a scenario may run.
pub const MAX_TICKS: u64 = 10_000_000;
/// The most timeline events.
pub const MAX_EVENTS: usize = 1_000_000;
/// Coordinates (cells) must lie within ±this.
pub const MAX_COORD: i32 = 1 << 20;
/// The largest scenario file read.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Not valid RON, or a field of the wrong name or type.
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// Parsed, but with values that cannot be run; every one of them.
    #[error("{path}: {} problem(s):\n{}", .issues.len(), .issues.iter().map(|i| format!("  {i}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Each problem with its field path.
        issues: Vec<FieldIssue>,
    },
}

/// A loaded, validated scenario with its resolved configuration.
#[derive(Clone, Debug)]
pub struct LoadedScenario {
    /// Where it came from.
    pub path: PathBuf,
    /// The scenario as written.
    pub scenario: Scenario,
    /// The configuration after the file and the inline sections.
    pub config: SimulationConfiguration,
}

fn read_limited(path: &Path) -> Result<String, ScenarioError> {
    let io =
        |e: std::io::Error| ScenarioError::Io { path: path.to_path_buf(), message: e.to_string() };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(ScenarioError::Io {
            path: path.to_path_buf(),
            message: format!("{} bytes is over the {} byte limit", meta.len(), MAX_FILE_BYTES),
        });
    }
    std::fs::read_to_string(path).map_err(io)
}

fn syntax(path: &Path, e: ron::error::SpannedError) -> ScenarioError {
    ScenarioError::Syntax {
        path: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    }
}

/// RON as dentlab reads it: `Option` fields take a bare value (`radius_m: 12.0`) as well as
/// `Some(12.0)`.
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Parses scenario text (`path` names it in errors and anchors a relative `config_file`).
pub fn parse_scenario(path: &Path, text: &str) -> Result<LoadedScenario, ScenarioError> {
    let scenario: Scenario = ron_options().from_str(text).map_err(|e| syntax(path, e))?;
    let mut issues = Vec::new();
    let mut config = SimulationConfiguration::standard();
    if let Some(file) = &scenario.config_file {
        let cfg_path = path.parent().unwrap_or(Path::new(".")).join(file);
        let text = read_limited(&cfg_path)?;
        config = ron_options().from_str(&text).map_err(|e| syntax(&cfg_path, e))?;
        if config.blocks.is_empty() {
            config.blocks = dentlab_components::default_block_definitions();
        }
    }
    if let Some(over) = &scenario.config {
        over.apply(&mut config);
    }
    if let Err(errs) = config.validate() {
        issues.extend(
            errs.0
                .into_iter()
                .map(|i| FieldIssue { path: format!("config.{}", i.path), message: i.message }),
        );
    }
    scenario.check(&config, &mut issues);
    if issues.is_empty() {
        Ok(LoadedScenario { path: path.to_path_buf(), scenario, config })
    } else {
        Err(ScenarioError::Invalid { path: path.to_path_buf(), issues })
    }
}

/// Reads and parses a scenario file.
pub fn load_scenario(path: &Path) -> Result<LoadedScenario, ScenarioError> {
    let text = read_limited(path)?;
    parse_scenario(path, &text)
}

/// Every `*.ron` scenario under `paths` (files as given, directories recursively), sorted.
pub fn find_scenarios(paths: &[PathBuf]) -> Vec<PathBuf> {
    fn walk(p: &Path, out: &mut Vec<PathBuf>) {
        if p.is_dir() {
            if let Ok(rd) = std::fs::read_dir(p) {
                let mut entries: Vec<_> = rd.flatten().map(|e| e.path()).collect();
                entries.sort();
                for e in entries {
                    walk(&e, out);
                }
            }
        } else if p.extension().is_some_and(|e| e == "ron") {
            out.push(p.to_path_buf());
        }
    }
    let mut out = Vec::new();
    for p in paths {
        walk(p, &mut out);
    }
    out.sort();
    out.dedup();
    out
}
