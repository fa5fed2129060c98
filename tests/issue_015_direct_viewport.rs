//! The viewport drawn on the window's own device (issue 15, point 8): each picture used to be
//! drawn on a device of its own, read back and uploaded as an egui texture (184 ms a frame,
//! 0.4–1.1 s from a click to its effect). Now it is drawn into a texture egui samples. These
//! check that the window shows the same pixels both ways, that an unchanged frame draws and
//! uploads nothing, that a click shows in the frame that got it, and that the A/B
//! side-by-side picture is drawn the same way.
//!
//! Render tests: they skip loudly without a wgpu adapter (`DENTLAB_REQUIRE_ADAPTER=1` makes
//! that a failure).

use dentlab::sandbox::app::{SandboxApp, ViewportPath};
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::frame::HeadlessWindow;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::view::Hit;
use dentlab_systems::prelude::GridId;
use glam::{IVec3, Vec3};

const SIZE: (u32, u32) = (1280, 720);

fn app(path: ViewportPath) -> SandboxApp {
    let session = Session::new(default_scenario(), None, None).expect("built-in scenario");
    let mut app = SandboxApp::new(SandboxUi::new(session, None));
    app.path = path;
    app
}

/// A window, or `None` (skipped, loudly) without an adapter.
fn window(test: &str) -> Option<HeadlessWindow> {
    dentlab::render::gpu_or_skip(test)?;
    Some(HeadlessWindow::new(SIZE).expect("an adapter was found just now"))
}

/// A Destroy on the hull's roof (cell layer 25), from above, then its tick.
fn dent(app: &mut SandboxApp) {
    app.ui.tool = Tool::Destroy;
    app.ui.click(&Hit {
        grid: GridId(0),
        cell: IVec3::new(8, 8, 25),
        point: Vec3::new(2.125, 2.125, 6.5),
        normal: Vec3::Z,
        distance: 10.0,
    });
}

/// Pixels that differ between two pictures of one size.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    assert_eq!(a.dimensions(), b.dimensions());
    a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count()
}

#[test]
fn the_window_shows_the_same_pixels_drawn_directly_as_read_back() {
    let (Some(mut wd), Some(mut wr)) = (
        window("the_window_shows_the_same_pixels_drawn_directly_as_read_back"),
        window("the_window_shows_the_same_pixels_drawn_directly_as_read_back"),
    ) else {
        return;
    };
    let (mut d, mut r) = (app(ViewportPath::Direct), app(ViewportPath::ReadBack));
    for (win, app, direct) in [(&mut wd, &mut d, true), (&mut wr, &mut r, false)] {
        dent(app);
        for _ in 0..3 {
            win.frame(app, Vec::new(), direct);
        }
        win.wait();
    }
    assert!(d.viewport_is_direct(), "the direct app draws on the window's device");
    assert!(!r.viewport_is_direct(), "the read-back app has a device of its own");
    // The pictures themselves (what a screenshot saves), byte for byte.
    let (pd, pr) = (d.viewport_image().expect("a picture"), r.viewport_image().expect("a picture"));
    assert_eq!(pd.dimensions(), pr.dimensions());
    assert_eq!(differing(&pd, &pr), 0, "the direct picture read back is the read-back one");
    // The whole window as painted: the same, within 1 pixel in 1000.
    let (a, b) = (wd.read_back(), wr.read_back());
    let n = differing(&a, &b);
    let allowed = (SIZE.0 * SIZE.1 / 1000) as usize;
    if n > allowed {
        let dir = std::env::temp_dir().join("dentlab-render-tests");
        let _ = std::fs::create_dir_all(&dir);
        let _ = a.save(dir.join("direct-window.png"));
        let _ = b.save(dir.join("read-back-window.png"));
    }
    assert!(n <= allowed, "{n} of {} pixels differ (at most {allowed})", SIZE.0 * SIZE.1);
    // And the hull is in it: the viewport is not the "no GPU picture" grey.
    let v = d.ui.layout.viewport;
    let c = a.get_pixel(v.center().x as u32, v.center().y as u32);
    assert_ne!(c.0, [30, 30, 30, 255], "the viewport shows a picture");
}

