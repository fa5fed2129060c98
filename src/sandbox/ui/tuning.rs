//! The Tuning tab and its widgets: falloff menus and plots, the impact curve, the corner
//! diagram.

use super::{HoverTextWith, SandboxUi};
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
        let shipped = super::standard_configuration();
        let d = &mut self.draft;
        egui::CollapsingHeader::new("Bones").default_open(true).show(ui, |ui| {
            let b = &shipped.bone_deformation;
            ui.add(
                egui::Slider::new(&mut d.bone_deformation.max_bone_offset_m, 0.0..=1.0)
                    .text("MaxBoneOffset")
                    .suffix(" m"),
            )
            .on_hover_text_with(|| {
                tip(
                    "the largest offset a bone may take from rest, and the metres of intensity 1",
                    metres(b.max_bone_offset_m),
                )
            });
            ui.add(
                egui::Slider::new(&mut d.bone_deformation.min_bone_gap_m, 0.0..=1.0)
                    .text("min bone gap")
                    .suffix(" m"),
            )
            .on_hover_text_with(|| {
                tip(
                    "neighbouring bones never come closer than this (no-inversion guard)",
                    metres(b.min_bone_gap_m),
                )
            });
            let r = &shipped.random_deformation;
            ui.add(
                percent(egui::Slider::new(&mut d.random_deformation.min_intensity, 0.0..=1.0))
                    .text("random min")
                    .suffix(OF_MAX),
            )
            .on_hover_text_with(|| tip("random pass: least push", of_max(r.min_intensity)));
            ui.add(
                percent(egui::Slider::new(&mut d.random_deformation.max_intensity, 0.0..=1.0))
                    .text("random max")
                    .suffix(OF_MAX),
            )
            .on_hover_text_with(|| {
                tip("random pass: largest push (0 turns it off)", of_max(r.max_intensity))
            });
        });
        // The unit in the title: the cells are × MaxBoneOffset (for a 2.5 m block).
        egui::CollapsingHeader::new("Deformation table (10 entries, × MaxBoneOffset)").default_open(true).show(
            ui,
            |ui| {
                corner_diagram(ui);
                egui::Grid::new("table").striped(true).show(ui, |ui| {
                    ui.label("key").on_hover_text(
                        "the table key (a, b): the corner's offset in quarter cells, mirrored so \
                         a ≤ b (see the diagram above)",
                    );
                    ui.label("corner").on_hover_text(
                        "the bone at the corner, in units of MaxBoneOffset (× MaxBoneOffset) for a 2.5 m block",
                    );
                    ui.label("closer").on_hover_text(
                        "the bones beside it along the nearer face, × MaxBoneOffset for a 2.5 m block",
                    );
                    ui.label("further").on_hover_text(
                        "the bones beyond, × MaxBoneOffset for a 2.5 m block",
                    );
                    ui.end_row();
                    let standard = CubeGridDeformationConfiguration::default();
                    for e in &mut d.cube_grid_deformation.corner_deformation_intensities {
                        ui.monospace(format!("({}, {})", e.offset.0, e.offset.1)).on_hover_text_with(|| {
                            format!(
                                "table key ({}, {}): used by the corner positions (ou, ov) = \
                                 {} (quarter cells from a bone)",
                                e.offset.0,
                                e.offset.1,
                                positions_of(e.offset)
                            )
                        });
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
                            let key = e.offset;
                            let tip = move || {
                                format!(
                                    "key ({}, {}): {name} bone intensity, × MaxBoneOffset (a \
                                     fraction of it) for a 2.5 m block; default {}{}",
                                    key.0,
                                    key.1,
                                    default.map_or("none".into(), |w| format!("{w}")),
                                    if changed { " (changed)" } else { "" }
                                )
                            };
                            let mut value = egui::DragValue::new(v)
                                .speed(0.005)
                                .range(0.0..=2.0)
                                .fixed_decimals(3);
                            if changed {
                                // Values changed from the defaults are marked with a dot.
                                value = value.prefix("• ");
                            }
                            ui.add(value).on_hover_text_with(tip);
                        }
                        ui.end_row();
                    }
                });
            },
        );
        egui::CollapsingHeader::new("Explosions").show(ui, |ui| {
            for (i, t) in d.explosion.types.iter_mut().enumerate() {
                let was = shipped.explosion.types.iter().find(|x| x.name == t.name);
                ui.strong(&t.name);
                ui.add(egui::Slider::new(&mut t.radius_m, 0.1..=50.0).text("radius").suffix(" m"))
                    .on_hover_text_with(|| {
                        tip_or(
                            "R: blocks and bones within it are reached",
                            was.map(|w| metres(w.radius_m)),
                        )
                    });
                ui.add(egui::Slider::new(&mut t.damage, 0.0..=5000.0).text("damage").suffix(HP))
                    .on_hover_text_with(|| {
                        tip_or(
                            "damage at the centre, hit points (falls off with the falloff)",
                            was.map(|w| hp(w.damage)),
                        )
                    });
                ui.add(
                    percent(egui::Slider::new(&mut t.deformation_intensity, 0.0..=1.0))
                        .text("intensity")
                        .suffix(OF_MAX),
                )
                .on_hover_text_with(|| {
                    tip_or(
                        "S: a bone's push at the centre",
                        was.map(|w| of_max(w.deformation_intensity)),
                    )
                });
                falloff_combo(ui, &format!("falloff##{i}"), &mut t.falloff);
                let id = format!("xfall{i}");
                let r = falloff_plot(ui, &id, &mut t.falloff, t.radius_m);
                self.layout.plots.push((id, r));
            }
        });
        egui::CollapsingHeader::new("Light impacts").show(ui, |ui| {
            let s = &mut d.grid_impact_damage_settings;
            let w = &shipped.grid_impact_damage_settings;
            ui.add(
                egui::DragValue::new(&mut s.min_cosmetic_deformation_impulse)
                    .prefix("cosmetic from ")
                    .suffix(" N·s"),
            )
            .on_hover_text_with(|| {
                tip(
                    "MinCosmeticDeformationImpulse: below it, an impact does nothing",
                    impulse(w.min_cosmetic_deformation_impulse),
                )
            });
            ui.add(
                egui::DragValue::new(&mut s.max_cosmetic_deformation_impulse)
                    .prefix("full dent at ")
                    .suffix(" N·s"),
            )
            .on_hover_text_with(|| {
                tip(
                    "MaxCosmeticDeformationImpulse: the full cosmetic dent from here",
                    impulse(w.max_cosmetic_deformation_impulse),
                )
            });
            ui.add(
                egui::DragValue::new(&mut s.damage_impulse_threshold)
                    .prefix("damage from ")
                    .suffix(" N·s"),
            )
            .on_hover_text_with(|| {
                tip(
                    "at or above it an impact deals damage and makes no cosmetic dent",
                    impulse(w.damage_impulse_threshold),
                )
            });
            ui.add(
                egui::DragValue::new(&mut s.damage_per_impulse)
                    .speed(0.001)
                    .prefix("damage ")
                    .suffix(" HP per N·s"),
            )
            .on_hover_text_with(|| {
                tip(
                    "a damaging impact deals J × this, hit points",
                    format!("{} HP per N·s", w.damage_per_impulse),
                )
            });
            ui.add(
                egui::Slider::new(&mut s.cosmetic_radius_m, 0.05..=5.0)
                    .text("dent radius")
                    .suffix(" m"),
            )
            .on_hover_text_with(|| {
                tip("bones this near the point move", metres(w.cosmetic_radius_m))
            });
            ui.add(
                percent(egui::Slider::new(&mut s.cosmetic_max, 0.0..=1.0))
                    .text("dent max")
                    .suffix(OF_MAX),
            )
            .on_hover_text_with(|| tip("the full cosmetic dent's depth", of_max(w.cosmetic_max)));
            let r = impact_plot(ui, s, d.bone_deformation.max_bone_offset_m);
            self.layout.plots.push(("impact".into(), r));
        });
        egui::CollapsingHeader::new("Projectiles").show(ui, |ui| {
            let blasts: Vec<String> = d.explosion.types.iter().map(|t| t.name.clone()).collect();
            for p in &mut d.projectiles.definitions {
                let was = shipped.projectiles.definitions.iter().find(|x| x.name == p.name);
                ui.strong(&p.name);
                ui.add(egui::DragValue::new(&mut p.damage).prefix("damage ").suffix(HP))
                    .on_hover_text_with(|| {
                        tip_or(
                            "damage into the first block hit, hit points",
                            was.map(|w| hp(w.damage)),
                        )
                    });
                ui.add(egui::DragValue::new(&mut p.speed_mps).prefix("speed ").suffix(" m/s"))
                    .on_hover_text_with(|| {
                        tip_or("muzzle speed", was.map(|w| format!("{} m/s", w.speed_mps)))
                    });
                ui.add(
                    percent_drag(
                        egui::DragValue::new(&mut p.deformation_coefficient).speed(0.0001),
                    )
                    .prefix("k ")
                    .suffix(OF_MAX),
                )
                .on_hover_text_with(|| {
                    tip_or(
                        "k: the dent at the hit point, less the armour's resistance",
                        was.map(|w| of_max(w.deformation_coefficient)),
                    )
                });
                ui.add(
                    egui::DragValue::new(&mut p.soft_radius_m)
                        .speed(0.01)
                        .prefix("dent radius ")
                        .suffix(" m"),
                )
                .on_hover_text_with(|| {
                    tip_or(
                        "bones of the hit block this near the hit point move",
                        was.map(|w| metres(w.soft_radius_m)),
                    )
                });
                ui.add(egui::DragValue::new(&mut p.max_range_m).prefix("range ").suffix(" m"))
                    .on_hover_text_with(|| tip_or(
                        "it vanishes (or a warhead's end-of-range fuse fires) after this flight",
                        was.map(|w| metres(w.max_range_m)),
                    ));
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
                            ui.add(egui::DragValue::new(m).prefix("after ").suffix(" m"))
                                .on_hover_text(
                                    "the fuse also fires after this many metres of flight",
                                );
                        }
                    });
                }
            }
        });
        egui::CollapsingHeader::new("Blocks").show(ui, |ui| {
            egui::Grid::new("blocks").striped(true).show(ui, |ui| {
                ui.label("type, size").on_hover_text("the block type and its edge, metres");
                ui.label("integrity").on_hover_text("hit points of a new block");
                ui.label("ratio").on_hover_text("deformation ratio: how far its bones move");
                ui.label("resistance")
                    .on_hover_text("deformation resistance: the share of a projectile's dent resisted");
                ui.label("multiplier").on_hover_text(
                    "deformation multiplier μ (0..1): every push a bone gets is scaled by the \
                     smallest μ of the blocks it belongs to; 0 keeps the block and the faces \
                     it shares rigid",
                );
                ui.label("deforms")
                    .on_hover_text("uses deformation: off makes the block rigid (μ = 0)");
                ui.end_row();
                for b in &mut d.blocks {
                    let was = shipped.blocks.iter().find(|x| x.name == b.name && x.size == b.size);
                    let size = f32::from(b.size);
                    let who = format!("{} {size} m", b.name);
                    ui.label(&who).on_hover_text_with(|| format!("block type {}, {size} m on an edge", b.name));
                    ui.add(egui::DragValue::new(&mut b.integrity).suffix(HP)).on_hover_text_with(|| tip_or(
                        &format!("{who}: integrity, the hit points of a new block"),
                        was.map(|w| hp(w.integrity)),
                    ));
                    ui.add(egui::DragValue::new(&mut b.deformation_ratio).speed(0.01).suffix("×"))
                        .on_hover_text_with(|| tip_or(
                            &format!("{who}: deformation ratio, the cosmetic dent's scale"),
                            was.map(|w| format!("{}×", w.deformation_ratio)),
                        ));
                    ui.add(
                        percent_drag(egui::DragValue::new(&mut b.deformation_resistance).speed(0.01))
                            .suffix(" %"),
                    )
                    .on_hover_text_with(|| tip_or(
                        &format!("{who}: deformation resistance, the share of a projectile's dent resisted"),
                        was.map(|w| percent_text(w.deformation_resistance)),
                    ));
                    ui.add(
                        egui::DragValue::new(&mut b.deformation_multiplier)
                            .speed(0.01)
                            .range(0.0..=1.0)
                            .suffix("×"),
                    )
                    .on_hover_text_with(|| tip_or(
                        &format!("{who}: deformation multiplier μ, every push on its bones scaled by it"),
                        was.map(|w| format!("{}×", w.deformation_multiplier)),
                    ));
                    ui.checkbox(&mut b.uses_deformation, "").on_hover_text_with(|| tip_or(
                        &format!("{who}: uses deformation (off: rigid)"),
                        was.map(|w| if w.uses_deformation { "on".into() } else { "off".into() }),
                    ));
                    ui.end_row();
                }
            });
        });
    }
}

