//! The Calibration tab.

use super::SandboxUi;
use crate::sandbox::calibration::{measure, proposed_table};
use dentlab_components::config::CORNER_TABLE_KEYS;
use egui::Vec2;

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
        ui.label("The same corner destroyed at all 16 positions, laid out as on the sheet (ou across, ov up): the measured corner displacement in mm above the model's, in units of s(n)·MaxBoneOffset.");
        egui::Grid::new("sheet").striped(true).show(ui, |ui| {
            ui.label("");
            for ou in 0..4 {
                ui.strong(format!("ou {ou}"));
            }
            ui.end_row();
            for ov in (0..4usize).rev() {
                ui.strong(format!("ov {ov}"));
                for ou in 0..4usize {
                    if let Some(e) = self.sheet.get(ou * 4 + ov) {
                        ui.monospace(format!(
                            "{:.0} mm\n{:.3}",
                            e.measured_m * 1000.0,
                            e.predicted
                        ))
                        .on_hover_text(format!("table key ({}, {})", e.key.0, e.key.1));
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
        });
        let fit = proposed_table(&self.draft);
        ui.collapsing("The fit's proposal", |ui| {
            for (key, e) in CORNER_TABLE_KEYS
                .iter()
                .zip(&fit.cube_grid_deformation.corner_deformation_intensities)
            {
                let t = e.intensities;
                ui.monospace(format!(
                    "({}, {})  {:.3} / {:.3} / {:.3}",
                    key.0,
                    key.1,
                    t.corner_bone_intensity,
                    t.closer_bone_intensity,
                    t.further_bone_intensity
                ));
            }
        });
        if let Some(t) = sheet {
            let w = ui.available_width();
            ui.image(egui::load::SizedTexture::new(t, Vec2::new(w, w * 0.75)));
        }
    }
}
