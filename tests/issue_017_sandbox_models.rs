//! The sandbox follows its model map on disk: an edited model that loads replaces the models
//! (the viewports make their renderers again), and a bad one — an OBJ with a NaN vertex, a
//! missing texture, a map that does not parse — keeps the last good models and says why on
//! the status line, never a panic.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::{ModelWatch, SandboxUi};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

const CUBE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n\
f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";

/// A fresh folder of this test's own (tests run in parallel).
fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dentlab-models-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` to `path` with a modification time `secs` seconds after a fixed past time,
/// so that each edit is seen as one whatever the file system's clock resolution.
fn write_at(path: &Path, text: &str, secs: u64) {
    std::fs::write(path, text).unwrap();
    let f = std::fs::File::options().write(true).open(path).unwrap();
    f.set_modified(SystemTime::UNIX_EPOCH + Duration::from_secs(1_700_000_000 + secs)).unwrap();
}

#[test]
fn an_edited_model_reloads_and_a_bad_edit_keeps_the_last_good_models() {
    let d = folder("reload");
    let obj = d.join("cube.obj");
    let map = d.join("models.ron");
    write_at(&obj, CUBE, 1);
    write_at(&map, r#"(models: [(kind: "light_armor", obj: "cube.obj")])"#, 1);
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.models = ModelWatch::open(map.clone()).expect("the map loads");
    assert_eq!(ui.models.version, 1);
    assert_eq!(ui.models.good.as_ref().unwrap().models[0].triangles.len(), 12);
    // Nothing changed: nothing happens.
    assert_eq!(ui.models.poll(), None);

    // A NaN vertex: refused, the cube stays, and the line names the file.
    write_at(&obj, &CUBE.replace("v 1 1 1", "v 1 nan 1"), 2);
    let line = ui.models.poll().expect("the edit is seen");
    assert!(line.contains("the last good ones stay") && line.contains("cube.obj"), "{line}");
    assert_eq!(ui.models.version, 1, "no new models");
    assert_eq!(ui.models.good.as_ref().unwrap().models[0].triangles.len(), 12);
    // Seen once: the next poll says nothing more.
    assert_eq!(ui.models.poll(), None);

    // Fixed, with one face more split in two (a quad as two triangles): reloaded.
    write_at(&obj, &CUBE.replace("f 2 4 8 6", "f 2 4 8\nf 2 8 6"), 3);
    let line = ui.models.poll().expect("the fix is seen");
    assert!(line.starts_with("models reloaded from"), "{line}");
    assert_eq!(ui.models.version, 2);
    assert!(ui.models.error.is_none());

    // A map that does not parse: the models stay.
    write_at(&map, "(models: [(kind: ", 4);
    let line = ui.models.poll().expect("the edit is seen");
    assert!(line.contains("models.ron"), "{line}");
    assert_eq!(ui.models.version, 2);
    assert!(ui.models.good.is_some());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_status_line_reports_a_bad_reload_within_a_second() {
    let d = folder("status");
    let obj = d.join("cube.obj");
    let map = d.join("models.ron");
    write_at(&obj, CUBE, 1);
    write_at(&map, r#"(models: [(kind: "light_armor", obj: "cube.obj")])"#, 1);
    let mut ui = SandboxUi::new(Session::new(default_scenario(), None, None).unwrap(), None);
    ui.models = ModelWatch::open(map).unwrap();
    std::fs::remove_file(&obj).unwrap();
    // The window's logic polls the files once a second.
    ui.logic(0.0, 2.0);
    assert!(ui.status.contains("the last good ones stay"), "{}", ui.status);
    assert!(ui.models.good.is_some());
    let _ = std::fs::remove_dir_all(&d);
}
