//! The `dentlab` command line.

use clap::{Parser, Subcommand};
use dentlab::batch::{self, Shard};
use dentlab::render::View;
use dentlab::render::headless::{PngOptions, render_scenario};
use dentlab::runner::{RunOptions, dump_bones_json, format_report, run_scenario};
use dentlab::scenario::{
    ScenarioError, check_regular_file, find_scenarios, load_config, load_scenario,
};
use dentlab::{calibrate::calibration_report, demo::run_demo};
use dentlab_components::config::SimulationConfiguration;
use std::path::PathBuf;
use std::process::ExitCode;

/// `dentlab --version`: the version, and the vector features the simulation was built with
/// (`.ci/run` checks the golden replays under a baseline x86-64 build too).
const LONG_VERSION: &str = match (dentlab_systems::BUILT_WITH_AVX2, dentlab_systems::BUILT_WITH_FMA)
{
    (true, true) => concat!(env!("CARGO_PKG_VERSION"), "\nsimulation built with: avx2 on, fma on"),
    (true, false) => {
        concat!(env!("CARGO_PKG_VERSION"), "\nsimulation built with: avx2 on, fma off")
    }
    (false, true) => {
        concat!(env!("CARGO_PKG_VERSION"), "\nsimulation built with: avx2 off, fma on")
    }
    (false, false) => {
        concat!(env!("CARGO_PKG_VERSION"), "\nsimulation built with: avx2 off, fma off")
    }
};

