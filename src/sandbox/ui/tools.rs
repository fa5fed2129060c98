//! The tool panel and the legends under it (heatmap scale, causes).

use super::tuning::{HP, falloff_combo, falloff_plot, percent};
use super::viewport::heat;
use super::{HeatScale, SandboxUi};
use crate::sandbox::tools::Tool;
use dentlab_systems::impact::{ImpactResponse, impact_response};
use dentlab_systems::prelude::*;
use egui::{Color32, Pos2, Rect, Sense, Vec2};

impl SandboxUi {
    pub(super) fn tools_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Tools");
        for t in Tool::ALL {
            ui.selectable_value(&mut self.tool, t, format!("{}  {}", t.key(), t.label()))
                .on_hover_text(t.help());
        }
        ui.checkbox(&mut self.show_previews, "preview under the cursor").on_hover_text(
            "before a click, show what the tool will touch: the block, the round's path, the \
             throw's path, the explosion's rings and the blocks it would destroy",
        );
        ui.separator();
        ui.label(self.tool.help());
        let p = &mut self.params;
        let c = &self.draft;
        match self.tool {
            Tool::Grind => {
                ui.add(
                    egui::Slider::new(&mut p.grind, 1.0..=5000.0)
                        .logarithmic(true)
                        .text("integrity")
                        .suffix(HP),
                )
                .on_hover_text("the hit points ground off the block, without a dent");
            }
            Tool::Damage => {
                ui.add(
                    egui::Slider::new(&mut p.damage, 1.0..=5000.0)
                        .logarithmic(true)
                        .text("damage")
                        .suffix(HP),
                )
                .on_hover_text("the hit points of damage dealt to the block");
            }
            Tool::Repair => {
                ui.add(
                    percent(egui::Slider::new(&mut p.repair, 0.0..=1.0))
                        .text("to rest")
                        .suffix(" %"),
                )
                .on_hover_text("how much of the way back to rest its bones move, percent");
            }
            Tool::Shoot => {
                egui::ComboBox::from_label("projectile")
                    .selected_text(p.projectile.clone())
                    .show_ui(ui, |ui| {
                        for d in &c.projectiles.definitions {
                            ui.selectable_value(&mut p.projectile, d.name.clone(), &d.name);
                        }
                    });
                let def = c.projectiles.definitions.iter().find(|d| d.name == p.projectile);
                if let Some(w) = def.and_then(|d| d.warhead.as_ref()) {
                    let fuse = match w.fuse {
                        Fuse::Impact => "impact fuse".to_string(),
                        Fuse::Distance(m) => format!("impact or {m} m fuse"),
                        Fuse::EndOfRange => "impact or end-of-range fuse".to_string(),
                    };
                    ui.label(format!("warhead: {} ({fuse})", w.explosion)).on_hover_text(
                        "stops at its first hit and explodes there, in the same tick",
                    );
                }
                let mut own = p.projectile_speed.is_some();
                ui.checkbox(&mut own, "own speed");
                if own {
                    let mut v = p.projectile_speed.unwrap_or(500.0);
                    ui.add(
                        egui::Slider::new(&mut v, 10.0..=3000.0)
                            .logarithmic(true)
                            .text("speed")
                            .suffix(" m/s"),
                    );
                    p.projectile_speed = Some(v);
                } else {
                    p.projectile_speed = None;
                }
            }
            Tool::Explosion => {
                ui.add(
                    egui::Slider::new(&mut p.explosion_radius, 0.5..=40.0)
                        .text("radius")
                        .suffix(" m"),
                );
                ui.add(
                    egui::Slider::new(&mut p.explosion_damage, 0.0..=5000.0)
                        .text("damage")
                        .suffix(HP),
                )
                .on_hover_text("damage at the centre, hit points");
                // The narrow panel: the unit's full name on a line of its own.
                ui.add(
                    percent(egui::Slider::new(&mut p.explosion_intensity, 0.0..=1.0))
                        .text("intensity")
                        .suffix(" %"),
                )
                .on_hover_text("a bone's push at the centre, percent of MaxBoneOffset");
                ui.weak("intensity: % of MaxBoneOffset at the centre");
                falloff_combo(ui, "explosion falloff", &mut p.explosion_falloff);
                let r =
                    falloff_plot(ui, "tool_falloff", &mut p.explosion_falloff, p.explosion_radius);
                self.layout.plots.push(("tool_falloff".into(), r));
                ui.label("rings on the grid: iso-strength at 80, 60, 40, 20 % and the outer edge");
            }
            Tool::Impact => {
                ui.add(
                    egui::Slider::new(&mut p.impulse, 0.0..=100_000.0)
                        .logarithmic(true)
                        .text("impulse")
                        .suffix(" N·s"),
                );
                ui.label(match impact_response(&c.grid_impact_damage_settings, p.impulse) {
                    ImpactResponse::Ignored => "below the cosmetic minimum: nothing".to_string(),
                    ImpactResponse::Cosmetic(t) => {
                        format!("cosmetic dent at {:.0} % strength", t * 100.0)
                    }
                    ImpactResponse::Damage(d) => format!("damaging: {d:.0} HP of damage"),
                });
            }
            Tool::Throw => {
                ui.add(
                    egui::Slider::new(&mut p.throw_mass_kg, 1.0..=100_000.0)
                        .logarithmic(true)
                        .text("mass")
                        .suffix(" kg"),
                );
                ui.add(
                    egui::Slider::new(&mut p.throw_radius_m, 0.1..=5.0).text("radius").suffix(" m"),
                );
                ui.add(
                    egui::Slider::new(&mut p.throw_speed, 1.0..=200.0).text("speed").suffix(" m/s"),
                );
                ui.add(
                    percent(egui::Slider::new(&mut p.throw_restitution, 0.0..=1.0))
                        .text("restitution")
                        .suffix(" %"),
                )
                .on_hover_text("the share of its speed into the hull it bounces back with");
            }
            Tool::Place => {
                egui::ComboBox::from_label("type").selected_text(p.place_kind.clone()).show_ui(
                    ui,
                    |ui| {
                        let mut names: Vec<&String> = c.blocks.iter().map(|b| &b.name).collect();
                        names.dedup();
                        for n in names {
                            ui.selectable_value(&mut p.place_kind, n.clone(), n);
                        }
                    },
                );
                egui::ComboBox::from_label("size")
                    .selected_text(format!("{} m", f32::from(p.place_size)))
                    .show_ui(ui, |ui| {
                        for s in BlockSize::ALL {
                            ui.selectable_value(
                                &mut p.place_size,
                                s,
                                format!("{} m", f32::from(s)),
                            );
                        }
                    });
            }
            _ => {}
        }
        let queued = self.session.queued().len();
        if queued > 0 {
            ui.label(format!("{queued} input(s) waiting for the next tick"));
        }
    }

    /// The heatmap's full scale when it is fixed (`MaxBoneOffset` or typed), metres; `None`
    /// on auto.
    pub fn fixed_heat_scale(&self) -> Option<f32> {
        match self.heat_scale_choice {
            HeatScale::Auto => None,
            HeatScale::MaxBoneOffset => {
                Some(self.session.config().bone_deformation.max_bone_offset_m.max(0.001))
            }
            HeatScale::Typed => Some(self.heat_typed_m.max(0.001)),
        }
    }

    /// The heatmap's legend: a colour bar from 0 to `scale_m`, labelled in metres, and the
    /// menu choosing the scale (auto, `MaxBoneOffset`, typed). Returns where it went.
    pub(super) fn heat_legend_ui(&mut self, ui: &mut egui::Ui, scale_m: f32) -> Rect {
        let max_offset = self.session.config().bone_deformation.max_bone_offset_m;
        ui.vertical(|ui| {
            ui.label("Heatmap: |offset| from rest");
            heat_bar_ui(ui, scale_m);
            ui.horizontal_wrapped(|ui| {
                egui::ComboBox::new("heat_scale", "heatmap scale")
                    .selected_text(self.heat_scale_choice.label())
                    .show_ui(ui, |ui| {
                        for (c, l) in HeatScale::ALL {
                            ui.selectable_value(&mut self.heat_scale_choice, c, l);
                        }
                    })
                    .response
                    .on_hover_text(
                        "auto: red at the largest offset now (moves as the hull dents); fixed: \
                         red at MaxBoneOffset or at the length typed, so pictures compare",
                    );
            });
            match self.heat_scale_choice {
                HeatScale::Auto => {
                    ui.weak(format!(
                        "red at the largest offset now, {}",
                        crate::render::legend::format_metres(scale_m)
                    ));
                }
                HeatScale::MaxBoneOffset => {
                    ui.weak(format!(
                        "red at MaxBoneOffset, {}",
                        crate::render::legend::format_metres(max_offset)
                    ));
                }
                HeatScale::Typed => {
                    ui.horizontal(|ui| {
                        ui.label("red at");
                        let r = ui.add(
                            egui::TextEdit::singleline(&mut self.heat_typed).desired_width(60.0),
                        );
                        r.accessible_name("heatmap scale in metres")
                            .on_hover_text("the length coloured red, metres (above 0)");
                        ui.label("m");
                    });
                    match self.heat_typed.trim().parse::<f32>() {
                        Ok(v) if v.is_finite() && v > 0.0 => self.heat_typed_m = v,
                        _ => {
                            ui.colored_label(
                                Color32::from_rgb(230, 80, 60),
                                format!(
                                    "expected a length in metres above 0; using {}",
                                    crate::render::legend::format_metres(self.heat_typed_m)
                                ),
                            );
                        }
                    }
                }
            }
        })
        .response
        .rect
    }
}

