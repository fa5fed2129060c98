//! The interactive sandbox (`cargo run --release`, `dentlab sandbox [SCENARIO|REPLAY]`).
//!
//! - [`session`]: the scenario running tick by tick, its controls, journal, export.
//! - [`journal`]: the session's replay, written by a thread of its own.
//! - [`open`]: the files File › Open and a drop open (scenarios, replays, snapshots).
//! - [`tools`]: what a click makes (the scenario runner's own events).
//! - [`effect`]: what an action did, measured over the tick that applied it.
//! - [`undo`]: undo and redo of the designer's actions.
//! - [`view`]: orbit camera and picking (the core's cell traversal).
//! - [`calibration`]: the 16-position calibration sheet.
//! - [`ui`]: every panel, drawn into an egui `Ui` without a GPU (tested headless), one module
//!   per panel over the shared `SandboxUi` state: `commands` (keys, buttons, files), `controls`
//!   (the top bar), `tools` (the tool panel, legends), `tuning`, `calibration`, `inspect`,
//!   `compare`, `help` (the tabs), `viewport` (the picture and its overlays).
//! - [`app`]: the eframe window; the viewport is the renderer's picture, drawn on the
//!   window's own device into a texture egui samples.
//! - [`frame`]: the window's frame without a window (benchmarks, tests).

pub mod app;
pub mod calibration;
pub mod effect;
pub mod files;
pub mod frame;
pub mod journal;
pub mod open;
pub mod session;
pub mod tools;
pub mod ui;
pub mod undo;
pub mod view;

use crate::scenario::{LoadedScenario, ScenarioError, load_scenario, parse_scenario};
use session::Session;
use std::path::{Path, PathBuf};

/// The built-in start, `scenarios/sandbox.ron`.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/sandbox.ron");

/// The built-in scenario, loaded.
pub fn default_scenario() -> LoadedScenario {
    parse_scenario(Path::new("scenarios/sandbox.ron"), DEFAULT_SCENARIO)
        .expect("the built-in sandbox scenario parses")
}

/// How the sandbox starts.
#[derive(Clone, Debug, Default)]
pub struct SandboxOptions {
    /// A scenario or replay (the built-in one if `None`).
    pub input: Option<PathBuf>,
    /// Journal path (default: [`default_journal`]); taken, the first free `STEM-N.replay`
    /// beside it.
    pub journal: Option<PathBuf>,
    /// No journal at all.
    pub no_journal: bool,
    /// Exit after this many frames.
    pub frames: Option<u64>,
    /// With `frames`, a screenshot of the window before exiting.
    pub screenshot: Option<PathBuf>,
    /// Seed instead of the scenario's.
    pub seed: Option<u64>,
    /// Start playing.
    pub play: bool,
    /// The tool selected at the start (a toolbar label, any case).
    pub tool: Option<String>,
    /// The right panel's tab at the start (its label, any case; `ab` for A/B).
    pub tab: Option<String>,
    /// Start an A/B compare with this configuration file as B.
    pub compare: Option<PathBuf>,
    /// Draw blocks with the models of this model map (over the scenario's `models`).
    pub models: Option<PathBuf>,
}

/// The default journal folder: `$XDG_DATA_HOME/dentlab/sessions`, else
/// `$HOME/.local/share/dentlab/sessions`, else under the temporary folder.
pub fn sessions_dir() -> PathBuf {
    sessions_dir_from(std::env::var_os("XDG_DATA_HOME"), std::env::var_os("HOME"))
}