/// The suffix of a value that is a fraction of `MaxBoneOffset`, shown in percent.
pub(super) const OF_MAX: &str = " % of MaxBoneOffset";

/// The suffix of hit points (integrity, damage).
pub(super) const HP: &str = " HP";

/// A slider over a fraction (0..1) that shows and takes percent; the value kept is the
/// fraction, as the configuration stores it.
pub(super) fn percent(s: egui::Slider<'_>) -> egui::Slider<'_> {
    s.custom_formatter(|v, _| trimmed((v * 100.0) as f32)).custom_parser(parse_percent)
}

/// [`percent`] for a drag value.
pub(super) fn percent_drag(d: egui::DragValue<'_>) -> egui::DragValue<'_> {
    d.custom_formatter(|v, _| trimmed((v * 100.0) as f32)).custom_parser(parse_percent)
}

/// Percent as typed (`12.5`, `12.5 %`) to the fraction.
fn parse_percent(t: &str) -> Option<f64> {
    t.trim().trim_end_matches('%').trim().parse::<f64>().ok().map(|v| v / 100.0)
}

/// A fraction in percent, to two decimals at most (`2 %`, `37.5 %`).
pub(super) fn percent_text(v: f32) -> String {
    format!("{} %", trimmed(v * 100.0))
}

/// `v` to two decimals at most, trailing zeros dropped.
pub(super) fn trimmed(v: f32) -> String {
    let t = format!("{v:.2}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" { "0".into() } else { t.to_string() }
}

/// A fraction of `MaxBoneOffset` as the panel shows it.
fn of_max(v: f32) -> String {
    format!("{}{OF_MAX}", trimmed(v * 100.0))
}

fn metres(v: f32) -> String {
    format!("{v} m")
}

fn hp(v: f32) -> String {
    format!("{v}{HP}")
}

fn impulse(v: f32) -> String {
    format!("{v} N·s")
}

/// A field's hover text: what it is, then its default.
fn tip(what: &str, default: String) -> String {
    format!("{what}; default {default}")
}

/// [`tip`] for an item of a list, whose default is that of the standard item of its name.
fn tip_or(what: &str, default: Option<String>) -> String {
    match default {
        Some(d) => tip(what, d),
        None => format!("{what}; no default (not a standard item)"),
    }
}

/// The corner positions (ou, ov) that use table key `key`.
fn positions_of(key: (u8, u8)) -> String {
    let mut out = Vec::new();
    for ou in 0..4u8 {
        for ov in 0..4u8 {
            if dentlab_components::config::corner_table_key(ou, ov) == key {
                out.push(format!("({ou}, {ov})"));
            }
        }
    }
    out.join(", ")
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
        .label_formatter(move |h| {
            let p = hover_point(h);
            Some(format!(
                "d / R {:.2} ({:.2} m of {radius_m} m): strength {:.0} %",
                p.x,
                p.x * radius_m as f64,
                p.y * 100.0
            ))
        })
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
        .label_formatter(|h| {
            let p = hover_point(h);
            Some(format!("impulse {:.0} N·s: dent {:.3} m", p.x, p.y))
        })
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

/// The point a plot's hover label is about.
fn hover_point(h: &egui_plot::HoverPosition<'_>) -> egui_plot::PlotPoint {
    match h {
        egui_plot::HoverPosition::NearDataPoint { position, .. } => *position,
        egui_plot::HoverPosition::Elsewhere { position } => *position,
    }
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
            ui.interact(r, ui.make_persistent_id(("corner", ou, ov)), Sense::hover())
                .on_hover_text_with(|| format!(
                    "ou {ou} / ov {ov}: a corner {ou} quarter cell(s) across and {ov} up from a \
                     bone uses table key ({}, {})",
                    key.0, key.1
                ));
        }
    }
    ui.weak("the corner's offset (ou across, ov up) in quarter cells from a bone, and the table key it uses");
}

/// Validation issues, one `path: message` a line.
pub(super) fn issues_text(e: &dentlab_components::config::ValidationErrors) -> String {
    e.0.iter().map(|i| format!("{}: {}", i.path, i.message)).collect::<Vec<_>>().join("\n")
}