#[test]
fn an_unchanged_frame_draws_and_uploads_nothing_for_the_viewport() {
    let Some(mut win) = window("an_unchanged_frame_draws_and_uploads_nothing_for_the_viewport")
    else {
        return;
    };
    for path in [ViewportPath::Direct, ViewportPath::ReadBack] {
        let mut a = app(path);
        let direct = path == ViewportPath::Direct;
        // The first frames settle the panels' layout (and the viewport's size).
        for _ in 0..4 {
            win.frame(&mut a, Vec::new(), direct);
        }
        let (draws, pictures) = (a.viewport_draws(), a.stats.renders);
        assert!(draws >= 1, "{path:?}: a picture of the still hull");
        for _ in 0..3 {
            let t = win.frame(&mut a, Vec::new(), direct);
            assert!(t.textures_uploaded.is_empty(), "{path:?}: an unchanged frame uploads nothing");
        }
        assert_eq!(a.viewport_draws(), draws, "{path:?}: unchanged frames draw nothing");
        assert_eq!(a.stats.renders, pictures, "{path:?}: nor count a picture");
        // A changed world is drawn again, once; on the direct path without an upload.
        dent(&mut a);
        let t = win.frame(&mut a, Vec::new(), direct);
        assert_eq!(a.viewport_draws(), draws + 1, "{path:?}: the dent is drawn");
        let shown = a.viewport_texture().expect("a texture");
        assert_eq!(
            t.textures_uploaded.contains(&shown),
            !direct,
            "{path:?}: the picture is uploaded only on the read-back path"
        );
        win.frame(&mut a, Vec::new(), direct);
        assert_eq!(a.viewport_draws(), draws + 1, "{path:?}: and then nothing again");
        win.wait();
    }
}

#[test]
fn a_click_shows_in_the_frame_that_got_it() {
    let Some(mut win) = window("a_click_shows_in_the_frame_that_got_it") else {
        return;
    };
    let mut a = app(ViewportPath::Direct);
    a.ui.tool = Tool::Destroy;
    for _ in 0..3 {
        win.frame(&mut a, Vec::new(), true);
    }
    let p = a.ui.layout.viewport.center();
    win.frame(&mut a, vec![egui::Event::PointerMoved(p)], true);
    win.frame(&mut a, Vec::new(), true);
    win.wait();
    let before = win.read_back();
    let (tick, draws) = (a.ui.session.tick(), a.viewport_draws());
    let press = |pressed| egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    win.frame(&mut a, vec![press(true), press(false)], true);
    win.wait();
    assert_eq!(a.ui.session.tick(), tick + 1, "the click's tick ran: {}", a.ui.status);
    assert_eq!(a.viewport_draws(), draws + 1, "and was drawn in that frame");
    let after = win.read_back();
    let v = a.ui.layout.viewport;
    let changed = (v.min.y as u32..v.max.y as u32)
        .flat_map(|y| (v.min.x as u32..v.max.x as u32).map(move |x| (x, y)))
        .filter(|&(x, y)| before.get_pixel(x, y) != after.get_pixel(x, y))
        .count();
    assert!(changed > 0, "the frame that got the click shows the destroyed block");
}

#[test]
fn side_by_side_b_is_drawn_on_the_window_device_too() {
    let Some(mut win) = window("side_by_side_b_is_drawn_on_the_window_device_too") else {
        return;
    };
    let mut a = app(ViewportPath::Direct);
    a.ui.start_compare();
    a.ui.compare.as_mut().expect("started").side_by_side = true;
    a.ui.rerun_compare();
    for _ in 0..4 {
        win.frame(&mut a, Vec::new(), true);
    }
    let draws = a.viewport_draws();
    assert!(draws >= 2, "A and B are drawn ({draws} pictures)");
    // Neither picture went through an egui upload: still frames upload nothing at all.
    let t = win.frame(&mut a, Vec::new(), true);
    assert!(t.textures_uploaded.is_empty(), "side by side, a still frame uploads nothing");
    assert_eq!(a.viewport_draws(), draws, "and draws nothing");
    win.wait();
    // Both halves of the viewport show a picture, not the "no GPU picture" grey.
    let img = win.read_back();
    let v = a.ui.layout.viewport;
    for x in [v.min.x + v.width() * 0.25, v.min.x + v.width() * 0.75] {
        let c = img.get_pixel(x as u32, v.center().y as u32);
        assert_ne!(c.0, [30, 30, 30, 255], "a picture at x = {x}");
    }
}
