//! Frame timing of the sandbox window, headless, at 1280×720 on the built-in hull: the app's
//! own frame ([`SandboxApp::frame`] in egui's `run_ui`) painted by egui's wgpu renderer into
//! an offscreen target on one device ([`HeadlessWindow`]), with the viewport's picture shown
//! two ways in the same run:
//! - **read-back** (the baseline, how the window showed it before): drawn on a device of its
//!   own, read back, turned into a `ColorImage` and uploaded as an egui texture;
//! - **direct**: drawn on the window's device into a texture egui samples.
//!
//! What is timed, per frame: from the input handed to egui to the frame submitted to the
//! queue (`app`: `run_ui` over the app's frame — ticks, panels, the viewport's picture;
//! `+ paint`: tessellation, egui's texture and buffer uploads, its render pass, the submit),
//! as this thread's CPU time (`CPU`: the app's own work, not the driver's threads — on
//! lavapipe the "GPU" is threads of this process competing for the same cores — nor time
//! blocked waiting for the GPU) and as elapsed time (`wall`). After each frame the bench
//! waits for the GPU, untimed except in `to GPU done`, so no frame pays for the one before.
//! The targets are on the CPU time.
//!
//! Three kinds of frame: idle (nothing changes: the viewport draws nothing), orbit (an arrow
//! key turns the camera: the picture is drawn again every frame) and a Destroy click on the
//! hull (synthetic pointer events, paused: the click's tick runs in that frame), and the
//! number of frames from the click to its visible effect in the painted window (1: the
//! frame that got the click shows it). Targets: direct ≤ half the read-back time per orbit
//! frame and per click; the effect in the next frame.
//!
//! Run with `cargo bench --bench frame` (`-- --quick`, or `DENTLAB_BENCH_QUICK=1`, for a
//! short run; `-- --scenario FILE` measures that scenario's grids after the built-in hull's,
//! e.g. an imported ship).
#![allow(missing_docs)]

use dentlab::sandbox::app::{SandboxApp, ViewportPath};
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::frame::HeadlessWindow;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::SandboxUi;
use dentlab::scenario::{LoadedScenario, load_scenario};
use std::time::{Duration, Instant};

