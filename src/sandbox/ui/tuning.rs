//! The Tuning tab and its widgets: falloff menus and plots, the impact curve, the corner
//! diagram.

use super::SandboxUi;
use dentlab_components::config::{
    CORNER_TABLE_KEYS, CubeGridDeformationConfiguration, SimulationConfiguration,
};
use dentlab_systems::impact::{ImpactResponse, impact_response};
use dentlab_systems::prelude::*;
use egui::{Color32, Rect, Sense, Vec2};

impl SandboxUi {
    pub(super) fn tuning_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label("file");
            ui.text_edit_singleline(&mut self.config_path)
                .on_hover_text("RON configuration; reloaded within a second when edited on disk");
        });
        ui.horizontal(|ui| {
            if ui.button("Save").clicked() {
                self.save_config();
            }
            if ui.button("Load").clicked() {
                self.load_config();
            }
            if ui.button("Defaults").clicked() {
                self.draft = SimulationConfiguration::standard();
            }
            let copy = ui.button("Copy table for the game").on_hover_text(
                "the deformation table as the game's source writes it, to the clipboard and a .cs file",
            );
            if copy.clicked() {
                self.export_game_table(Some(ui.ctx()));
            }
        });
        if let Some(e) = &self.draft_error {
            ui.colored_label(Color32::from_rgb(240, 90, 80), format!("not applied:\n{e}"));
        } else {
            ui.weak("changes apply from the next tick");
        }
        let d = &mut self.draft;
        egui::CollapsingHeader::new("Bones").default_open(true).show(ui, |ui| {
            ui.add(
                egui::Slider::new(&mut d.bone_deformation.max_bone_offset_m, 0.0..=1.0)
                    .text("MaxBoneOffset")
                    .suffix(" m"),
            )
            .on_hover_text("the largest offset a bone may take from rest");
            ui.add(
                egui::Slider::new(&mut d.bone_deformation.min_bone_gap_m, 0.0..=1.0)
                    .text("min bone gap")
                    .suffix(" m"),
            )
            .on_hover_text("neighbouring bones never come closer than this (no-inversion guard)");
            ui.add(
                egui::Slider::new(&mut d.random_deformation.min_intensity, 0.0..=1.0)
                    .text("random min"),
            )
            .on_hover_text("random pass: least push, as a fraction of MaxBoneOffset");
            ui.add(
                egui::Slider::new(&mut d.random_deformation.max_intensity, 0.0..=1.0)
                    .text("random max"),
            )
            .on_hover_text("random pass: largest push, as a fraction of MaxBoneOffset");
        });
        egui::CollapsingHeader::new("Deformation table (10 entries)").default_open(true).show(
            ui,
            |ui| {
                corner_diagram(ui);
                egui::Grid::new("table").striped(true).show(ui, |ui| {
                    ui.label("key");
                    ui.label("corner").on_hover_text("the bone at the corner");
                    ui.label("closer").on_hover_text("the bones beside it along the nearer face");
                    ui.label("further").on_hover_text("the bones beyond");
                    ui.end_row();
                    let standard = CubeGridDeformationConfiguration::default();
                    for e in &mut d.cube_grid_deformation.corner_deformation_intensities {
                        ui.monospace(format!("({}, {})", e.offset.0, e.offset.1));
                        let was = standard.entry(e.offset);
                        let cells = [
                            (
                                "corner",
                                &mut e.intensities.corner_bone_intensity,
                                was.map(|w| w.corner_bone_intensity),
                            ),
                            (
                                "closer",
                                &mut e.intensities.closer_bone_intensity,
                                was.map(|w| w.closer_bone_intensity),
                            ),
                            (
                                "further",
                                &mut e.intensities.further_bone_intensity,
                                was.map(|w| w.further_bone_intensity),
                            ),
                        ];
                        for (name, v, default) in cells {
                            let changed = default.is_some_and(|w| w.to_bits() != v.to_bits());
                            let tip = format!(
                                "key ({}, {}): {name} bone intensity, a fraction of MaxBoneOffset \
                                 for a 2.5 m block; default {}{}",
                                e.offset.0,
                                e.offset.1,
                                default.map_or("none".into(), |w| format!("{w}")),
                                if changed { " (changed)" } else { "" }
                            );
                            let mut value = egui::DragValue::new(v)
                                .speed(0.005)
                                .range(0.0..=2.0)
                                .fixed_decimals(3);
                            if changed {
                                // Values changed from the defaults are marked with a dot.
                                value = value.prefix("• ");
                            }
                            ui.add(value).on_hover_text(tip);
                        }
                        ui.end_row();
                    }
                });
            },
        );
        egui::CollapsingHeader::new("Explosions").show(ui, |ui| {
            for (i, t) in d.explosion.types.iter_mut().enumerate() {
                ui.strong(&t.name);
                ui.add(egui::Slider::new(&mut t.radius_m, 0.1..=50.0).text("radius").suffix(" m"));
                ui.add(egui::Slider::new(&mut t.damage, 0.0..=5000.0).text("damage"));
                ui.add(
                    egui::Slider::new(&mut t.deformation_intensity, 0.0..=1.0).text("intensity"),
                )
                .on_hover_text("deformation at the centre, as a fraction of MaxBoneOffset");
                falloff_combo(ui, &format!("falloff##{i}"), &mut t.falloff);
                let id = format!("xfall{i}");
                let r = falloff_plot(ui, &id, &mut t.falloff, t.radius_m);
                self.layout.plots.push((id, r));
            }
        });
        egui::CollapsingHeader::new("Light impacts").show(ui, |ui| {
            let s = &mut d.grid_impact_damage_settings;
            ui.add(
                egui::DragValue::new(&mut s.min_cosmetic_deformation_impulse)
                    .prefix("cosmetic from ")
                    .suffix(" N·s"),
            );
            ui.add(
                egui::DragValue::new(&mut s.max_cosmetic_deformation_impulse)
                    .prefix("full dent at ")
                    .suffix(" N·s"),
            );
            ui.add(
                egui::DragValue::new(&mut s.damage_impulse_threshold)
                    .prefix("damage from ")
                    .suffix(" N·s"),
            );
            ui.add(
                egui::DragValue::new(&mut s.damage_per_impulse)
                    .speed(0.001)
                    .prefix("damage per N·s "),
            );
            ui.add(
                egui::Slider::new(&mut s.cosmetic_radius_m, 0.05..=5.0)
                    .text("dent radius")
                    .suffix(" m"),
            );
            ui.add(egui::Slider::new(&mut s.cosmetic_max, 0.0..=1.0).text("dent max"))
                .on_hover_text("the full cosmetic dent, as a fraction of MaxBoneOffset");
            let r = impact_plot(ui, s, d.bone_deformation.max_bone_offset_m);
            self.layout.plots.push(("impact".into(), r));
        });
        egui::CollapsingHeader::new("Projectiles").show(ui, |ui| {
            let blasts: Vec<String> = d.explosion.types.iter().map(|t| t.name.clone()).collect();
            for p in &mut d.projectiles.definitions {
                ui.strong(&p.name);
                ui.add(egui::DragValue::new(&mut p.damage).prefix("damage "));
                ui.add(egui::DragValue::new(&mut p.speed_mps).prefix("speed ").suffix(" m/s"));
                ui.add(
                    egui::DragValue::new(&mut p.deformation_coefficient).speed(0.0001).prefix("k "),
                );
                ui.add(
                    egui::DragValue::new(&mut p.soft_radius_m)
                        .speed(0.01)
                        .prefix("dent radius ")
                        .suffix(" m"),
                );
                ui.add(egui::DragValue::new(&mut p.max_range_m).prefix("range ").suffix(" m"));
                if let Some(w) = &mut p.warhead {
                    egui::ComboBox::from_id_salt(("warhead", p.name.as_str()))
                        .selected_text(format!("warhead {}", w.explosion))
                        .show_ui(ui, |ui| {
                            for b in &blasts {
                                ui.selectable_value(&mut w.explosion, b.clone(), b);
                            }
                        });
                    ui.horizontal(|ui| {
                        let distance = match w.fuse {
                            Fuse::Distance(m) => m,
                            _ => 100.0,
                        };
                        ui.selectable_value(&mut w.fuse, Fuse::Impact, "impact fuse");
                        ui.selectable_value(&mut w.fuse, Fuse::Distance(distance), "distance");
                        ui.selectable_value(&mut w.fuse, Fuse::EndOfRange, "end of range");
                        if let Fuse::Distance(m) = &mut w.fuse {
                            ui.add(egui::DragValue::new(m).suffix(" m"));
                        }
                    });
                }
            }
        });
        egui::CollapsingHeader::new("Blocks").show(ui, |ui| {
            egui::Grid::new("blocks").striped(true).show(ui, |ui| {
                ui.label("type");
                ui.label("size");
                ui.label("integrity");
                ui.label("ratio").on_hover_text("deformation ratio: how far its bones move");
                ui.label("resistance").on_hover_text("deformation resistance");
                ui.label("multiplier").on_hover_text(
                    "deformation multiplier μ (0..1): every push a bone gets is scaled by the \
                     smallest μ of the blocks it belongs to; 0 keeps the block and the faces \
                     it shares rigid",
                );
                ui.label("deforms")
                    .on_hover_text("uses deformation: off makes the block rigid (μ = 0)");
                ui.end_row();
                for b in &mut d.blocks {
                    ui.label(&b.name);
                    ui.label(format!("{} m", f32::from(b.size)));
                    ui.add(egui::DragValue::new(&mut b.integrity));
                    ui.add(egui::DragValue::new(&mut b.deformation_ratio).speed(0.01));
                    ui.add(egui::DragValue::new(&mut b.deformation_resistance).speed(0.01));
                    ui.add(
                        egui::DragValue::new(&mut b.deformation_multiplier)
                            .speed(0.01)
                            .range(0.0..=1.0),
                    );
                    ui.checkbox(&mut b.uses_deformation, "");
                    ui.end_row();
                }
            });
        });
    }
}