/// [`sessions_dir`] for these values of `XDG_DATA_HOME` and `HOME`. As the XDG base
/// directory specification says, a value that is empty or not an absolute path is ignored
/// (it would put journals under whatever folder the sandbox was started in).
pub fn sessions_dir_from(
    xdg_data_home: Option<std::ffi::OsString>,
    home: Option<std::ffi::OsString>,
) -> PathBuf {
    let absolute = |v: Option<std::ffi::OsString>| v.map(PathBuf::from).filter(|p| p.is_absolute());
    let base = absolute(xdg_data_home)
        .or_else(|| absolute(home).map(|h| h.join(".local/share")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("dentlab").join("sessions")
}

/// The default journal: `session-UNIXSECS-PID.replay` in [`sessions_dir`] (created new, so a
/// name taken after all — a second sandbox of this process in the same second — moves on to
/// `…-1.replay`).
pub fn default_journal() -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    sessions_dir().join(format!("session-{secs}-{}.replay", std::process::id()))
}

/// Opens the session the options ask for.
pub fn open_session(opts: &SandboxOptions) -> Result<(Session, Option<PathBuf>), ScenarioError> {
    let journal = if opts.no_journal {
        None
    } else {
        Some(opts.journal.clone().unwrap_or_else(default_journal))
    };
    match &opts.input {
        None => Ok((Session::new(default_scenario(), opts.seed, journal)?, None)),
        Some(p) if crate::replay::is_replay(p) => {
            let r = crate::replay::load_replay(p)?;
            if let Some(why) = r.warning() {
                eprintln!(
                    "warning: {}: {why}; opening its {} whole ticks",
                    p.display(),
                    r.ticks.len()
                );
            }
            Ok((Session::from_replay(r, journal)?, None))
        }
        Some(p) => {
            let (loaded, blueprint) = load_input(p)?;
            // A blueprint is imported once: edits to it are not followed as a scenario's are.
            let follow = (!blueprint).then(|| p.clone());
            Ok((Session::new(loaded, opts.seed, journal)?, follow))
        }
    }
}

/// A scenario file, or a Space Engineers blueprint (told as File › Open tells it) imported with
/// the default map, its report printed; the flag says which.
fn load_input(p: &std::path::Path) -> Result<(LoadedScenario, bool), ScenarioError> {
    if open::kind_of(p).is_ok_and(|k| k == open::OpenKind::Blueprint) {
        let (loaded, report) = crate::import::load_blueprint_scenario(p, None)?;
        eprint!("{report}");
        return Ok((loaded, true));
    }
    Ok((load_scenario(p)?, false))
}

/// Whether a window could be opened at all.
pub fn has_display() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|x| !x.is_empty()))
}

/// `dentlab sandbox`: the window, or without a display the headless run and how to get one.
pub fn run(opts: &SandboxOptions) -> std::process::ExitCode {
    use std::process::ExitCode;
    let (session, scenario_path) = match open_session(opts) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if !has_display() {
        eprintln!("dentlab sandbox: no display (neither DISPLAY nor WAYLAND_DISPLAY is set).");
        return headless_fallback(opts);
    }
    if let Some(j) = session.current_journal() {
        println!("journal: {}", j.display());
    }
    if let Some(e) = session.journal_error() {
        eprintln!("warning: no journal: {e}");
    }
    let models = opts.models.clone().or_else(|| ui_models_of(&session));
    let mut ui = ui::SandboxUi::new(session, scenario_path);
    if let Some(path) = models {
        match ui::ModelWatch::open(path) {
            Ok(w) => ui.models = w,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    ui.session.playing = opts.play;
    if let Some(name) = &opts.tool {
        match tools::Tool::ALL.iter().find(|t| t.label().eq_ignore_ascii_case(name)) {
            Some(t) => ui.tool = *t,
            None => eprintln!("warning: no tool {name:?}; see --help"),
        }
    }
    if let Some(path) = &opts.compare {
        let cfg = crate::scenario::load_config(path);
        match cfg {
            Ok(c) => {
                ui.start_compare();
                if let Some(cmp) = &mut ui.compare {
                    cmp.config = c;
                }
                ui.rerun_compare();
                ui.tab = ui::Tab::Compare;
            }
            Err(e) => {
                // The error names the file itself.
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    if let Some(name) = &opts.tab {
        let plain = |s: &str| s.replace('/', "").to_ascii_lowercase();
        match ui::Tab::ALL.iter().find(|(_, l)| plain(l) == plain(name)) {
            Some((t, _)) => ui.tab = *t,
            None => eprintln!("warning: no tab {name:?} (tuning, calibration, inspect, ab, help)"),
        }
    }
    ui.files_dir = sessions_dir().display().to_string();
    let mut app = app::SandboxApp::new(ui);
    app.exit_after = opts.frames;
    app.exit_screenshot = opts.screenshot.clone();
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 720.0])
            .with_title("dentlab sandbox"),
        wgpu_options: wgpu_options(),
        ..Default::default()
    };
    match eframe::run_native("dentlab sandbox", native, Box::new(move |_cc| Ok(Box::new(app)))) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dentlab sandbox: could not open a window: {e}");
            headless_fallback(opts)
        }
    }
}