const SIZE: (u32, u32) = (1280, 720);

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The CPU time of the calling thread so far (not of the driver's threads: on lavapipe the
/// "GPU" is other threads of this process).
fn thread_cpu() -> Duration {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// Medians of one kind of frame, ms.
struct Medians {
    app_cpu: f64,
    total_cpu: f64,
    total_wall: f64,
    done_wall: f64,
}

/// One path: its window and app.
struct Side {
    win: HeadlessWindow,
    app: SandboxApp,
    direct: bool,
    samples: Vec<[f64; 4]>,
}

impl Side {
    fn new(direct: bool, scenario: &LoadedScenario) -> Self {
        let win = HeadlessWindow::new(SIZE).expect("a wgpu adapter");
        let session = Session::new(scenario.clone(), None, None).expect("the scenario builds");
        let mut ui = SandboxUi::new(session, None);
        ui.tool = Tool::Destroy;
        let mut app = SandboxApp::new(ui);
        app.path = if direct { ViewportPath::Direct } else { ViewportPath::ReadBack };
        Self { win, app, direct, samples: Vec::new() }
    }

    /// One frame, waited for afterwards; its times recorded when `keep`.
    fn frame(&mut self, events: Vec<egui::Event>, keep: bool) {
        let (w0, c0) = (Instant::now(), thread_cpu());
        let out = self.win.run(&mut self.app, events, self.direct);
        let c1 = thread_cpu();
        self.win.paint(out);
        let (w2, c2) = (Instant::now(), thread_cpu());
        self.win.wait();
        let w3 = Instant::now();
        if keep {
            self.samples.push([ms(c1 - c0), ms(c2 - c0), ms(w2 - w0), ms(w3 - w0)]);
        }
    }

    fn take(&mut self) -> Medians {
        let s = std::mem::take(&mut self.samples);
        let m = |i: usize| median(s.iter().map(|v| v[i]).collect());
        Medians { app_cpu: m(0), total_cpu: m(1), total_wall: m(2), done_wall: m(3) }
    }
}

fn key(k: egui::Key, pressed: bool) -> egui::Event {
    egui::Event::Key {
        key: k,
        physical_key: None,
        pressed,
        repeat: false,
        modifiers: egui::Modifiers::NONE,
    }
}

fn pointer(p: egui::Pos2, pressed: bool) -> egui::Event {
    egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    }
}

/// Whether two window pictures differ inside `r` (pixels), leaving out `hole` if given.
fn differs(
    a: &image::RgbaImage,
    b: &image::RgbaImage,
    r: egui::Rect,
    hole: Option<egui::Rect>,
) -> bool {
    let (x0, y0) = (r.min.x.max(0.0) as u32, r.min.y.max(0.0) as u32);
    let (x1, y1) = ((r.max.x as u32).min(a.width()), (r.max.y as u32).min(a.height()));
    (y0..y1).any(|y| {
        (x0..x1).any(|x| {
            !hole.is_some_and(|h| h.contains(egui::pos2(x as f32, y as f32)))
                && a.get_pixel(x, y) != b.get_pixel(x, y)
        })
    })
}

/// A click at `p`: the pointer is moved there first (an untimed frame: the hover settles),
/// then pressed and released in one timed frame. Returns the frames from the click to its
/// visible effect in the viewport (the pointer leaves after the click frame, so the hover
/// mark, the same before and in the click frame, is gone from the settled frames).
fn click(side: &mut Side, p: egui::Pos2) -> Option<u32> {
    // The tool's preview under the cursor is redrawn for the block behind once the one under
    // it goes, then goes when the pointer leaves: the effect looked for is the hull's.
    side.app.ui.show_previews = false;
    side.frame(vec![egui::Event::PointerMoved(p)], false);
    side.frame(Vec::new(), false);
    let before = side.win.read_back();
    let tick = side.app.ui.session.tick();
    side.frame(vec![pointer(p, true), pointer(p, false)], true);
    if side.app.ui.session.tick() != tick + 1 {
        eprintln!("the click at {p:?} did not act: {}", side.app.ui.status);
        return None;
    }
    // The picture itself: the timeline bar under it, drawn before the viewport takes the
    // click, marks the click a frame later.
    let layout = &side.app.ui.layout;
    let view = layout.pictures.first().copied().unwrap_or(layout.viewport);
    let mut shots = vec![side.win.read_back()];
    side.frame(vec![egui::Event::PointerGone], false);
    shots.push(side.win.read_back());
    side.frame(Vec::new(), false);
    shots.push(side.win.read_back());
    let settled = shots.last().expect("three");
    let hole = egui::Rect::from_center_size(p, egui::vec2(24.0, 24.0));
    if !differs(&before, settled, view, None) {
        eprintln!("the click at {p:?} changed nothing visible");
        return None;
    }
    // The first frame that differs from the one before the click and shows all of the
    // settled picture (the hover mark aside).
    shots
        .iter()
        .position(|s| differs(&before, s, view, None) && !differs(s, settled, view, Some(hole)))
        .map(|i| i as u32 + 1)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick")
        || std::env::var("DENTLAB_BENCH_QUICK").is_ok_and(|v| v == "1");
    let counts = if quick { (9, 5, 3) } else { (61, 31, 11) };
    let info = match HeadlessWindow::new(SIZE) {
        Ok(w) => w.state.adapter.get_info(),
        Err(e) => {
            eprintln!("SKIPPED: no wgpu adapter ({e})");
            if std::env::var_os("DENTLAB_REQUIRE_ADAPTER").is_some_and(|v| v == "1") {
                std::process::exit(1);
            }
            return;
        }
    };
    let (idle_n, orbit_n, click_n) = counts;
    println!(
        "dentlab frame benchmark: the sandbox window headless on {} ({:?}, {:?}), {}x{}; \
         medians of {idle_n} idle frames, {orbit_n} orbit frames, {click_n} clicks",
        info.name, info.backend, info.device_type, SIZE.0, SIZE.1
    );
    println!(
        "timed: input to submitted frame (app = SandboxApp::frame in run_ui; + paint = \
         tessellation, egui-wgpu uploads, pass, submit); CPU = this thread's CPU time (not the \
         driver's threads, not time blocked waiting), wall = elapsed; the GPU is waited for \
         after each frame, untimed but in 'to GPU done'"
    );
    measure("the built-in hull", &default_scenario(), counts);
    if let Some(path) = args.iter().position(|a| a == "--scenario").and_then(|i| args.get(i + 1)) {
        match load_scenario(std::path::Path::new(path)) {
            Ok(s) => measure(path, &s, counts),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2);
            }
        }
    }
}