/// The cause view's legend: each trigger's colour and name (and never moved). Returns where
/// it went.
pub(super) fn cause_legend_ui(ui: &mut egui::Ui) -> Rect {
    ui.vertical(|ui| {
        ui.label("Cause: the trigger that last moved each bone");
        let mut rows: Vec<(&str, [u8; 3])> = Trigger::ALL
            .iter()
            .map(|t| (t.label(), crate::render::legend::cause_colour(u32::from(t.number()))))
            .collect();
        rows.push(("never moved", crate::render::legend::cause_colour(0)));
        for (name, [r, g, b]) in rows {
            ui.horizontal(|ui| {
                let (sw, _) = ui.allocate_exact_size(Vec2::new(14.0, 14.0), Sense::hover());
                ui.painter().rect_filled(sw, 2.0, Color32::from_rgb(r, g, b));
                ui.label(name);
            });
        }
    })
    .response
    .rect
}

/// The heatmap's colour bar from 0 to `scale_m`, its ends labelled in metres.
fn heat_bar_ui(ui: &mut egui::Ui, scale_m: f32) {
    let w = ui.available_width().max(32.0);
    let (bar, _) = ui.allocate_exact_size(Vec2::new(w, 12.0), Sense::hover());
    let p = ui.painter_at(bar);
    let n = 32;
    for i in 0..n {
        let x0 = bar.min.x + bar.width() * i as f32 / n as f32;
        let x1 = bar.min.x + bar.width() * (i + 1) as f32 / n as f32;
        let cell = Rect::from_min_max(Pos2::new(x0, bar.min.y), Pos2::new(x1, bar.max.y));
        p.rect_filled(cell, 0.0, heat((i as f32 + 0.5) / n as f32));
    }
    ui.horizontal(|ui| {
        ui.monospace("0 m");
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.monospace(crate::render::legend::format_metres(scale_m));
        });
    });
}
