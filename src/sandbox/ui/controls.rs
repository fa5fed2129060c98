//! The top bar: play, step, reset, speed, the tick and hash, seed and the files (the tick
//! field and Jump are on the timeline bar).

use super::SandboxUi;
use crate::render::View;
use egui::Color32;

impl SandboxUi {
    pub(super) fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            self.file_menu_ui(ui);
            self.undo_redo_ui(ui);
            ui.separator();
            let s = &mut self.session;
            let play = if s.playing { "Pause" } else { "Play" };
            if ui
                .button(play)
                .on_hover_text("Space; at the scenario's end, Play plays on past it")
                .clicked()
            {
                s.toggle_play();
            }
            if ui.button("Step").on_hover_text("one tick (. or N)").clicked() {
                s.playing = false;
                s.step();
            }
            let reset = ui.button("Reset").on_hover_text(
                "back to the scenario's start (R; asks first when there is work not exported)",
            );
            if reset.clicked() {
                self.ask_reset();
            }
            let s = &mut self.session;
            ui.add(
                egui::Slider::new(&mut s.speed, 0.125..=16.0)
                    .logarithmic(true)
                    .text("speed")
                    .suffix("×"),
            )
            .on_hover_text("ticks per second as a multiple of the scenario's tick rate ([ and ])");
            match self.session.pace() {
                Some(p) if p.behind() => {
                    ui.colored_label(Color32::from_rgb(240, 90, 80), p.text()).on_hover_text(
                        "the sandbox cannot run ticks as fast as the speed asks: it runs fewer \
                         (the simulation is the same, only slower)",
                    );
                }
                _ => {
                    ui.weak(format!("{:.0} ticks/s", self.session.target_rate()))
                        .on_hover_text("the tick rate the speed asks for");
                }
            }
            ui.separator();
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut self.seed_field));
            if self.seed_field != self.session.seed && ui.button("Apply seed").clicked() {
                let _ = self.session.set_seed(self.seed_field);
                self.generation += 1;
                self.requests.rebuild = true;
            }
            ui.separator();
            ui.monospace(format!("tick {:>6}", self.session.tick()));
            if !self.session.play_on {
                ui.monospace(format!("/ {}", self.session.end_tick())).on_hover_text(
                    "the scenario's ticks: playing stops there; Play again plays on",
                );
            }
            ui.monospace(format!("hash {:#018x}", self.session.hash)).on_hover_text(
                "the state hash after the last tick: equal to `dentlab run --hash 1` of the journal",
            );
            ui.separator();
            egui::ComboBox::from_id_salt("view")
                .selected_text(format!("{:?}", self.view))
                .show_ui(ui, |ui| {
                    for v in [View::Shaded, View::Heatmap, View::Gizmos, View::Wireframe, View::Cause] {
                        ui.selectable_value(&mut self.view, v, format!("{v:?}"));
                    }
                })
                .response
                .on_hover_text("how faces are coloured (V)");
            if ui.button("Frame").on_hover_text("frame the grid (F)").clicked() {
                self.frame_grid();
            }
            if ui.button("Screenshot").on_hover_text("write the viewport as a PNG (P)").clicked() {
                self.requests.screenshot = Some(self.screenshot_path());
            }
            if ui.button("Export").on_hover_text("write the session as a scenario file").clicked() {
                self.export();
            }
            ui.label("files in");
            ui.add(egui::TextEdit::singleline(&mut self.files_dir).desired_width(120.0))
                .on_hover_text("the folder screenshots and table exports go to");
            if ui.button("Save state").on_hover_text("write the whole state now as a snapshot").clicked() {
                self.save_state();
            }
            if ui.button("Load state").on_hover_text("continue from the snapshot file").clicked() {
                self.load_state();
            }
            ui.add(egui::TextEdit::singleline(&mut self.state_path).desired_width(140.0))
                .on_hover_text("the snapshot file of Save state and Load state");
        });
    }

    /// Undo and Redo, greyed when there is nothing to undo or redo; the hover names the action.
    fn undo_redo_ui(&mut self, ui: &mut egui::Ui) {
        let undo = self.session.next_undo();
        let b = ui.add_enabled(undo.is_some(), egui::Button::new("Undo"));
        let b = match &undo {
            Some(what) => b.on_hover_text(format!("undo: {what} (Ctrl+Z)")),
            None => b.on_disabled_hover_text("nothing to undo (Ctrl+Z)"),
        };
        if b.clicked() {
            self.undo();
        }
        let redo = self.session.next_redo();
        let b = ui.add_enabled(redo.is_some(), egui::Button::new("Redo"));
        let b = match &redo {
            Some(what) => b.on_hover_text(format!("redo: {what} (Ctrl+Shift+Z or Ctrl+Y)")),
            None => b.on_disabled_hover_text("nothing to redo (Ctrl+Shift+Z or Ctrl+Y)"),
        };
        if b.clicked() {
            self.redo();
        }
    }
}