/// dentlab: playtest block-grid deformation.
#[derive(Parser)]
#[command(version, long_version = LONG_VERSION, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the interactive sandbox on SCENARIO or REPLAY (the default, on a built-in hull).
    Sandbox {
        /// A scenario (RON) or a replay; the built-in hull if omitted.
        input: Option<PathBuf>,
        /// Journal the session to this replay file (default: under
        /// ~/.local/share/dentlab/sessions/).
        #[arg(long, value_name = "FILE")]
        journal: Option<PathBuf>,
        /// Do not journal the session.
        #[arg(long)]
        no_journal: bool,
        /// Seed instead of the scenario's.
        #[arg(long)]
        seed: Option<u64>,
        /// Exit after N frames (smoke tests).
        #[arg(long, value_name = "N")]
        frames: Option<u64>,
        /// With --frames, save a screenshot of the window before exiting.
        #[arg(long, value_name = "FILE", requires = "frames")]
        screenshot: Option<PathBuf>,
        /// Start playing instead of paused.
        #[arg(long)]
        play: bool,
        /// The tool selected at the start (inspect, destroy, remove, grind, damage, repair,
        /// shoot, explode, impact, throw, place).
        #[arg(long, value_name = "TOOL")]
        tool: Option<String>,
        /// The right panel's tab at the start (tuning, calibration, inspect, ab, help).
        #[arg(long, value_name = "TAB")]
        tab: Option<String>,
        /// Start an A/B compare: the same inputs under this configuration file (RON) as B.
        #[arg(long, value_name = "CONFIG")]
        compare: Option<PathBuf>,
        /// Draw blocks with the models of this model map (RON, docs/rendering.md), over the
        /// scenario's `models`; reloaded when its files change.
        #[arg(long, value_name = "MAP")]
        models: Option<PathBuf>,
    },
    /// Run the built-in headless demo: hit a small hull with every trigger, print what moved.
    Demo {
        /// Scenario seed for the random pass.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Run a scenario headless and print a summary per trigger.
    Run {
        /// The scenario file (RON).
        scenario: PathBuf,
        /// Ticks to run instead of the scenario's.
        #[arg(long)]
        ticks: Option<u64>,
        /// Seed instead of the scenario's.
        #[arg(long)]
        seed: Option<u64>,
        /// Print the state hash every N ticks.
        #[arg(long, value_name = "N")]
        hash: Option<u64>,
        /// Write every non-zero bone (lattice index, offset in metres) as JSON.
        #[arg(long, value_name = "FILE")]
        dump_bones: Option<PathBuf>,
        /// Record the run as a replay (its inputs and hash per tick).
        #[arg(long, value_name = "FILE")]
        record: Option<PathBuf>,
        /// Save the whole simulation state (a snapshot) to FILE, at the end or --at-tick.
        #[arg(long, value_name = "FILE")]
        save_state: Option<PathBuf>,
        /// With --save-state, the tick to save at (0 to the run's ticks; default: the end).
        #[arg(long, value_name = "N", requires = "save_state")]
        at_tick: Option<u64>,
        /// Render the final state offscreen to a PNG (for a replay, with --to-tick: tick N).
        #[arg(long, value_name = "FILE")]
        png: Option<PathBuf>,
        /// For a replay: reach tick N from the nearest keyframe, print its state hash and
        /// whether it is the recorded one.
        #[arg(long, value_name = "N")]
        to_tick: Option<u64>,
        /// With --png, also write FILE-stem_NNNNNN.png every N ticks (from tick 0).
        #[arg(long, value_name = "N", requires = "png", value_parser = clap::value_parser!(u64).range(1..))]
        png_every: Option<u64>,
        /// Picture size.
        #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// How faces are coloured.
        #[arg(long, value_enum, default_value_t = View::Shaded)]
        view: View,
        /// Camera eye in grid metres, over the scenario's camera.
        #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
        camera_eye: Option<glam::Vec3>,
        /// Camera target in grid metres, over the scenario's camera.
        #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
        camera_target: Option<glam::Vec3>,
        /// With --png, draw blocks with the models of this model map (RON,
        /// docs/rendering.md), over the scenario's `models`.
        #[arg(long, value_name = "MAP")]
        models: Option<PathBuf>,
    },
    /// Run the expectations of every scenario found under PATHS (default: scenarios/).
    Verify {
        /// Scenario files or directories.
        paths: Vec<PathBuf>,
        /// Scenarios run at once (1 to 1024; default: every core).
        #[arg(long, value_name = "N", value_parser = batch::parse_jobs)]
        jobs: Option<usize>,
        /// Run only shard I of N of the sorted scenario list: the Ith scenario and every Nth
        /// after it (docs/batch.md).
        #[arg(long, value_name = "I/N", value_parser = Shard::parse)]
        shard: Option<Shard>,
        /// Write the results as JSON (shards' results: `dentlab merge`).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Run a scenario under N seeds; report per-bone mean and spread of the final offsets.
    Sweep {
        /// The scenario file (RON).
        scenario: PathBuf,
        /// How many seeds, from the scenario's own (1 to 1,000,000).
        #[arg(long, default_value_t = 16)]
        seeds: u64,
        /// Write every bone's statistics as JSON (shards' statistics: `dentlab merge`).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Rows of the table (largest spread first).
        #[arg(long, default_value_t = 15)]
        top: usize,
        /// Seeds run at once (1 to 1024; default: every core).
        #[arg(long, value_name = "N", value_parser = batch::parse_jobs)]
        jobs: Option<usize>,
        /// Run only shard I of N of the seeds: the Ith seed and every Nth after it
        /// (docs/batch.md).
        #[arg(long, value_name = "I/N", value_parser = Shard::parse)]
        shard: Option<Shard>,
    },
    /// Merge the --json results of a verify's or a sweep's shards into the report one run
    /// would give (docs/batch.md).
    Merge {
        /// The shards' result files: every shard of the run, each once.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Write the merged results (JSON, as one run's --json).
        #[arg(short, long, value_name = "FILE")]
        output: Option<PathBuf>,
        /// For a sweep: rows of the table (largest spread first).
        #[arg(long, default_value_t = 15)]
        top: usize,
    },
    /// Import a Space Engineers ship blueprint (bp.sbc): print what was read and write it as
    /// a scenario (docs/import.md).
    Import {
        /// The blueprint file (XML).
        blueprint: PathBuf,
        /// The scenario to write (default: the blueprint's path with the extension .ron).
        #[arg(short, long, value_name = "SCENARIO")]
        output: Option<PathBuf>,
        /// A mapping file (RON) instead of the built-in assets/blueprint_map.ron.
        #[arg(long, value_name = "MAP")]
        map: Option<PathBuf>,
    },
    /// Print the deformation table beside its fit, and how all 16 corner positions look.
    Calibrate {
        /// A configuration file (RON) whose table to report; the defaults if omitted.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Also render the calibration sheet (all 16 positions side by side, heatmap,
        /// labelled with the measured corner displacement in mm) to this PNG.
        #[arg(long, value_name = "FILE")]
        png: Option<PathBuf>,
    },
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or("expected WxH, e.g. 1280x720")?;
    let w: u32 = w.trim().parse().map_err(|e| format!("width: {e}"))?;
    let h: u32 = h.trim().parse().map_err(|e| format!("height: {e}"))?;
    if !(1..=8192).contains(&w) || !(1..=8192).contains(&h) {
        return Err("width and height must be in 1..=8192".into());
    }
    Ok((w, h))
}

fn parse_vec3(s: &str) -> Result<glam::Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(glam::Vec3::new(x, y, z)),
        _ => Err("expected three finite numbers X,Y,Z".into()),
    }
}

