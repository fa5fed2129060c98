//! The Calibration tab: the sheet's numbers in a grid labelled by corner position and table
//! key, the rendered sheet (labelled in the picture), and the sheet in its own window.

use super::SandboxUi;
use crate::calibrate::fit::position_looks;
use crate::sandbox::calibration::{SHEET_SIZE, SheetEntry, measure, proposed_table};
use dentlab_components::config::{CORNER_TABLE_KEYS, CubeGridDeformationConfiguration};
use egui::Vec2;

/// The title of the window Open large opens.
pub const SHEET_WINDOW: &str = "Calibration sheet";

impl SandboxUi {
    pub(super) fn calibration_ui(&mut self, ui: &mut egui::Ui, sheet: Option<egui::TextureId>) {
        if sheet.is_none() && !self.sheet_asked {
            // The first visit draws the sheet.
            self.sheet_asked = true;
            self.requests.calibration_sheet = true;
        }
        if self.sheet_of.as_ref() != Some(&self.draft) {
            self.sheet = measure(&self.draft).unwrap_or_default();
            self.sheet_of = Some(self.draft.clone());
        }
        ui.label(
            "The same corner destroyed at all 16 positions, laid out as on the sheet: ou (the \
             corner's offset across, in quarter cells from a bone) left to right, ov (up) \
             bottom to top. Each cell: the table key the position uses, the corner \
             displacement measured in the run and the table model's, in mm (2.5 m blocks).",
        );
        let max_offset = self.draft.bone_deformation.max_bone_offset_m;
        let defaults = position_looks(&CubeGridDeformationConfiguration::default().lookup());
        egui::Grid::new("sheet").striped(true).min_col_width(60.0).show(ui, |ui| {
            ui.strong("ov \\ ou").on_hover_text(
                "rows: ov, the corner's offset up; columns: ou, across; both in quarter cells \
                 (0.25 m) from the nearest bone below and to the left",
            );
            for ou in 0..4 {
                ui.strong(format!("ou {ou}"))
                    .on_hover_text(format!("the corner {ou} quarter cell(s) across from a bone"));
            }
            ui.end_row();
            for ov in (0..4usize).rev() {
                ui.strong(format!("ov {ov}"))
                    .on_hover_text(format!("the corner {ov} quarter cell(s) up from a bone"));
                for ou in 0..4usize {
                    if let Some(e) = self.sheet.get(ou * 4 + ov) {
                        let default = defaults.get(ou * 4 + ov).map(|d| d.corner_displacement);
                        ui.monospace(cell_value(e, max_offset))
                            .on_hover_text(cell_tip(e, max_offset, default));
                    }
                }
                ui.end_row();
            }
        });
        ui.horizontal(|ui| {
            if ui
                .button("Auto-fit")
                .on_hover_text("propose the 10 table entries fitted to the reference dent")
                .clicked()
            {
                self.draft = proposed_table(&self.draft);
                self.status = "table set to the fit (Ctrl+Z is not kept: Defaults restores)".into();
            }
            if ui.button("Render sheet").clicked() {
                self.requests.calibration_sheet = true;
            }
            if ui
                .button("Open large")
                .on_hover_text("the sheet's picture in its own window, at full size (resizable)")
                .clicked()
            {
                self.sheet_large = true;
            }
        });
        let fit = proposed_table(&self.draft);
        ui.collapsing("The fit's proposal", |ui| {
            egui::Grid::new("fit").striped(true).show(ui, |ui| {
                ui.strong("key");
                ui.strong("corner");
                ui.strong("closer");
                ui.strong("further");
                ui.end_row();
                for (key, e) in CORNER_TABLE_KEYS
                    .iter()
                    .zip(&fit.cube_grid_deformation.corner_deformation_intensities)
                {
                    let t = e.intensities;
                    ui.monospace(format!("({}, {})", key.0, key.1));
                    for (name, v) in [
                        ("corner", t.corner_bone_intensity),
                        ("closer", t.closer_bone_intensity),
                        ("further", t.further_bone_intensity),
                    ] {
                        ui.monospace(format!("{v:.3}")).on_hover_text(format!(
                            "key ({}, {}): the fit's {name} bone intensity, × MaxBoneOffset \
                             ({:.0} mm at {max_offset} m)",
                            key.0,
                            key.1,
                            v * max_offset * 1000.0
                        ));
                    }
                    ui.end_row();
                }
            });
        });
        if let Some(t) = sheet {
            let w = ui.available_width();
            let aspect = SHEET_SIZE.1 as f32 / SHEET_SIZE.0 as f32;
            ui.image(egui::load::SizedTexture::new(t, Vec2::new(w, w * aspect)))
                .on_hover_text("each position: its measured corner displacement (mm) on the block, its position and table key below it");
        }
    }

    /// The sheet in its own window (Open large), at full size and resizable; shown whatever
    /// the tab until closed.
    pub(super) fn sheet_window_ui(&mut self, ctx: &egui::Context, sheet: Option<egui::TextureId>) {
        if !self.sheet_large {
            return;
        }
        let mut open = true;
        let full = Vec2::new(SHEET_SIZE.0 as f32, SHEET_SIZE.1 as f32);
        egui::Window::new(SHEET_WINDOW).open(&mut open).resizable(true).default_size(full).show(
            ctx,
            |ui| match sheet {
                Some(t) => {
                    // Full size, or the window's width if it was made smaller (aspect kept).
                    let w = ui.available_width().max(64.0);
                    let size = Vec2::new(w, w * full.y / full.x);
                    egui::ScrollArea::both().show(ui, |ui| {
                        ui.image(egui::load::SizedTexture::new(t, size));
                    });
                }
                None => {
                    ui.label("no picture yet: the sheet is rendered on the GPU (Render sheet)");
                }
            },
        );
        self.sheet_large = open;
    }
}

/// A sheet cell as the grid shows it: the key, then the measured and the model's corner
/// displacement in mm.
pub fn cell_value(e: &SheetEntry, max_offset_m: f32) -> String {
    format!(
        "key ({}, {})\n{:.0} mm\nmodel {:.0} mm",
        e.key.0,
        e.key.1,
        e.measured_m * 1000.0,
        e.predicted * f64::from(max_offset_m) * 1000.0
    )
}

/// A sheet cell's hover text: position and key, what each number is with its unit, and the
/// model's value under the default table.
pub fn cell_tip(e: &SheetEntry, max_offset_m: f32, default: Option<f64>) -> String {
    let mm = |model: f64| model * f64::from(max_offset_m) * 1000.0;
    format!(
        "ou {} / ov {} — key ({}, {})\nmeasured: the corner point's displacement in the run, \
         {:.1} mm\nmodel: the table's corner displacement, {:.3} × MaxBoneOffset = {:.1} mm \
         (2.5 m blocks, MaxBoneOffset {max_offset_m} m)\ndefault table: {}",
        e.position.0,
        e.position.1,
        e.key.0,
        e.key.1,
        e.measured_m * 1000.0,
        e.predicted,
        mm(e.predicted),
        default.map_or("none".into(), |d| format!("{d:.3} × MaxBoneOffset = {:.1} mm", mm(d)))
    )
}