pub(super) fn falloff_combo(ui: &mut egui::Ui, label: &str, f: &mut Falloff) {
    let name = match f {
        Falloff::Linear => "Linear",
        Falloff::Smoothstep => "Smoothstep",
        Falloff::Quadratic => "Quadratic",
        Falloff::InverseSquare { .. } => "InverseSquare",
        Falloff::Curve(_) => "Curve",
    };
    // Salted by the whole label (`falloff##1`), shown without its `##` suffix: each
    // explosion type's menu has its own id, so each opens.
    egui::ComboBox::new(label, label.split("##").next().unwrap_or(label))
        .selected_text(name)
        .show_ui(ui, |ui| {
            if ui.selectable_label(matches!(f, Falloff::Linear), "Linear").clicked() {
                *f = Falloff::Linear;
            }
            if ui.selectable_label(matches!(f, Falloff::Smoothstep), "Smoothstep").clicked() {
                *f = Falloff::Smoothstep;
            }
            if ui.selectable_label(matches!(f, Falloff::Quadratic), "Quadratic").clicked() {
                *f = Falloff::Quadratic;
            }
            if ui
                .selectable_label(matches!(f, Falloff::InverseSquare { .. }), "InverseSquare")
                .clicked()
            {
                *f = Falloff::InverseSquare { min_radius_m: 1.0 };
            }
            if ui.selectable_label(matches!(f, Falloff::Curve(_)), "Curve (editable)").clicked() {
                *f = Falloff::Curve(vec![
                    (0.0, 1.0),
                    (0.25, 0.75),
                    (0.5, 0.5),
                    (0.75, 0.25),
                    (1.0, 0.0),
                ]);
            }
        });
    if let Falloff::InverseSquare { min_radius_m } = f {
        ui.add(egui::Slider::new(min_radius_m, 0.0..=20.0).text("core radius").suffix(" m"));
    }
}