fn input_error(e: ScenarioError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

/// `dentlab import FILE.sbc [-o SCENARIO] [--map MAP]`: the report on standard output, the
/// scenario written whole (or not at all) once it loads as a scenario.
fn import_blueprint(
    blueprint: &std::path::Path,
    output: Option<PathBuf>,
    map: Option<PathBuf>,
) -> ExitCode {
    let out = output.unwrap_or_else(|| blueprint.with_extension("ron"));
    if let Err(e) = dentlab::output::check_writable(&out) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let standard = SimulationConfiguration::standard();
    let ship = match dentlab::import::import_file(blueprint, map.as_deref(), &standard, 0) {
        Ok(s) => s,
        Err(e) => return input_error(e),
    };
    print!("{}", ship.report);
    let text = dentlab::import::scenario_text(&ship);
    if let Err(e) = dentlab::scenario::parse_scenario(&out, &text) {
        return input_error(e);
    }
    if let Err(e) = dentlab::output::write_atomic(&out, text.as_bytes()) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    println!("scenario written to {}", out.display());
    ExitCode::SUCCESS
}

fn run_replay(path: &std::path::Path) -> ExitCode {
    let replay = match dentlab::replay::load_replay(path) {
        Ok(r) => r,
        Err(e) => return input_error(e),
    };
    if let Some(why) = replay.warning() {
        let n = replay.ticks.len();
        let what = if replay.is_cut_off() { "replaying its" } else { "replaying all" };
        eprintln!("warning: {}: {why}; {what} {n} whole ticks", path.display());
    }
    match dentlab::replay::check_replay(&replay) {
        Err(e) => input_error(e),
        Ok(c) => match c.first_divergence {
            None => {
                println!(
                    "{}: replay of {} ticks reproduces every recorded hash",
                    path.display(),
                    c.ticks
                );
                ExitCode::SUCCESS
            }
            Some(d) => report_divergence(path, &replay, d),
        },
    }
}

/// Prints where a replay first diverged, `(tick, recorded, got)`, with why that may be
/// expected; the exit status of a replay that does not reproduce.
fn report_divergence(
    path: &std::path::Path,
    replay: &dentlab::replay::Replay,
    (tick, want, got): (u64, u64, u64),
) -> ExitCode {
    println!("{}: diverges at tick {tick}: recorded {want:#018x}, got {got:#018x}", path.display());
    if let Some(note) = replay.divergence_note(tick) {
        println!("  note: {note}");
    }
    ExitCode::FAILURE
}

/// `dentlab run REPLAY --to-tick N [--png FILE]`.
fn seek_replay(path: &std::path::Path, n: u64, png: Option<&PngOptions>) -> ExitCode {
    use dentlab::seek::{SeekError, SeekOptions, Seeker};
    let read = dentlab::scenario::read_file_bytes(path, dentlab::scenario::MAX_REPLAY_BYTES);
    let bytes = match read {
        Ok(b) => b,
        Err(e) => return input_error(e),
    };
    let replay = match dentlab::replay::parse_replay_bytes(path, &bytes) {
        Ok(r) => r,
        Err(e) => return input_error(e),
    };
    let recorded = replay.ticks.len() as u64;
    if let Some(why) = replay.warning() {
        let what = if replay.is_cut_off() { "seeking within its" } else { "seeking within all" };
        eprintln!("warning: {}: {why}; {what} {recorded} whole ticks", path.display());
    }
    if n == 0 || n > recorded {
        let valid = match recorded {
            0 => "it holds no whole tick".to_string(),
            r => format!("expected a tick in 1..={r}"),
        };
        eprintln!("error: {}: --to-tick {n}: {valid}", path.display());
        return ExitCode::from(2);
    }
    if let Some(p) = png
        && let Err(e) = dentlab::output::check_writable(&p.file)
    {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    // The seeker takes its own copy: the replay stays for its divergence notes.
    let copy = dentlab::replay::Replay {
        scenario: replay.scenario.clone(),
        ticks: replay.ticks.clone(),
        version: replay.version,
        hash_version: replay.hash_version,
        ending: replay.ending.clone(),
    };
    let opts = SeekOptions::for_replay(bytes.len() as u64, replay.ticks.len() as u64);
    let cache = dentlab::seek::cache::cache_path(dentlab::seek::cache::replay_key(&bytes).1);
    let opened = match (&cache, opts.codec.is_some()) {
        (Some(c), true) => Seeker::open_cached(copy, &bytes, opts, c),
        (None, true) => {
            eprintln!("note: no keyframe cache folder (set DENTLAB_KEYFRAME_CACHE or HOME)");
            Seeker::open(copy, opts)
        }
        (_, false) => Seeker::open(copy, opts),
    };
    let (mut seeker, open) = match opened {
        Ok(s) => s,
        Err(e) => return input_error(e),
    };
    if let Some(note) = &open.cache_note {
        eprintln!("note: {note}");
    }
    let kept = format!(
        "{} keyframe(s) every {} ticks, {} of them whole ({} bytes)",
        open.keyframes, open.every, open.whole, open.keyframe_bytes
    );
    if open.from_cache {
        let t = open.time.as_secs_f64();
        println!("{}: opened from its keyframe cache in {t:.2} s: {kept}", path.display());
    } else {
        let t = open.time.as_secs_f64();
        println!(
            "{}: opened in {t:.2} s: {} ticks run, the recorded hash checked at {} of them, {kept}",
            path.display(),
            open.ran,
            open.checked
        );
    }
    if let Some(d) = open.first_divergence
        && d.0 <= n
    {
        return report_divergence(path, &replay, d);
    }
    let r = match seeker.seek(n) {
        Ok(r) => r,
        Err(SeekError::Scenario(e)) => return input_error(e),
        Err(e) => {
            eprintln!("error: {}: --to-tick {n}: {e}", path.display());
            return ExitCode::from(2);
        }
    };
    let how = format!("from tick {}, {} ticks simulated", r.from, r.simulated);
    let mut code = ExitCode::SUCCESS;
    match r.recorded {
        Some(want) if want != r.hash => {
            println!(
                "{}: tick {n}: state hash {:#018x}, recorded {want:#018x}: DIFFERS ({how})",
                path.display(),
                r.hash
            );
            code = ExitCode::FAILURE;
        }
        _ => println!(
            "{}: tick {n}: state hash {:#018x}, the recorded one ({how})",
            path.display(),
            r.hash
        ),
    }
    if let Some(opts) = png {
        let scenario = seeker.scenario().clone();
        match dentlab::render::headless::render_state(&scenario, seeker.simulation(), opts) {
            Ok(p) => println!(
                "  tick {n} on {}: {} quads, {:.1} ms drawing; {}",
                p.adapter,
                p.quads,
                p.render_time.as_secs_f64() * 1e3,
                opts.file.display()
            ),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    if let Some(d) = open.first_divergence {
        return report_divergence(path, &replay, d);
    }
    code
}

/// Whether `path` starts like a snapshot file (`dentlab-snapshot `).
fn is_snapshot(path: &std::path::Path) -> bool {
    use std::io::Read as _;
    let mut head = [0u8; 17];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|_| dentlab::snapshot::looks_like_snapshot(&head))
}

/// `dentlab run SNAPSHOT`: the world's summary.
fn show_snapshot(path: &std::path::Path) -> ExitCode {
    match dentlab::snapshot::load_state(path) {
        Ok(s) => {
            let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
            print!("{}", dentlab::snapshot::summary_text(path, &s, bytes));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// What is wrong with `--save-state`/`--at-tick` (and `--record` of a scenario that starts
/// from a snapshot), checked before the run.
fn check_save_state(
    loaded: &dentlab::scenario::LoadedScenario,
    opts: &RunOptions,
    record: &Option<PathBuf>,
    save_state: &Option<PathBuf>,
    at_tick: Option<u64>,
) -> Option<String> {
    let ticks = opts.ticks.unwrap_or(loaded.scenario.ticks);
    if let (Some(_), Some(n)) = (save_state, at_tick)
        && n > ticks
    {
        return Some(format!("--at-tick {n} is beyond the run's {ticks} ticks"));
    }
    if record.is_some() && loaded.scenario.start_from.is_some() {
        return Some(format!(
            "{}: --record cannot record a scenario with start_from: a replay carries only the \
             scenario's text, not the snapshot it starts from; record the run the snapshot was \
             saved from instead",
            loaded.path.display()
        ));
    }
    None
}

/// A progress bar of `len` steps on standard error, drawn only on a terminal.
fn progress_bar(len: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}

/// The worker threads of `--jobs` (default: every core), or the exit status of an error.
fn workers(jobs: Option<usize>) -> Result<batch::Workers, ExitCode> {
    batch::Workers::new(jobs.unwrap_or_else(batch::default_jobs)).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// Checks before the runs that `json` can be written, rather than after them.
fn check_output(json: Option<&std::path::Path>) -> Result<(), ExitCode> {
    match json.map(dentlab::output::check_writable) {
        Some(Err(e)) => {
            eprintln!("error: {e}");
            Err(ExitCode::from(2))
        }
        _ => Ok(()),
    }
}

/// Writes a result file whole, then says so: `  WHAT written to PATH`.
fn write_results(path: &std::path::Path, text: &str, what: &str) -> Result<(), ExitCode> {
    if let Err(e) = dentlab::output::write_atomic(path, text.as_bytes()) {
        eprintln!("error: {e}");
        return Err(ExitCode::from(2));
    }
    println!("  {what} written to {}", path.display());
    Ok(())
}

/// `dentlab verify [PATHS…] [--jobs N] [--shard I/N] [--json FILE]`.
fn verify(
    paths: Vec<PathBuf>,
    jobs: Option<usize>,
    shard: Option<Shard>,
    json: Option<PathBuf>,
) -> ExitCode {
    let paths = if paths.is_empty() { vec![PathBuf::from("scenarios")] } else { paths };
    // A path given that is not there is a typo to say, not an empty folder.
    if let Some(missing) = paths.iter().find(|p| std::fs::metadata(p).is_err()) {
        eprintln!("error: {}: no such file or directory", missing.display());
        return ExitCode::from(2);
    }
    let files = find_scenarios(&paths);
    if files.is_empty() {
        eprintln!("error: no scenarios (*.ron) under {paths:?}");
        return ExitCode::from(2);
    }
    if let Err(code) = check_output(json.as_deref()) {
        return code;
    }
    let workers = match workers(jobs) {
        Ok(w) => w,
        Err(code) => return code,
    };
    let shard = shard.unwrap_or(Shard::WHOLE);
    let bar = progress_bar(shard.len_of(files.len() as u64));
    let run = batch::verify::run_verify(&files, shard, &workers, batch::ctrl_c_flag(), |e| {
        bar.suspend(|| println!("{}", e.line()));
        bar.inc(1);
    });
    bar.finish_and_clear();
    print!("{}", run.totals_text());
    if let Some(path) = json
        && let Err(code) = write_results(&path, &run.to_json(), "results")
    {
        return code;
    }
    ExitCode::from(run.exit_code())
}

/// `dentlab sweep SCENARIO [--seeds N] [--json FILE] [--top K] [--jobs N] [--shard I/N]`.
fn sweep(
    scenario: &std::path::Path,
    seeds: u64,
    json: Option<PathBuf>,
    top: usize,
    jobs: Option<usize>,
    shard: Option<Shard>,
) -> ExitCode {
    let loaded = match load_scenario(scenario) {
        Ok(l) => l,
        Err(e) => return input_error(e),
    };
    if let Err(e) = dentlab::runner::sweep_seeds(&loaded, seeds) {
        return input_error(e);
    }
    if let Err(code) = check_output(json.as_deref()) {
        return code;
    }
    let workers = match workers(jobs) {
        Ok(w) => w,
        Err(code) => return code,
    };
    let shard = shard.unwrap_or(Shard::WHOLE);
    let bar = progress_bar(shard.len_of(seeds));
    let stop = batch::ctrl_c_flag();
    let run = batch::sweep::run_sweep(&loaded, seeds, shard, &workers, stop, |n| {
        bar.set_position(n);
    });
    bar.finish_and_clear();
    let run = match run {
        Ok(r) => r,
        Err(e) => return input_error(e),
    };
    print!("{}", run.report(top));
    if let Some(path) = json
        && let Err(code) = write_results(&path, &run.to_json(), "statistics")
    {
        return code;
    }
    ExitCode::from(run.exit_code())
}

/// `dentlab merge FILE… [-o OUT] [--top K]`: the report (and with `-o` the result file) of
/// one run, exiting as that run would; 2 for files that are not the shards of one run.
fn merge(files: &[PathBuf], output: Option<PathBuf>, top: usize) -> ExitCode {
    if let Err(code) = check_output(output.as_deref()) {
        return code;
    }
    let merged = match batch::merge::merge_files(files) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let (text, json, code, what) = match &merged {
        batch::merge::Results::Verify(v) => (v.report(), v.to_json(), v.exit_code(), "results"),
        batch::merge::Results::Sweep(s) => {
            (s.report(top), s.to_json(), s.exit_code(), "statistics")
        }
    };
    print!("{text}");
    if let Some(path) = output
        && let Err(code) = write_results(&path, &json, what)
    {
        return code;
    }
    ExitCode::from(code)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let default = Command::Sandbox {
        input: None,
        journal: None,
        no_journal: false,
        seed: None,
        frames: None,
        screenshot: None,
        play: false,
        tool: None,
        tab: None,
        compare: None,
        models: None,
    };
    match cli.command.unwrap_or(default) {
        Command::Sandbox {
            input,
            journal,
            no_journal,
            seed,
            frames,
            screenshot,
            play,
            tool,
            tab,
            compare,
            models,
        } => dentlab::sandbox::run(&dentlab::sandbox::SandboxOptions {
            input,
            journal,
            no_journal,
            frames,
            screenshot,
            seed,
            play,
            tool,
            tab,
            compare,
            models,
        }),
        Command::Demo { seed } => {
            print!("{}", run_demo(seed));
            ExitCode::SUCCESS
        }
        Command::Run {
            scenario,
            ticks,
            seed,
            hash,
            dump_bones,
            record,
            save_state,
            at_tick,
            png,
            to_tick,
            png_every,
            size,
            view,
            camera_eye,
            camera_target,
            models,
        } => {
            // A directory, a device or a FIFO is refused before anything reads it.
            if let Err(e) = check_regular_file(&scenario) {
                return input_error(e);
            }
            if dentlab::replay::is_replay(&scenario) {
                if let Some(n) = to_tick {
                    let png = png.map(|file| PngOptions {
                        size,
                        view,
                        eye: camera_eye,
                        target: camera_target,
                        models: models.clone(),
                        ..PngOptions::new(file)
                    });
                    return seek_replay(&scenario, n, png.as_ref());
                }
                if png.is_some() {
                    eprintln!(
                        "error: --png renders a scenario, or with --to-tick N a replay's tick N; \
                         {} is a replay",
                        scenario.display()
                    );
                    return ExitCode::from(2);
                }
                return run_replay(&scenario);
            }
            if to_tick.is_some() {
                eprintln!(
                    "error: --to-tick seeks a replay; {} is not one (record one with --record)",
                    scenario.display()
                );
                return ExitCode::from(2);
            }
            if is_snapshot(&scenario) {
                return show_snapshot(&scenario);
            }
            let loaded = match load_scenario(&scenario) {
                Ok(l) => l,
                Err(e) => return input_error(e),
            };
            let opts = RunOptions { ticks, seed, hash_every: hash };
            if let Err(e) = opts.validate(&loaded) {
                return input_error(e);
            }
            if let Some(e) = check_save_state(&loaded, &opts, &record, &save_state, at_tick) {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
            // Every output can be written, checked before the run rather than after it.
            let outputs = [&dump_bones, &record, &png, &save_state].into_iter().flatten();
            if let Some(e) = outputs.filter_map(|p| dentlab::output::check_writable(p).err()).next()
            {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
            let report = match run_scenario(&loaded, &opts) {
                Ok(r) => r,
                Err(e) => return input_error(e),
            };
            print!("{}", format_report(&loaded, &report));
            if let Some(path) = dump_bones {
                let json = match dump_bones_json(&loaded, &opts) {
                    Ok(j) => j,
                    Err(e) => return input_error(e),
                };
                if let Err(e) = dentlab::output::write_atomic(&path, json.as_bytes()) {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
                println!("  bones written to {}", path.display());
            }
            if let Some(path) = record {
                // The run recorded is the one above: the same ticks and seed.
                match dentlab::replay::record_to_file(&loaded, &opts, &path) {
                    Ok(n) => println!("  replay of {n} ticks written to {}", path.display()),
                    Err(e) => {
                        eprintln!("error: {e}");
                        return ExitCode::from(2);
                    }
                }
            }
            if let Some(path) = save_state {
                let at = at_tick.unwrap_or(report.ticks);
                match dentlab::snapshot::save_scenario_state(&loaded, &opts, at, &path) {
                    Ok((snap, n)) => {
                        let d = snap.deformed_bones();
                        let per = if d == 0 { 0.0 } else { n as f64 / d as f64 };
                        println!(
                            "  state at tick {at} written to {} ({n} bytes, {d} deformed bones, \
                             {per:.1} bytes each)",
                            path.display()
                        );
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        return ExitCode::from(2);
                    }
                }
            }
            if let Some(file) = png {
                let opts = PngOptions {
                    every: png_every,
                    size,
                    view,
                    eye: camera_eye,
                    target: camera_target,
                    ticks,
                    seed,
                    models,
                    ..PngOptions::new(file)
                };
                match render_scenario(&loaded, &opts) {
                    Ok(r) => {
                        println!(
                            "  {} picture(s) on {}: {} quads, {:.1} ms drawing, {} bytes uploaded; last {}",
                            r.written.len(),
                            r.adapter,
                            r.quads,
                            r.render_time.as_secs_f64() * 1e3,
                            r.uploaded.bone_bytes + r.uploaded.quad_bytes,
                            r.written.last().map(|p| p.display().to_string()).unwrap_or_default()
                        );
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        return ExitCode::from(2);
                    }
                }
            }
            if report.failures.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE }
        }
        Command::Verify { paths, jobs, shard, json } => verify(paths, jobs, shard, json),
        Command::Sweep { scenario, seeds, json, top, jobs, shard } => {
            sweep(&scenario, seeds, json, top, jobs, shard)
        }
        Command::Merge { files, output, top } => merge(&files, output, top),
        Command::Import { blueprint, output, map } => import_blueprint(&blueprint, output, map),
        Command::Calibrate { config, png } => {
            let cfg = match config {
                Some(path) => match load_config(&path) {
                    Ok(c) => c,
                    Err(e) => return input_error(e),
                },
                None => SimulationConfiguration::standard(),
            };
            print!("{}", calibration_report(&cfg.cube_grid_deformation));
            if let Some(file) = png {
                match dentlab::sandbox::calibration::write_sheet(&cfg, &file) {
                    Ok(adapter) => println!("\ncalibration sheet on {adapter}: {}", file.display()),
                    Err(e) => {
                        eprintln!("error: {e}");
                        return ExitCode::from(2);
                    }
                }
            }
            ExitCode::SUCCESS
        }
    }
}
