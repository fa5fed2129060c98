//! What the buttons and keys do to the session and its files: keys, applying the draft,
//! watching files, saving and loading, Reset and quitting (and their question), Jump and the
//! exports.

use super::tuning::issues_text;
use super::viewport::{egui_to_glam, next_view};
use super::{Confirm, SandboxUi, Tab};
use crate::sandbox::tools::Tool;
use egui::Vec2;
use std::path::PathBuf;
use std::time::SystemTime;

impl SandboxUi {
    /// Handles the keyboard.
    pub fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        use egui::Key;
        let pressed = |k| ctx.input(|i| i.key_pressed(k));
        if pressed(Key::Space) {
            self.session.toggle_play();
        }
        if pressed(Key::Period) || pressed(Key::N) {
            self.step_forward();
        }
        if pressed(Key::Comma) {
            self.step_back();
        }
        if pressed(Key::Escape) {
            self.stop_running_to();
        }
        if pressed(Key::R) {
            self.ask_reset();
        }
        if ctx.input(|i| i.modifiers.command && i.key_pressed(Key::Q)) && self.ask_quit() {
            self.requests.quit = true;
        }
        let (command, shift) = ctx.input(|i| (i.modifiers.command, i.modifiers.shift));
        if command && (pressed(Key::Y) || (shift && pressed(Key::Z))) {
            self.redo();
        } else if command && pressed(Key::Z) {
            self.undo();
        }
        if command && pressed(Key::O) {
            self.show_open_window();
        }
        if pressed(Key::F) {
            self.frame_grid();
        }
        if pressed(Key::OpenBracket) {
            self.session.speed = (self.session.speed * 0.5).max(0.125);
        }
        if pressed(Key::CloseBracket) {
            self.session.speed = (self.session.speed * 2.0).min(16.0);
        }
        if pressed(Key::V) {
            self.view = next_view(self.view);
        }
        if pressed(Key::F1) || pressed(Key::H) {
            self.tab = Tab::Help;
        }
        if pressed(Key::P) {
            self.requests.screenshot = Some(self.screenshot_path());
        }
        let digits = [
            (Key::Num1, Tool::Inspect),
            (Key::Num2, Tool::Destroy),
            (Key::Num3, Tool::Remove),
            (Key::Num4, Tool::Grind),
            (Key::Num5, Tool::Damage),
            (Key::Num6, Tool::Repair),
            (Key::Num7, Tool::Shoot),
            (Key::Num8, Tool::Explosion),
            (Key::Num9, Tool::Impact),
            (Key::Num0, Tool::Throw),
            (Key::B, Tool::Place),
        ];
        for (k, t) in digits {
            if pressed(k) {
                self.tool = t;
            }
        }
        let step = 0.05;
        if pressed(Key::ArrowLeft) {
            self.orbit.orbit(egui_to_glam(Vec2::new(-step / 0.008, 0.0)));
        }
        if pressed(Key::ArrowRight) {
            self.orbit.orbit(egui_to_glam(Vec2::new(step / 0.008, 0.0)));
        }
        if pressed(Key::ArrowUp) {
            self.orbit.orbit(egui_to_glam(Vec2::new(0.0, step / 0.008)));
        }
        if pressed(Key::ArrowDown) {
            self.orbit.orbit(egui_to_glam(Vec2::new(0.0, -step / 0.008)));
        }
        if pressed(Key::Plus) || pressed(Key::Equals) {
            self.orbit.zoom(1.0);
        }
        if pressed(Key::Minus) {
            self.orbit.zoom(-1.0);
        }
    }

    pub(super) fn apply_draft(&mut self) {
        if *self.session.config() != self.draft_of {
            // Changed under the draft, not by it: the draft follows (it would undo it).
            let live = self.session.config().clone();
            if live.blocks != self.draft_of.blocks {
                self.requests.rebuild = true;
            }
            self.draft = live.clone();
            self.draft_of = live;
            self.draft_error = None;
            return;
        }
        if self.draft == *self.session.config() {
            self.draft_error = None;
            return;
        }
        match self.draft.validate() {
            Ok(()) => {
                let blocks_changed = self.draft.blocks != self.session.config().blocks;
                match self.session.set_config(self.draft.clone()) {
                    Ok(()) => {
                        self.unexported = true;
                        self.draft_of = self.draft.clone();
                        self.draft_error = None;
                        if blocks_changed {
                            self.requests.rebuild = true;
                        }
                    }
                    // A change the running world cannot take (block types moved): shown, and
                    // the draft kept for the user to fix or reset.
                    Err(e) => self.draft_error = Some(issues_text(&e)),
                }
            }
            Err(e) => self.draft_error = Some(issues_text(&e)),
        }
    }

    pub(super) fn poll_files(&mut self) {
        if let Some(line) = self.models.poll() {
            self.status = line;
        }
        if !self.config_path.is_empty() {
            let p = PathBuf::from(&self.config_path);
            let m = mtime(&p);
            if m.is_some() && self.config_mtime.is_some() && m != self.config_mtime {
                self.load_config();
            }
            self.config_mtime = m;
        }
        if let Some(p) = self.scenario_path.clone() {
            let m = mtime(&p);
            if m.is_some() && m != self.scenario_mtime {
                self.scenario_mtime = m;
                match crate::scenario::load_scenario(&p) {
                    Ok(l) => {
                        self.draft = l.config.clone();
                        match self.session.replace_scenario(l) {
                            Ok(()) => {
                                // The file's configuration, then the session's changes again.
                                self.draft = self.session.config().clone();
                                self.generation += 1;
                                self.requests.rebuild = true;
                                self.status = format!(
                                    "reloaded {} (re-ran to tick {})",
                                    p.display(),
                                    self.session.tick()
                                );
                            }
                            Err(e) => self.status = format!("reload failed: {e}"),
                        }
                    }
                    Err(e) => self.status = format!("reload failed: {e}"),
                }
            }
        }
    }

    /// Saves the live configuration to [`Self::config_path`] (RON).
    pub fn save_config(&mut self) {
        let p = PathBuf::from(&self.config_path);
        match crate::output::write_atomic(&p, self.session.config().to_ron_string().as_bytes()) {
            Ok(()) => {
                self.config_mtime = mtime(&p);
                self.status = format!("configuration saved to {}", p.display());
            }
            Err(e) => self.status = format!("save failed: {e}"),
        }
    }

    /// Loads [`Self::config_path`] into the draft (applied from the next tick).
    pub fn load_config(&mut self) {
        let p = PathBuf::from(&self.config_path);
        // Bounded like every other input: a device or a huge file is refused, not read.
        match crate::scenario::load_config(&p) {
            Ok(c) => {
                self.draft = c;
                self.config_mtime = mtime(&p);
                self.status = format!("configuration loaded from {}", p.display());
            }
            Err(e) => self.status = format!("load failed: {e}"),
        }
    }

    /// Saves the whole simulation state now to [`Self::state_path`] (a snapshot, written
    /// atomically).
    pub fn save_state(&mut self) {
        let p = PathBuf::from(&self.state_path);
        let snap = crate::snapshot::Snapshot::capture(&mut self.session.built.sim);
        match crate::snapshot::save_state(&p, &snap) {
            Ok(n) => {
                // The dented world is kept: nothing to ask about before Reset or quitting.
                self.unexported = false;
                self.status =
                    format!("state at tick {} saved to {} ({n} bytes)", snap.tick, p.display())
            }
            Err(e) => self.status = format!("save state failed: {e}"),
        }
    }

    /// Loads the snapshot [`Self::state_path`] as the session (Reset goes back to it; not
    /// journalled). A file that is not a valid snapshot changes nothing.
    pub fn load_state(&mut self) {
        let p = PathBuf::from(&self.state_path);
        match self.session.load_state(&p) {
            Ok(()) => {
                self.generation += 1;
                self.requests.rebuild = true;
                self.compare = None;
                self.draft_follows_live();
                self.status = format!(
                    "state at tick {} loaded from {} (not journalled)",
                    self.session.tick(),
                    p.display()
                );
            }
            Err(e) => self.status = format!("load state failed: {e}"),
        }
    }

    /// Reset as the designer asks for it (button or R): at once when nothing is unexported,
    /// else after a question.
    pub fn ask_reset(&mut self) {
        if self.unexported {
            self.confirm = Some(Confirm::Reset);
        } else {
            self.reset();
        }
    }

    /// Quit as the designer asks for it (Ctrl+Q or the window's close button): at once when
    /// nothing is unexported, else after a question. Returns whether to close now.
    pub fn ask_quit(&mut self) -> bool {
        if self.unexported {
            self.confirm = Some(Confirm::Quit);
            false
        } else {
            true
        }
    }

    /// The question of [`Self::confirm`], answered by its buttons.
    pub(super) fn confirm_ui(&mut self, ctx: &egui::Context) {
        let Some(what) = self.confirm.clone() else { return };
        let open_text;
        let (title, text, yes) = match &what {
            Confirm::Reset => (
                "Reset?",
                "Reset drops what was done since the start (the journal keeps it; Export \
                 writes it as a scenario).",
                "Reset",
            ),
            Confirm::Quit => (
                "Quit?",
                "This session has changes not exported (the journal keeps them; Export writes \
                 them as a scenario).",
                "Quit",
            ),
            Confirm::Open(path) => {
                open_text = format!(
                    "Opening {} ends this session, which has changes not exported (the journal \
                     keeps them; Export writes them as a scenario).",
                    path.display()
                );
                ("Open?", open_text.as_str(), "Open")
            }
        };
        egui::Window::new(title).collapsible(false).resizable(false).show(ctx, |ui| {
            ui.label(text);
            ui.horizontal(|ui| {
                if ui.button("Export first").clicked() {
                    self.export();
                    self.confirm = None;
                }
                if ui.button(yes).clicked() {
                    self.confirm = None;
                    match what {
                        Confirm::Reset => {
                            self.reset();
                            self.unexported = false;
                        }
                        Confirm::Quit => self.requests.quit = true,
                        Confirm::Open(path) => self.open_path(&path),
                    }
                }
                if ui.button("Cancel").clicked() {
                    self.confirm = None;
                }
            });
        });
    }

    /// Takes the designer's last action back (Ctrl+Z, Undo): `Session::undo`, which re-runs
    /// to the tick reached. The status line says what was undone and what it cost.
    pub fn undo(&mut self) {
        let r = self.session.undo();
        self.after_undo(r);
    }

    /// Puts the last action undone back (Ctrl+Shift+Z or Ctrl+Y, Redo): `Session::redo`.
    pub fn redo(&mut self) {
        let r = self.session.redo();
        self.after_undo(r);
    }

    /// The panels' draft becomes the live configuration (the session's changed under them: a
    /// file opened, a state loaded, an undo), with nothing pending.
    pub(super) fn draft_follows_live(&mut self) {
        self.draft = self.session.config().clone();
        self.draft_of = self.draft.clone();
        self.draft_error = None;
    }

    fn after_undo(&mut self, r: Result<crate::sandbox::undo::UndoReport, String>) {
        match r {
            Ok(r) => {
                self.generation += 1;
                self.requests.rebuild = true;
                self.unexported = true;
                // The configuration may have changed back: the panels show the live one.
                self.draft_follows_live();
                self.status = r.text();
            }
            Err(e) if e.starts_with("nothing to") => self.status = e,
            Err(e) => self.status = format!("cannot undo or redo: {e}"),
        }
    }

    /// Back to the scenario's start.
    pub fn reset(&mut self) {
        match self.session.reset() {
            Ok(()) => {
                self.generation += 1;
                self.requests.rebuild = true;
                // B starts over with A (its hashes and bone diff at tick 0, then following).
                self.rerun_compare();
                self.status = format!(
                    "reset to tick 0; journal {}",
                    self.session
                        .current_journal()
                        .map(|p| p.display().to_string())
                        .unwrap_or("off".into())
                );
            }
            Err(e) => self.status = format!("reset failed: {e}"),
        }
    }

    /// Jumps the session to [`Self::jump_field`]'s tick of this run (`Session::jump_to`).
    pub fn jump(&mut self) {
        match self.session.jump_to(self.jump_field) {
            Ok(r) => {
                self.generation += 1;
                self.requests.rebuild = true;
                self.status = format!(
                    "at tick {} (from tick {}, {} ticks simulated); the ticks after it are gone",
                    r.tick, r.from, r.simulated
                );
            }
            Err(e) => self.status = format!("jump failed: {e}"),
        }
    }

    /// Writes the session as a scenario file beside the journal (or in the current folder).
    pub fn export(&mut self) -> Option<PathBuf> {
        let dir = self
            .session
            .current_journal()
            .and_then(|p| p.parent().map(|d| d.to_path_buf()))
            .unwrap_or_else(|| self.files_folder());
        let stem = format!("session-tick{}", self.session.tick());
        let path = crate::sandbox::files::unique_path(&dir, &stem, "ron");
        match crate::output::write_atomic(&path, self.session.export_scenario().as_bytes()) {
            Ok(()) => {
                self.unexported = false;
                self.status = format!("exported the session as {}", path.display());
                Some(path)
            }
            Err(e) => {
                self.status = format!("export failed: {e}");
                None
            }
        }
    }

    /// Frames every grid (each half of side-by-side compare: see [`Self::frame_pictures`]).
    pub fn frame_grid(&mut self) {
        self.frame_pictures();
    }

    /// What the status line says about the journal when it is not being written (it could not
    /// be created, or a write failed): shown until the session ends, beside the other news.
    pub fn journal_status(&self) -> Option<String> {
        self.session.journal_error().map(|e| format!("journal not written: {e}"))
    }

    /// The folder files go to ([`Self::files_dir`]), created if missing.
    pub(super) fn files_folder(&self) -> PathBuf {
        let dir = PathBuf::from(&self.files_dir);
        // A folder that cannot be made is reported by the write that follows.
        let _ = std::fs::create_dir_all(&dir);
        dir
    }

    /// Where the next screenshot goes: `dentlab-tickNNNNNN.png` in [`Self::files_dir`], numbered
    /// on (`-2`, `-3`, …) when taken, so that no screenshot replaces another.
    pub fn screenshot_path(&self) -> PathBuf {
        let stem = format!("dentlab-tick{:06}", self.session.tick());
        crate::sandbox::files::unique_path(&self.files_folder(), &stem, "png")
    }

    /// Writes the draft's deformation table in the game's own form
    /// ([`crate::sandbox::files::game_table_text`]) to `deformation-table.cs` in
    /// [`Self::files_dir`] (numbered on when taken) and, given a context, copies it to the
    /// clipboard.
    pub fn export_game_table(&mut self, clipboard: Option<&egui::Context>) -> Option<PathBuf> {
        let text = crate::sandbox::files::game_table_text(&self.draft.cube_grid_deformation);
        if let Some(ctx) = clipboard {
            ctx.copy_text(text.clone());
        }
        let path =
            crate::sandbox::files::unique_path(&self.files_folder(), "deformation-table", "cs");
        match crate::output::write_atomic(&path, text.as_bytes()) {
            Ok(()) => {
                let copied = if clipboard.is_some() { "copied, and " } else { "" };
                self.status = format!("deformation table {copied}written as {}", path.display());
                Some(path)
            }
            Err(e) => {
                self.status = format!("table export failed: {e}");
                None
            }
        }
    }
}

pub(super) fn mtime(p: &std::path::Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}