/// A drag on a `Curve` falloff's plot at `(x, y)`: the inner point nearest along x follows
/// the pointer vertically, kept between its neighbours (the curve stays non-increasing; the
/// end points stay at 1 and 0).
pub fn drag_curve_point(points: &mut [(f32, f32)], x: f32, y: f32) {
    let n = points.len();
    let nearest =
        (0..n).min_by(|a, b| (points[*a].0 - x).abs().total_cmp(&(points[*b].0 - x).abs()));
    if let Some(i) = nearest
        && i > 0
        && i + 1 < n
    {
        let (hi, lo) = (points[i - 1].1, points[i + 1].1);
        points[i].1 = y.clamp(lo, hi);
    }
}

/// The width a plot takes: what is left of the panel's line, less a margin for the scroll bar.
fn plot_width(ui: &egui::Ui) -> f32 {
    (ui.available_width() - 12.0).max(64.0)
}

/// The falloff as a plot, as wide as the panel; a `Curve` falloff's points can be dragged up
/// and down. Returns where it went.
pub(super) fn falloff_plot(ui: &mut egui::Ui, id: &str, f: &mut Falloff, radius_m: f32) -> Rect {
    use egui_plot::{Line, Plot, PlotPoints, Points};
    let pts: Vec<[f64; 2]> = (0..=64)
        .map(|i| {
            let x = i as f32 / 64.0;
            [x as f64, f.eval(x.min(0.9999), radius_m) as f64]
        })
        .collect();
    let curve: Option<Vec<[f64; 2]>> = match f {
        Falloff::Curve(p) => Some(p.iter().map(|(x, y)| [*x as f64, *y as f64]).collect()),
        _ => None,
    };
    let editable = curve.is_some();
    let resp = Plot::new(id)
        .width(plot_width(ui))
        .height(120.0)
        .allow_drag(!editable)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_x(0.0)
        .include_x(1.0)
        .include_y(0.0)
        .include_y(1.0)
        .show(ui, |pu| {
            pu.line(Line::new("strength", PlotPoints::from(pts)));
            if let Some(c) = curve {
                pu.points(
                    Points::new("points", PlotPoints::from(c)).radius(4.0).color(Color32::YELLOW),
                );
            }
            (pu.pointer_coordinate(), pu.response().dragged())
        });
    let (pointer, dragged) = resp.inner;
    if let (Falloff::Curve(points), Some(at), true) = (f, pointer, dragged) {
        drag_curve_point(points, at.x as f32, at.y as f32);
    }
    ui.weak(if editable {
        "drag a point up or down (x: d / R, y: strength)"
    } else {
        "x: d / R, y: strength; choose Curve to draw your own"
    });
    resp.response.rect
}

