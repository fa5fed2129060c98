//! Opening files: the Open window (a path field and the openable files of that folder), the
//! File menu's recent files, a file dropped on the window; each asks first when work is not
//! exported (`Confirm::Open`).

use super::commands::mtime;
use super::{Confirm, SandboxUi};
use crate::render::renderer::world_bounds_m;
use crate::sandbox::open::{MAX_LISTED, OpenKind, Openable, RECENT_FILES, openable_files};
use crate::sandbox::tools::ToolParams;
use crate::sandbox::view::OrbitCamera;
use std::path::{Path, PathBuf};

/// The Open window and the File menu's lists.
#[derive(Clone, Debug, Default)]
pub struct Opening {
    /// Whether the Open window is up.
    pub window: bool,
    /// The window's path field: a folder to list, or a file to open.
    pub path: String,
    /// The files listed, with the field they were listed for (listed again when it changes).
    pub(super) listed: Option<(String, Vec<Openable>)>,
    /// The File menu's recent files, while the menu is open.
    pub(super) recent: Option<Vec<Openable>>,
    /// Where the sessions opened are journalled: the first free `STEM-N.replay` of the
    /// sandbox's journal (none when it started without one).
    pub journal: Option<PathBuf>,
    /// The last blueprint opened and its import report, shown in a window until closed.
    pub report: Option<(String, String)>,
}

/// How a listed file is labelled: `tiny.ron (scenario)`.
pub fn file_label(f: &Openable) -> String {
    let name = f
        .path
        .file_name()
        .map_or_else(|| f.path.display().to_string(), |n| n.to_string_lossy().into_owned());
    format!("{name} ({})", f.kind.label())
}

impl SandboxUi {
    /// Opens `path` as the session (File › Open, a drop): at once when nothing is unexported,
    /// else after a question.
    pub fn ask_open(&mut self, path: PathBuf) {
        if self.unexported {
            self.confirm = Some(Confirm::Open(path));
        } else {
            self.open_path(&path);
        }
    }

    /// Opens `path`, a scenario, replay or snapshot told by its first line
    /// (`sandbox::open::open`): a new session with a new journal (a snapshot as Load state).
    /// A file that does not open changes nothing; the status line says why.
    pub fn open_path(&mut self, path: &Path) {
        match crate::sandbox::open::open(path, &mut self.session, self.opening.journal.clone()) {
            Ok(o) => {
                self.scenario_path = o.scenario_path;
                self.scenario_mtime = self.scenario_path.as_deref().and_then(mtime);
                let mut text = match o.kind {
                    OpenKind::Scenario => format!("opened scenario {}", path.display()),
                    OpenKind::Replay => format!(
                        "opened replay {} (its inputs are the timeline, {} ticks)",
                        path.display(),
                        self.session.end_tick()
                    ),
                    OpenKind::Snapshot => format!(
                        "opened snapshot {} at tick {} (not journalled)",
                        path.display(),
                        self.session.tick()
                    ),
                    OpenKind::Blueprint => format!("opened blueprint {}", path.display()),
                };
                if let Some(j) = self.session.current_journal() {
                    text.push_str(&format!("; journal {}", j.display()));
                }
                if let Some(n) = o.note {
                    text.push_str(&format!("; {n}"));
                }
                self.status = text;
                self.opening.report = o.report.map(|r| (path.display().to_string(), r));
            }
            Err(e) => {
                self.status = format!("open failed: {e}");
                return;
            }
        }
        self.generation += 1;
        self.requests.rebuild = true;
        self.compare = None;
        self.draft_follows_live();
        self.params = ToolParams::from_config(&self.draft);
        self.inspected = None;
        self.unexported = false;
        self.seed_field = self.session.seed;
        self.jump_field = 0;
        let bounds = world_bounds_m(&mut self.session.built.sim.world);
        let cam = crate::render::headless::resolve_camera(&self.session.loaded, bounds, None, None);
        self.orbit = OrbitCamera::from_camera(&cam);
        self.opening.window = false;
    }

    /// Shows the Open window, its field at the files folder (Ctrl+O, File › Open…).
    pub fn show_open_window(&mut self) {
        self.opening.window = true;
        if self.opening.path.is_empty() {
            self.opening.path = self.files_dir.clone();
        }
        self.opening.listed = None;
    }

    /// The File menu's recent files: the newest [`RECENT_FILES`] openable files of the files
    /// folder and the current scenario's folder.
    pub fn recent_files(&self) -> Vec<Openable> {
        let mut dirs = vec![PathBuf::from(&self.files_dir)];
        if let Some(d) = self.scenario_path.as_deref().and_then(Path::parent) {
            dirs.push(if d.as_os_str().is_empty() { PathBuf::from(".") } else { d.to_path_buf() });
        }
        openable_files(&dirs, RECENT_FILES)
    }