/// Both paths on `scenario`'s grids: the rows and the targets, printed.
fn measure(
    label: &str,
    scenario: &LoadedScenario,
    (idle_n, orbit_n, click_n): (usize, usize, usize),
) {
    let blocks: usize = {
        let s = Session::new(scenario.clone(), None, None).expect("the scenario builds");
        let mut w = s.built.sim.world;
        let mut q = w.query::<&dentlab_components::BlockGrid>();
        q.iter(&w).map(|g| g.len()).sum()
    };
    println!("\n{label}: {blocks} blocks");
    let mut read = Side::new(false, scenario);
    let mut direct = Side::new(true, scenario);
    // Warm-up: the first frames make the renderers and compile every pipeline.
    for _ in 0..4 {
        read.frame(Vec::new(), false);
        direct.frame(Vec::new(), false);
    }
    assert!(!read.app.viewport_is_direct(), "the read-back side reads back");
    assert!(direct.app.viewport_is_direct(), "the direct side draws on the window's device");
    let mut rows: Vec<(String, f64, f64, Option<f64>)> = Vec::new();
    let mut rows_of = |kind: &str, r: Medians, d: Medians, target: Option<f64>| {
        rows.push((format!("{kind}: app, CPU"), r.app_cpu, d.app_cpu, None));
        rows.push((format!("{kind}: + paint, CPU"), r.total_cpu, d.total_cpu, target));
        rows.push((format!("{kind}: + paint, wall"), r.total_wall, d.total_wall, None));
        rows.push((format!("{kind}: to GPU done, wall"), r.done_wall, d.done_wall, None));
    };
    // Idle: nothing changes.
    let renders = (read.app.stats.renders, direct.app.stats.renders);
    for _ in 0..idle_n {
        read.frame(Vec::new(), true);
        direct.frame(Vec::new(), true);
    }
    let idle_pictures = (read.app.stats.renders - renders.0, direct.app.stats.renders - renders.1);
    rows_of("idle", read.take(), direct.take(), None);
    // Orbit: the camera turns every frame.
    for i in 0..orbit_n {
        let k = if i % 2 == 0 { egui::Key::ArrowRight } else { egui::Key::ArrowLeft };
        read.frame(vec![key(k, true), key(k, false)], true);
        direct.frame(vec![key(k, true), key(k, false)], true);
    }
    rows_of("orbit", read.take(), direct.take(), Some(0.5));
    // Clicks: Destroy on the hull around the viewport's middle, paused.
    let centre = direct.app.ui.layout.viewport.center();
    let mut latency: (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    for i in 0..click_n {
        let p = centre + egui::vec2((i % 4) as f32 * 14.0 - 21.0, (i / 4) as f32 * 14.0 - 14.0);
        latency.0.extend(click(&mut read, p));
        latency.1.extend(click(&mut direct, p));
    }
    rows_of("click", read.take(), direct.take(), Some(0.5));
    println!("{:<28} {:>12} {:>12} {:>8}  target", "median, ms", "read-back", "direct", "ratio");
    for (name, r, d, target) in rows {
        let t = match target {
            Some(t) if d <= r * t => format!("direct <= {t} x read-back: met"),
            Some(t) => format!("direct <= {t} x read-back: NOT met"),
            None => String::new(),
        };
        println!("{name:<28} {r:>12.2} {d:>12.2} {:>8.2}  {t}", d / r);
    }
    let frames = |v: &[u32]| match (v.iter().min(), v.iter().max()) {
        (Some(a), Some(b)) if a == b => format!("{a}"),
        (Some(a), Some(b)) => format!("{a}-{b}"),
        _ => "-".into(),
    };
    let met = |v: &[u32]| v.len() == click_n && v.iter().all(|&f| f == 1);
    println!(
        "{:<28} {:>12} {:>12} {:>8}  next frame (1): {}",
        "frames click -> visible",
        frames(&latency.0),
        frames(&latency.1),
        "",
        if met(&latency.0) && met(&latency.1) { "met" } else { "NOT met" }
    );
    println!(
        "{:<28} {:>12} {:>12} {:>8}  none: {}",
        "pictures in idle frames",
        idle_pictures.0,
        idle_pictures.1,
        "",
        if idle_pictures == (0, 0) { "met" } else { "NOT met" }
    );
}
