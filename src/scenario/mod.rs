//! Scenario files: a grid, a configuration, a timeline of events and expectations, in RON.
//!
//! `docs/scenarios.md` is the format's reference. Loading reports a syntax error with
//! `file:line:column`, and every semantic error at once with its field path; nothing in a
//! scenario can make the loader panic or allocate without bound (sizes and counts have limits).

mod build;
mod spec;

pub use build::{BuiltScenario, build_simulation, to_sim_events};
pub use spec::*;

use dentlab_components::config::{FieldIssue, SimulationConfiguration};
use dentlab_components::events::SimEvent;
use std::path::{Path, PathBuf};

pub use dentlab_components::limits::{
    MAX_BLOCKS, MAX_CONFIGURE_EVENTS, MAX_COORD, MAX_EVENTS, MAX_EXPECTATIONS, MAX_GRIDS,
    MAX_INDEX_SLOTS, MAX_OCCUPANCY_BYTES, MAX_TICKS,
};
/// The largest scenario or configuration file read.
pub const MAX_FILE_BYTES: u64 = 64 << 20;
/// The largest replay or journal read (1 GiB).
pub const MAX_REPLAY_BYTES: u64 = 1 << 30;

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

impl LoadedScenario {
    /// The scenario's model map (`models`), resolved against the scenario's folder.
    pub fn models_path(&self) -> Option<PathBuf> {
        let file = self.scenario.models.as_ref()?;
        Some(self.path.parent().unwrap_or(Path::new(".")).join(file))
    }
}

/// What a path is when it is not a regular file (`None` for a regular file).
fn not_a_regular_file(t: &std::fs::FileType) -> Option<&'static str> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    if t.is_dir() {
        Some("a directory")
    } else if !t.is_file() {
        Some("not a regular file")
    } else {
        None
    }
}

/// Refuses a path that is not a regular file (a directory, a device, a FIFO, a socket)
/// before anything opens it (opening a FIFO would wait for a writer).
pub fn check_regular_file(path: &Path) -> Result<(), ScenarioError> {
    let meta = std::fs::metadata(path)
        .map_err(|e| ScenarioError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    match not_a_regular_file(&meta.file_type()) {
        None => Ok(()),
        Some(what) => Err(ScenarioError::Io {
            path: path.to_path_buf(),
            message: format!("is {what}; expected a regular file"),
        }),
    }
}

/// Reads a file of at most `limit` bytes, bounded by what is read, not by what the file
/// system says: refuses directories and special files (devices, FIFOs, sockets) with a
/// message saying so, reads at most `limit + 1` bytes and refuses a file past `limit`. The
/// bytes of [`read_text_file`], and of replays, which decide themselves what a file cut
/// inside a character means.
pub fn read_file_bytes(path: &Path, limit: u64) -> Result<Vec<u8>, ScenarioError> {
    use std::io::Read as _;
    let io = |message: String| ScenarioError::Io { path: path.to_path_buf(), message };
    check_regular_file(path)?;
    let file = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
    // What was opened may not be what was looked at: check it again.
    let meta = file.metadata().map_err(|e| io(e.to_string()))?;
    if let Some(what) = not_a_regular_file(&meta.file_type()) {
        return Err(io(format!("is {what}; expected a regular file")));
    }
    let over = || io(format!("is over the limit of {limit} bytes"));
    if meta.len() > limit {
        return Err(over());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(over());
    }
    Ok(bytes)
}

/// Reads a text file of at most `limit` bytes, bounded by what is read, not by what the file
/// system says: refuses directories and special files (devices, FIFOs, sockets) with a
/// message saying so, reads at most `limit + 1` bytes and refuses a file past `limit`, and
/// reports invalid UTF-8 as `file:line:column` of the first bad byte. Every reader of text
/// dentlab is given uses it: scenarios and configuration files ([`MAX_FILE_BYTES`]),
/// replays and journals ([`MAX_REPLAY_BYTES`]).
pub fn read_text_file(path: &Path, limit: u64) -> Result<String, ScenarioError> {
    let bytes = read_file_bytes(path, limit)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let good = std::str::from_utf8(&e.as_bytes()[..at]).unwrap_or_default();
        let line = good.matches('\n').count() + 1;
        let column = good.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ScenarioError::Syntax {
            path: path.to_path_buf(),
            line,
            column,
            message: format!("invalid UTF-8 at byte {at}: the file must be UTF-8 text"),
        }
    })
}