    /// The File menu: Open… and the recent files (listed when the menu opens).
    pub(super) fn file_menu_ui(&mut self, ui: &mut egui::Ui) {
        let mut chosen = None;
        let menu = ui.menu_button("File", |ui| {
            let open = ui.button("Open…").on_hover_text(
                "a scenario, replay or snapshot (Ctrl+O); or drop a file on the window",
            );
            if open.clicked() {
                self.show_open_window();
                ui.close();
            }
            ui.separator();
            if self.opening.recent.is_none() {
                self.opening.recent = Some(self.recent_files());
            }
            let recent = self.opening.recent.as_deref().unwrap_or_default();
            if recent.is_empty() {
                ui.weak("no recent files (the files folder, the scenario's folder)");
            }
            for f in recent {
                if ui.button(file_label(f)).on_hover_text(f.path.display().to_string()).clicked() {
                    chosen = Some(f.path.clone());
                    ui.close();
                }
            }
        });
        if menu.inner.is_none() {
            self.opening.recent = None;
        }
        if let Some(p) = chosen {
            self.opening.recent = None;
            self.ask_open(p);
        }
    }

    /// The Open window: the path field (a folder lists its openable files, newest first; a
    /// file opens with Open) and the list (clicking opens).
    pub(super) fn open_window_ui(&mut self, ctx: &egui::Context) {
        self.report_window_ui(ctx);
        if !self.opening.window {
            return;
        }
        let mut up = true;
        let mut chosen = None;
        egui::Window::new("Open a file")
            .open(&mut up)
            .collapsible(false)
            .default_width(460.0)
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    ui.label("path");
                    ui.add(egui::TextEdit::singleline(&mut self.opening.path).desired_width(300.0))
                        .on_hover_text("a folder to list, or a file to open");
                    if ui.button("Open").on_hover_text("open the file the path names").clicked() {
                        chosen = Some(PathBuf::from(&self.opening.path));
                    }
                });
                if self.opening.listed.as_ref().is_none_or(|(of, _)| *of != self.opening.path) {
                    let dir = PathBuf::from(&self.opening.path);
                    let files =
                        if dir.is_dir() { openable_files(&[dir], MAX_LISTED) } else { vec![] };
                    self.opening.listed = Some((self.opening.path.clone(), files));
                }
                let files = self.opening.listed.as_ref().map_or(&[][..], |(_, f)| &f[..]);
                ui.weak("scenarios (.ron), replays, snapshots and blueprints (.sbc), newest first");
                if files.is_empty() {
                    ui.weak("none here");
                }
                egui::ScrollArea::vertical().max_height(320.0).show(ui, |ui| {
                    for f in files {
                        let b =
                            ui.button(file_label(f)).on_hover_text(f.path.display().to_string());
                        if b.clicked() {
                            chosen = Some(f.path.clone());
                        }
                    }
                });
            });
        if !up {
            self.opening.window = false;
        }
        if let Some(p) = chosen {
            self.opening.window = false;
            self.ask_open(p);
        }
    }

    /// The import report of the blueprint just opened: what was read, imported, approximated
    /// and left unknown, the grids and the ship's box (closed with its ×).
    fn report_window_ui(&mut self, ctx: &egui::Context) {
        let Some((file, report)) = &self.opening.report else { return };
        let mut up = true;
        egui::Window::new("Imported blueprint").open(&mut up).default_width(520.0).show(
            ctx,
            |ui| {
                ui.label(file.as_str());
                egui::ScrollArea::vertical().max_height(360.0).show(ui, |ui| {
                    ui.monospace(report.as_str());
                });
            },
        );
        if !up {
            self.opening.report = None;
        }
    }

    /// A file dropped on the window opens (the first, if several); while one is dragged over
    /// the window, a line says so.
    pub(super) fn dropped_files_ui(&mut self, ctx: &egui::Context) {
        let (dropped, hovering) =
            ctx.input(|i| (i.raw.dropped_files.clone(), !i.raw.hovered_files.is_empty()));
        if hovering {
            egui::Area::new(egui::Id::unique("drop hint"))
                .order(egui::Order::Foreground)
                .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
                .show(ctx, |ui| {
                    ui.label(
                        egui::RichText::new(
                            "drop to open: a scenario, a replay, a snapshot or a ship blueprint",
                        )
                        .heading(),
                    );
                });
        }
        let Some(first) = dropped.first() else { return };
        let path = first.path().to_path_buf();
        let path = if path.is_file() {
            Ok(path)
        } else {
            // No file there (a browser gives only the name): keep the bytes in the files
            // folder, then open that.
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            first.bytes().and_then(|b| {
                crate::sandbox::open::keep_dropped(
                    &self.files_folder(),
                    name.as_deref().unwrap_or("dropped"),
                    &b,
                )
            })
        };
        match path {
            Ok(p) => {
                self.ask_open(p);
                if dropped.len() > 1 {
                    self.status.push_str(&format!(" ({} files dropped: the first)", dropped.len()));
                }
            }
            Err(e) => self.status = format!("open failed: {e}"),
        }
    }
}