/// eframe's wgpu setup with the renderer's device (its limits,
/// [`crate::render::gpu::device_descriptor`]) on every adapter but GL, whose devices the
/// renderer cannot use anyway: the viewport is drawn on the window's device.
pub fn wgpu_options() -> eframe::egui_wgpu::WgpuConfiguration {
    use eframe::egui_wgpu::WgpuSetup;
    let mut options = eframe::egui_wgpu::WgpuConfiguration::default();
    if let WgpuSetup::CreateNew(setup) = &mut options.wgpu_setup {
        let egui_default = setup.device_descriptor.clone();
        setup.device_descriptor = std::sync::Arc::new(move |adapter: &wgpu::Adapter| {
            if adapter.get_info().backend == wgpu::Backend::Gl {
                egui_default(adapter)
            } else {
                crate::render::gpu::device_descriptor(adapter)
            }
        });
    }
    options
}

/// Runs the scenario headless, prints its summary, writes a PNG and says how to open the
/// window.
pub fn headless_fallback(opts: &SandboxOptions) -> std::process::ExitCode {
    use std::process::ExitCode;
    let loaded = match &opts.input {
        Some(p) if !crate::replay::is_replay(p) => match load_input(p) {
            Ok((l, _)) => l,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
        _ => default_scenario(),
    };
    eprintln!("Running {:?} headless instead.", loaded.scenario.name);
    let ropts = crate::runner::RunOptions { seed: opts.seed, ..Default::default() };
    match crate::runner::run_scenario(&loaded, &ropts) {
        Ok(r) => print!("{}", crate::runner::format_report(&loaded, &r)),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    let png =
        opts.screenshot.clone().unwrap_or_else(|| std::env::temp_dir().join("dentlab-sandbox.png"));
    let popts = crate::render::headless::PngOptions {
        seed: opts.seed,
        models: opts.models.clone(),
        ..crate::render::headless::PngOptions::new(&png)
    };
    match crate::render::headless::render_scenario(&loaded, &popts) {
        Ok(r) => println!(
            "picture: {}",
            r.written.last().map(|p| p.display().to_string()).unwrap_or_default()
        ),
        Err(e) => eprintln!("no picture: {e}"),
    }
    eprintln!(
        "To open the window, run on a desktop, or under a virtual display:\n  xvfb-run -a -s \"-screen 0 1280x720x24\" dentlab sandbox"
    );
    if opts.input.is_none() {
        // The built-in hull starts untouched (the window is where it gets hit): show a
        // newcomer where damage can be seen without one.
        eprintln!(
            "The built-in hull starts undamaged. To see damage without a window:\n  dentlab run scenarios/explosion_near_hull.ron --png hull.png --view heatmap"
        );
    }
    ExitCode::SUCCESS
}

/// The model map a session's scenario names, if any.
fn ui_models_of(session: &session::Session) -> Option<PathBuf> {
    session.loaded.models_path()
}