/// Checks one event read from line `line` (column `column`) of `path` (a replay or journal
/// line) with [`SimEvent::check`] under `config`, the configuration in force at its tick:
/// every problem in one `file:line:column: event.FIELD: what was expected` error.
pub fn check_event_line(
    path: &Path,
    line: usize,
    column: usize,
    event: &SimEvent,
    config: &SimulationConfiguration,
) -> Result<(), ScenarioError> {
    let mut issues = Vec::new();
    event.check(config, "event", &mut issues);
    if issues.is_empty() {
        return Ok(());
    }
    let message: Vec<String> = issues.iter().map(ToString::to_string).collect();
    Err(ScenarioError::Syntax {
        path: path.to_path_buf(),
        line,
        column,
        message: message.join("; "),
    })
}

/// Reads a configuration file (RON; missing fields take their defaults, an empty `blocks`
/// list the standard blocks) without validating it: a scenario's inline sections may still
/// replace what is wrong.
fn read_config(path: &Path) -> Result<SimulationConfiguration, ScenarioError> {
    let text = read_text_file(path, MAX_FILE_BYTES)?;
    let mut config: SimulationConfiguration =
        ron_options().from_str(&text).map_err(|e| syntax(path, e))?;
    if config.blocks.is_empty() {
        config.blocks = dentlab_components::default_block_definitions();
    }
    Ok(config)
}

