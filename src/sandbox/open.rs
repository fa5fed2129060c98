//! Files the sandbox opens (File › Open, a file dropped on the window): scenarios, replays,
//! snapshots and Space Engineers blueprints, told apart by their first line (the replay and
//! snapshot formats begin with their `dentlab-KIND VERSION` line, `crate::formats`; a
//! blueprint is XML), not by their name alone.

use super::session::Session;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// The most recent files the File menu lists.
pub const RECENT_FILES: usize = 10;

/// The most files the Open window lists from one folder (the newest).
pub const MAX_LISTED: usize = 200;

/// The most folder entries looked at for those lists (a folder of more is listed in part).
pub const MAX_SCANNED: usize = 4_096;

/// How much of a file's start is read to tell its kind.
const HEAD_BYTES: u64 = 4_096;

/// What an unknown kind of file is told.
pub const EXPECTED: &str =
    "expected a scenario (.ron), a replay, a snapshot or a ship blueprint (.sbc)";

/// A kind of file the sandbox opens.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpenKind {
    /// A scenario (RON text: no `dentlab-` first line).
    Scenario,
    /// A replay or a sandbox journal (`dentlab-replay N`).
    Replay,
    /// A snapshot (`dentlab-snapshot N`).
    Snapshot,
    /// A Space Engineers ship blueprint (`bp.sbc`: XML), imported with the default map
    /// ([`crate::import`]).
    Blueprint,
}

impl OpenKind {
    /// `scenario`, `replay`, `snapshot`.
    pub fn label(self) -> &'static str {
        match self {
            OpenKind::Scenario => "scenario",
            OpenKind::Replay => "replay",
            OpenKind::Snapshot => "snapshot",
            OpenKind::Blueprint => "blueprint",
        }
    }
}

/// The kind of file that begins with `head`, named `name`.
///
/// # Errors
/// `line 1:1: …` saying what was expected: a `dentlab-` file of another kind (a keyframe
/// cache, a snapshot delta), or text that is neither (a scenario is RON: its first thing after
/// comments is `(` or `#![…]`, or the file is named `.ron`).
pub fn kind_of_head(name: &Path, head: &[u8]) -> Result<OpenKind, String> {
    let first = head.split(|b| *b == b'\n').next().unwrap_or_default();
    let first = String::from_utf8_lossy(first);
    if let Some(rest) = first.strip_prefix("dentlab-") {
        let word = rest.split([' ', '\r']).next().unwrap_or_default();
        return match word {
            "replay" => Ok(OpenKind::Replay),
            "snapshot" => Ok(OpenKind::Snapshot),
            other => Err(format!(
                "line 1:1: a dentlab-{other} file, which the sandbox does not open: {EXPECTED}"
            )),
        };
    }
    // A head cut inside a character is still text.
    let text = match std::str::from_utf8(head) {
        Ok(t) => t,
        Err(e) if e.error_len().is_none() => {
            std::str::from_utf8(&head[..e.valid_up_to()]).unwrap_or_default()
        }
        Err(_) => return Err(format!("line 1:1: not text: {EXPECTED}")),
    };
    let ron_name = name.extension().is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    let sbc_name = name.extension().is_some_and(|e| e.eq_ignore_ascii_case("sbc"));
    // XML: an optional byte order mark, then a declaration or an element.
    let xml = text.trim_start_matches('\u{feff}').trim_start();
    if sbc_name || xml.starts_with("<?xml") || xml.starts_with("<Definitions") {
        return Ok(OpenKind::Blueprint);
    }
    let rest = after_comments(text);
    let starts_ron = rest.starts_with('(') || rest.starts_with("#![");
    if ron_name || starts_ron {
        Ok(OpenKind::Scenario)
    } else {
        Err(format!("line 1:1: {EXPECTED}"))
    }
}

/// `text` from its first character that is not white space or a comment.
fn after_comments(mut text: &str) -> &str {
    loop {
        text = text.trim_start();
        if let Some(rest) = text.strip_prefix("//") {
            text = rest.split_once('\n').map_or("", |(_, r)| r);
        } else if let Some(rest) = text.strip_prefix("/*") {
            text = rest.split_once("*/").map_or("", |(_, r)| r);
        } else {
            return text;
        }
    }
}

/// The kind of the file at `path` (its first [`HEAD_BYTES`] read).
///
/// # Errors
/// `PATH: what`: it cannot be read, is not a regular file, or [`kind_of_head`]'s.
pub fn kind_of(path: &Path) -> Result<OpenKind, String> {
    let named = |e: String| format!("{}: {e}", path.display());
    if !std::fs::metadata(path).map_err(|e| named(e.to_string()))?.is_file() {
        return Err(named(format!("not a file: {EXPECTED}")));
    }
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(HEAD_BYTES).read_to_end(&mut head))
        .map_err(|e| named(e.to_string()))?;
    kind_of_head(path, &head).map_err(named)
}