/// Light impacts: impulse → dent depth (m) and the damage threshold, as wide as the panel.
/// Returns where it went.
fn impact_plot(
    ui: &mut egui::Ui,
    s: &dentlab_components::config::GridImpactDamageSettingsConfiguration,
    max_offset: f32,
) -> Rect {
    use egui_plot::{Line, Plot, PlotPoints};
    let top = (s.damage_impulse_threshold * 1.2).max(1.0);
    let pts: Vec<[f64; 2]> = (0..=100)
        .map(|i| {
            let j = top * i as f32 / 100.0;
            let y = match impact_response(s, j) {
                ImpactResponse::Cosmetic(t) => t * s.cosmetic_max * max_offset,
                _ => 0.0,
            };
            [j as f64, y as f64]
        })
        .collect();
    let resp = Plot::new("impact")
        .width(plot_width(ui))
        .height(120.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show(ui, |pu| {
            pu.line(Line::new("dent (m, 1.0 ratio)", PlotPoints::from(pts)));
            pu.line(
                Line::new(
                    "damage threshold",
                    PlotPoints::from(vec![
                        [s.damage_impulse_threshold as f64, 0.0],
                        [s.damage_impulse_threshold as f64, (s.cosmetic_max * max_offset) as f64],
                    ]),
                )
                .color(Color32::RED),
            );
        });
    ui.weak("x: impulse (N·s), y: dent depth for a deformation ratio of 1");
    resp.response.rect
}

/// The 16 corner positions and the table key each uses.
fn corner_diagram(ui: &mut egui::Ui) {
    let (rect, _) = ui.allocate_exact_size(Vec2::new(200.0, 200.0), Sense::hover());
    let p = ui.painter_at(rect);
    let cell = rect.width() / 4.0;
    for ou in 0..4u8 {
        for ov in 0..4u8 {
            let key = dentlab_components::config::corner_table_key(ou, ov);
            let i = CORNER_TABLE_KEYS.iter().position(|k| *k == key).unwrap_or(0);
            let r = Rect::from_min_size(
                rect.min + Vec2::new(ou as f32 * cell, (3 - ov) as f32 * cell),
                Vec2::splat(cell),
            )
            .shrink(2.0);
            p.rect_filled(r, 3.0, Color32::from_rgb(40 + 18 * i as u8, 60, 110 - 8 * i as u8));
            p.text(
                r.center(),
                egui::Align2::CENTER_CENTER,
                format!("{ou},{ov}\n→{},{}", key.0, key.1),
                egui::FontId::monospace(10.0),
                Color32::WHITE,
            );
        }
    }
    ui.weak("the corner's offset (ou across, ov up) in quarter cells from a bone, and the table key it uses");
}

/// Validation issues, one `path: message` a line.
pub(super) fn issues_text(e: &dentlab_components::config::ValidationErrors) -> String {
    e.0.iter().map(|i| format!("{}: {}", i.path, i.message)).collect::<Vec<_>>().join("\n")
}