/// Reads and validates a configuration file: a syntax error as `file:line:column`, values
/// out of range each with its field path, like a scenario.
pub fn load_config(path: &Path) -> Result<SimulationConfiguration, ScenarioError> {
    let config = read_config(path)?;
    config
        .validate()
        .map_err(|e| ScenarioError::Invalid { path: path.to_path_buf(), issues: e.0 })?;
    Ok(config)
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
    if scenario.start_from.is_some() {
        return parse_started_from_snapshot(path, scenario);
    }
    let mut issues = Vec::new();
    let mut config = SimulationConfiguration::standard();
    let mut cfg_path = None;
    if let Some(file) = &scenario.config_file {
        let p = path.parent().unwrap_or(Path::new(".")).join(file);
        config = read_config(&p).map_err(|e| match e {
            // Say which scenario named the file, and where.
            ScenarioError::Io { path: file_path, message } => ScenarioError::Io {
                path: file_path,
                message: format!("{message} (the config_file of {})", path.display()),
            },
            other => other,
        })?;
        cfg_path = Some(p);
    }
    if let Some(over) = &scenario.config {
        over.apply(&mut config);
    }
    let mut scenario = scenario;
    expand_blueprints(path, &mut scenario, &mut config)?;
    if let Err(errs) = config.validate() {
        // A value of a section the scenario gives inline is the scenario's; any other came
        // from the configuration file, which is named with the value's own path.
        let section = |p: &str| p.split(['.', '[']).next().unwrap_or("").to_string();
        let inline = |p: &str| scenario.config.as_ref().is_some_and(|c| c.gives(&section(p)));
        let (own, from_file): (Vec<FieldIssue>, Vec<FieldIssue>) =
            errs.0.into_iter().partition(|i| cfg_path.is_none() || inline(&i.path));
        if let Some(file) = cfg_path.filter(|_| !from_file.is_empty()) {
            return Err(ScenarioError::Invalid { path: file, issues: from_file });
        }
        issues.extend(
            own.into_iter()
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

/// Replaces each `Blueprint(...)` entry of `grids` by the blueprint's grids (files relative
/// to the scenario file), adding the map's block kinds the configuration lacks. A blueprint's
/// error names its own file (`ship.sbc:line:column`), or the map's, and says which entry.
fn expand_blueprints(
    path: &Path,
    scenario: &mut Scenario,
    config: &mut SimulationConfiguration,
) -> Result<(), ScenarioError> {
    if scenario.grids.iter().all(|g| g.blueprint.is_none()) {
        return Ok(());
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut grids = Vec::with_capacity(scenario.grids.len());
    for (i, g) in std::mem::take(&mut scenario.grids).into_iter().enumerate() {
        let Some(src) = &g.blueprint else {
            grids.push(g);
            continue;
        };
        let whose = format!("the Blueprint of grids[{i}] in {}", path.display());
        let map = src.map.as_ref().map(|m| dir.join(m));
        let ship =
            crate::import::import_file(&dir.join(&src.file), map.as_deref(), config, src.first_id)
                .map_err(|e| match e {
                    ScenarioError::Io { path, message } => {
                        ScenarioError::Io { path, message: format!("{message} ({whose})") }
                    }
                    ScenarioError::Syntax { path, line, column, message } => {
                        ScenarioError::Syntax {
                            path,
                            line,
                            column,
                            message: format!("{message} ({whose})"),
                        }
                    }
                    other => other,
                })?;
        *config = ship.config;
        grids.extend(ship.grids);
        // Blueprints together within the block limit too, before the next is read (the
        // scenario's own check counts every grid's cells afterwards).
        let blocks: u64 = grids.iter().map(|g| g.blocks.len() as u64).sum();
        if blocks > MAX_BLOCKS {
            return Err(ScenarioError::Invalid {
                path: path.to_path_buf(),
                issues: vec![FieldIssue {
                    path: format!("grids[{i}]"),
                    message: format!(
                        "with this blueprint the grids hold {blocks} blocks, more than {MAX_BLOCKS}"
                    ),
                }],
            });
        }
    }
    scenario.grids = grids;
    Ok(())
}

/// The snapshot file a scenario's `start_from` names, relative to the scenario file.
pub fn start_from_path(loaded_path: &Path, file: &str) -> PathBuf {
    loaded_path.parent().unwrap_or(Path::new(".")).join(file)
}

/// A scenario with `start_from`: the snapshot is read and checked now (its errors name the
/// snapshot file), its configuration is the one the scenario's events are checked under, and
/// the scenario may not build grids or set a configuration of its own.
fn parse_started_from_snapshot(
    path: &Path,
    scenario: Scenario,
) -> Result<LoadedScenario, ScenarioError> {
    let file = scenario.start_from.clone().unwrap_or_default();
    let mut issues = Vec::new();
    let own = |what: &str| FieldIssue {
        path: what.into(),
        message: format!(
            "a scenario with start_from takes its {} from the snapshot; remove it \
             (a Configure event at tick 0 changes the configuration)",
            if what == "grids" { "grids" } else { "configuration" }
        ),
    };
    if !scenario.grids.is_empty() {
        issues.push(own("grids"));
    }
    if scenario.config_file.is_some() {
        issues.push(own("config_file"));
    }
    if scenario.config.is_some() {
        issues.push(own("config"));
    }
    if !issues.is_empty() {
        return Err(ScenarioError::Invalid { path: path.to_path_buf(), issues });
    }
    let snapshot = crate::snapshot::load_state(&start_from_path(path, &file))?;
    let config = snapshot.config;
    // The run goes on under the snapshot's seed (as `build_simulation` runs it): whoever
    // reads `scenario.seed` (the sandbox, a seek rebuilding the start) gets that one.
    let mut scenario = scenario;
    scenario.seed = snapshot.seed;
    // Events name the snapshot's grids: checked as if the scenario had them (empty).
    let mut as_checked = scenario.clone();
    as_checked.grids = snapshot
        .grids
        .iter()
        .map(|g| GridSpec { id: g.id.0, placement: None, blocks: Vec::new(), blueprint: None })
        .collect();
    as_checked.check(&config, &mut issues);
    if issues.is_empty() {
        Ok(LoadedScenario { path: path.to_path_buf(), scenario, config })
    } else {
        Err(ScenarioError::Invalid { path: path.to_path_buf(), issues })
    }
}

/// Reads and parses a scenario file.
pub fn load_scenario(path: &Path) -> Result<LoadedScenario, ScenarioError> {
    let text = read_text_file(path, MAX_FILE_BYTES)?;
    parse_scenario(path, &text)
}

/// Every `*.ron` scenario under `paths` (files as given, directories recursively), sorted,
/// each file once. A path given is followed if it is a link; below it, links to directories
/// are not (two links to `.` would loop), and a file reached by several paths (links to it)
/// is listed once, by its first path.
pub fn find_scenarios(paths: &[PathBuf]) -> Vec<PathBuf> {
    fn walk(p: &Path, follow: bool, out: &mut Vec<PathBuf>) {
        let meta = if follow { std::fs::metadata(p) } else { std::fs::symlink_metadata(p) };
        let Ok(meta) = meta else { return };
        if meta.file_type().is_symlink() {
            // A link below a given directory: a file it points to counts, a directory not.
            if std::fs::metadata(p).is_ok_and(|m| !m.is_dir())
                && p.extension().is_some_and(|e| e == "ron")
            {
                out.push(p.to_path_buf());
            }
        } else if meta.is_dir() {
            if let Ok(rd) = std::fs::read_dir(p) {
                let mut entries: Vec<_> = rd.flatten().map(|e| e.path()).collect();
                entries.sort();
                for e in entries {
                    walk(&e, false, out);
                }
            }
        } else if p.extension().is_some_and(|e| e == "ron") {
            out.push(p.to_path_buf());
        }
    }
    let mut out = Vec::new();
    for p in paths {
        walk(p, true, &mut out);
    }
    out.sort();
    out.dedup();
    let mut seen = std::collections::BTreeSet::new();
    out.retain(|p| seen.insert(std::fs::canonicalize(p).unwrap_or_else(|_| p.clone())));
    out
}