/// What [`open`] opened.
#[derive(Clone, Debug, PartialEq)]
pub struct Opened {
    /// Its kind.
    pub kind: OpenKind,
    /// The scenario file the session now follows (reloaded when edited), for a scenario.
    pub scenario_path: Option<PathBuf>,
    /// Something the designer should know (a replay cut off, what a blueprint became).
    pub note: Option<String>,
    /// A blueprint's import report, to show whole.
    pub report: Option<String>,
}

/// Opens `path` as the session: a scenario or a replay as a new session journalled to the
/// first free name of `journal` (`STEM-N.replay`; none without one), a snapshot as
/// [`Session::load_state`] does (not journalled). The speed is kept. Nothing changes on an
/// error.
///
/// # Errors
/// The file's kind is unknown, or it does not load (the error names the file, and line:col
/// where there is one).
pub fn open(
    path: &Path,
    session: &mut Session,
    journal: Option<PathBuf>,
) -> Result<Opened, String> {
    let kind = kind_of(path)?;
    let mut note = None;
    let mut report = None;
    let next = match kind {
        OpenKind::Blueprint => {
            let (loaded, r) =
                crate::import::load_blueprint_scenario(path, None).map_err(|e| e.to_string())?;
            note = Some(format!(
                "{} blocks read, {} dentlab blocks in {} grid(s)",
                r.blocks_read,
                r.cubes,
                r.grids.len()
            ));
            report = Some(r.to_string());
            Session::new(loaded, None, journal).map_err(|e| e.to_string())?
        }
        OpenKind::Scenario => {
            let loaded = crate::scenario::load_scenario(path).map_err(|e| e.to_string())?;
            Session::new(loaded, None, journal).map_err(|e| e.to_string())?
        }
        OpenKind::Replay => {
            let r = crate::replay::load_replay(path).map_err(|e| e.to_string())?;
            if let Some(why) = r.warning() {
                note = Some(format!("{why}; opened its {} whole ticks", r.ticks.len()));
            }
            Session::from_replay(r, journal).map_err(|e| e.to_string())?
        }
        OpenKind::Snapshot => {
            session.load_state(path).map_err(|e| e.to_string())?;
            return Ok(Opened { kind, scenario_path: None, note: None, report: None });
        }
    };
    let speed = session.speed;
    *session = next;
    session.speed = speed;
    let scenario_path = (kind == OpenKind::Scenario).then(|| path.to_path_buf());
    Ok(Opened { kind, scenario_path, note, report })
}

/// A file the sandbox can open, for the lists.
#[derive(Clone, Debug, PartialEq)]
pub struct Openable {
    /// The file.
    pub path: PathBuf,
    /// Its kind.
    pub kind: OpenKind,
    /// When it was last written.
    pub modified: SystemTime,
}

/// The files of `dirs` the sandbox can open, newest first (by name where equal), at most
/// `limit` (each folder's first [`MAX_SCANNED`] entries are looked at; a folder that cannot
/// be read gives none).
pub fn openable_files(dirs: &[PathBuf], limit: usize) -> Vec<Openable> {
    let mut found: Vec<Openable> = Vec::new();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else { continue };
        for entry in entries.take(MAX_SCANNED).flatten() {
            let path = entry.path();
            if found.iter().any(|f| f.path == path) {
                continue;
            }
            let Ok(meta) = entry.metadata() else { continue };
            if !meta.is_file() {
                continue;
            }
            if let Ok(kind) = kind_of(&path) {
                let modified = meta.modified().unwrap_or(SystemTime::UNIX_EPOCH);
                found.push(Openable { path, kind, modified });
            }
        }
    }
    found.sort_by(|a, b| b.modified.cmp(&a.modified).then_with(|| a.path.cmp(&b.path)));
    found.truncate(limit);
    found
}

/// Where a file dropped as bytes (no path: a browser, some file managers) is kept to be
/// opened: `dir/NAME`, numbered on when taken, written atomically.
///
/// # Errors
/// The file cannot be written (`PATH: what`).
pub fn keep_dropped(dir: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, String> {
    let name = Path::new(name).file_name().map(|n| n.to_string_lossy().into_owned());
    let name = name.filter(|n| !n.is_empty()).unwrap_or_else(|| "dropped".into());
    let p = Path::new(&name);
    let stem = p.file_stem().map_or("dropped".into(), |s| s.to_string_lossy().into_owned());
    let ext = p.extension().map_or("bin".into(), |e| e.to_string_lossy().into_owned());
    let _ = std::fs::create_dir_all(dir);
    let path = super::files::unique_path(dir, &stem, &ext);
    crate::output::write_atomic(&path, bytes).map_err(|e| e.to_string())?;
    Ok(path)
}
