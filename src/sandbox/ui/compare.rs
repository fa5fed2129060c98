//! A/B compare: configuration B re-run on A's inputs, the Compare tab, and the settings that
//! differ.

use super::SandboxUi;
use crate::sandbox::session::Session;
use dentlab_components::config::SimulationConfiguration;
use egui::Color32;
use glam::Vec3;

/// A/B compare: the same inputs under configuration B.
pub struct Compare {
    /// Configuration B.
    pub config: SimulationConfiguration,
    /// The B session, re-run to A's tick.
    pub session: Option<Session>,
    /// Per bone (position in A, |A − B| in metres), largest first.
    pub deltas: Vec<(Vec3, f32)>,
    /// Side by side pictures instead of the delta overlay.
    pub side_by_side: bool,
    /// Bumped whenever B is re-run (a new world: its renderer must forget the old one).
    pub generation: u64,
    /// A's [`SandboxUi::generation`] B was last re-run for: A's world rebuilt since (a reset,
    /// a jump, a placed block, a reload) re-runs B.
    pub of_generation: u64,
    /// Where configuration B came from, as the panel names B: `snapshot of A at tick T` or
    /// the file it was loaded from.
    pub b_name: String,
}

impl Session {
    /// One tick fed only by queued inputs (the B side of a compare, whose inputs come from A's
    /// record, scripted ones included).
    pub fn step_without_timeline(&mut self) {
        let keep = std::mem::take(&mut self.built.timeline);
        self.step();
        self.built.timeline = keep;
    }
}

impl SandboxUi {
    /// Starts A/B compare with B = the configuration now, then lets the designer change A.
    pub fn start_compare(&mut self) {
        let name = format!("snapshot of A at tick {}", self.session.tick());
        self.start_compare_with(self.session.config().clone(), name);
    }

    /// Starts A/B compare with B = `config`, named `b_name` in the panel (keeps side by side
    /// if comparing already).
    pub fn start_compare_with(&mut self, config: SimulationConfiguration, b_name: String) {
        let side_by_side = self.compare.as_ref().is_some_and(|c| c.side_by_side);
        self.compare = Some(Compare {
            config,
            session: None,
            deltas: Vec::new(),
            side_by_side,
            generation: 0,
            of_generation: self.generation,
            b_name,
        });
        self.rerun_compare();
    }

    /// Starts A/B compare with B = the configuration file [`SandboxUi::config_path`] (the
    /// Tuning tab's file), named by its path.
    pub fn compare_with_file(&mut self) {
        let p = std::path::PathBuf::from(&self.config_path);
        match crate::scenario::load_config(&p) {
            Ok(c) => {
                self.start_compare_with(c, p.display().to_string());
                self.status = format!("B: configuration {}", p.display());
            }
            Err(e) => self.status = format!("B not loaded: {e}"),
        }
    }

    /// A as the panel names it: `the live run (scenario NAME, tick T)`.
    pub fn a_name(&self) -> String {
        format!(
            "the live run (scenario {}, tick {})",
            self.session.loaded.scenario.name,
            self.session.tick()
        )
    }

    /// Re-runs B from the start to A's tick with A's inputs.
    pub fn rerun_compare(&mut self) {
        let Some(c) = &mut self.compare else { return };
        let mut l = self.session.loaded.clone();
        l.config = c.config.clone();
        l.scenario.events.clear();
        match Session::new(l, Some(self.session.seed), None) {
            Ok(mut b) => {
                for rec in self.session.recorded.clone() {
                    for e in &rec.events {
                        b.queue(e.clone());
                    }
                    b.step_without_timeline();
                }
                c.deltas = deltas(&mut self.session, &mut b);
                c.session = Some(b);
                c.generation += 1;
                c.of_generation = self.generation;
            }
            Err(e) => {
                c.session = None;
                c.deltas.clear();
                c.of_generation = self.generation;
                self.status = format!("compare failed: {e}");
            }
        }
    }

    pub(super) fn compare_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("A/B: the session (A) beside the same inputs under configuration B. Snapshot B, then change A in Tuning.");
        ui.horizontal(|ui| {
            if ui
                .button("Snapshot B = now")
                .on_hover_text("B: A's configuration now, re-run from tick 0 on A's inputs")
                .clicked()
            {
                self.start_compare();
            }
            if ui
                .button("B = file")
                .on_hover_text(format!(
                    "B: the configuration file {} (the Tuning tab's file)",
                    self.config_path
                ))
                .clicked()
            {
                self.compare_with_file();
            }
            if self.compare.is_some() {
                if ui.button("Re-run B").clicked() {
                    self.rerun_compare();
                }
                if ui.button("Stop").clicked() {
                    self.compare = None;
                }
            }
        });
        let changed_at: Vec<u64> =
            self.session.recorded.iter().filter(|t| t.config.is_some()).map(|t| t.tick).collect();
        let a_name = self.a_name();
        if let Some(c) = &mut self.compare {
            ui.checkbox(&mut c.side_by_side, "side by side (else a per-bone delta heatmap over A)");
            ui.add(
                egui::Label::new(
                    egui::RichText::new(compare_summary(
                        c,
                        &a_name,
                        self.session.hash,
                        self.session.tick(),
                    ))
                    .monospace(),
                )
                .wrap(),
            );
            let a = self.session.config();
            let diff = config_diff(a, &c.config);
            if !changed_at.is_empty() {
                let ticks: Vec<String> = changed_at.iter().take(8).map(|t| t.to_string()).collect();
                let more = if changed_at.len() > 8 { ", …" } else { "" };
                ui.colored_label(
                    Color32::from_rgb(230, 180, 60),
                    format!(
                        "A's configuration changed during this run (from tick {}{more}); B ran \
                         configuration B from tick 0, so bones can differ where the settings \
                         now agree.",
                        ticks.join(", ")
                    ),
                );
            }
            // One id whatever the count, so the list stays open as settings change.
            let title = format!("{} setting(s) differ (A · B)", diff.len());
            egui::CollapsingHeader::new(title).id_salt("settings_differ").show(ui, |ui| {
                for d in diff {
                    ui.add(egui::Label::new(egui::RichText::new(d.to_string()).monospace()).wrap())
                        .on_hover_text(format!("{}\nA: {a_name}\nB: {}", d.path, c.b_name));
                }
            });
        }
    }
}

/// The A/B numbers as the panel shows them: what A (`a_name`) and B are, bones that differ,
/// the largest difference, and both sides' tick and hash.
pub fn compare_summary(c: &Compare, a_name: &str, a_hash: u64, a_tick: u64) -> String {
    let n = c.deltas.iter().filter(|d| d.1 > 1e-6).count();
    let max = c.deltas.first().map_or(0.0, |d| d.1);
    let mut text = format!(
        "A: {a_name}\nB: {} (configuration B from tick 0 on A's inputs)\n{n} bones differ; \
         largest |A − B| {max:.4} m",
        c.b_name
    );
    match &c.session {
        Some(b) => text.push_str(&format!(
            "\nA hash {a_hash:#018x} (tick {a_tick})\nB hash {:#018x} (tick {})",
            b.hash,
            b.tick()
        )),
        None => text.push_str("\nB is not running (see the status line)"),
    }
    text
}

/// Per bone still used by a block of A: (its position in A, world metres, |A − B| in metres),
/// largest first.
pub fn deltas(a: &mut Session, b: &mut Session) -> Vec<(Vec3, f32)> {
    let mut out = Vec::new();
    let ga = a.grids();
    let gb = b.grids();
    for ((ida, ea), (_, eb)) in ga.iter().zip(&gb) {
        let _ = ida;
        // Drawn where A's grid sits in the world.
        let placed = a.built.sim.world.get::<dentlab_components::GridPlacement>(*ea);
        let placed = placed.copied().unwrap_or_default();
        let ba = a.built.sim.bones(*ea);
        let bb = b.built.sim.bones(*eb);
        let grid = a.built.sim.grid(*ea);
        let mut seen = std::collections::BTreeSet::new();
        for (bone, _) in ba.iter_nonzero().chain(bb.iter_nonzero()) {
            // Only bones a block of A still uses; each drawn where A's mesh has it.
            if grid.bone_owners(bone) > 0 && seen.insert(bone.to_array()) {
                let d = (ba.get(bone) - bb.get(bone)).length();
                out.push((placed.to_world(bone.as_vec3() + ba.get(bone)), d));
            }
        }
    }
    out.sort_by(|x, y| y.1.total_cmp(&x.1));
    out
}

/// One setting that differs between configurations A and B.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SettingDiff {
    /// Its field path, `explosion.types[grenade].radius_m`: list items are named by their
    /// `name` (and `size`, for block types) or the table's `offset` when those tell them
    /// apart, else by index.
    pub path: String,
    /// Its value in A (`None`: A has no such item).
    pub a: Option<String>,
    /// Its value in B (`None`: B has no such item).
    pub b: Option<String>,
}

impl std::fmt::Display for SettingDiff {
    /// `path: A value unit, B value unit` (`bone_deformation.max_bone_offset_m: A 0.5 m, B
    /// 1 m`); a side without the item says `(none)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let unit = unit_of(&self.path);
        let side = |v: &Option<String>| match v {
            None => "(none)".to_string(),
            Some(x) if !unit.is_empty() && x.parse::<f64>().is_ok() => format!("{x}{unit}"),
            Some(x) => x.clone(),
        };
        write!(f, "{}: A {}, B {}", self.path, side(&self.a), side(&self.b))
    }
}

/// The unit of a setting by its field path (see docs/configuration.md), with its leading
/// space: `" m"`, `" m/s"`, `" N·s"`, `" HP"` (hit points), `" HP per N·s"`, `" ×
/// MaxBoneOffset"` for the fractions of it, `""` for plain ratios and items.
pub fn unit_of(path: &str) -> &'static str {
    let field = path.rsplit('.').next().unwrap_or(path);
    if field.ends_with(']') {
        return "";
    }
    match field {
        "damage_per_impulse" => " HP per N·s",
        "damage" | "integrity" => " HP",
        "min_intensity"
        | "max_intensity"
        | "deformation_intensity"
        | "cosmetic_max"
        | "deformation_coefficient"
        | "corner_bone_intensity"
        | "closer_bone_intensity"
        | "further_bone_intensity" => " × MaxBoneOffset",
        f if f.ends_with("_impulse") || f == "damage_impulse_threshold" => " N·s",
        f if f.ends_with("_mps") => " m/s",
        f if f.ends_with("_m") => " m",
        _ => "",
    }
}

/// The settings that differ between configurations `a` (A) and `b` (B), by field path: both
/// are walked as trees, so a list that grows in one adds its new items and shifts nothing
/// else. Fields in name order, list items in list order.
pub fn config_diff(a: &SimulationConfiguration, b: &SimulationConfiguration) -> Vec<SettingDiff> {
    let ta = serde_json::to_value(a).unwrap_or(serde_json::Value::Null);
    let tb = serde_json::to_value(b).unwrap_or(serde_json::Value::Null);
    let mut out = Vec::new();
    diff_values("", Some(&ta), Some(&tb), &mut out);
    out
}

fn join_path(base: &str, field: &str) -> String {
    if base.is_empty() { field.to_string() } else { format!("{base}.{field}") }
}

/// A value as a setting shows it: numbers as the `f32` they were, text without quotes.
fn value_text(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Number(n) if n.is_f64() => {
            n.as_f64().map_or(n.to_string(), |x| (x as f32).to_string())
        }
        Value::String(t) => t.clone(),
        Value::Array(items) => {
            format!("[{}]", items.iter().map(value_text).collect::<Vec<_>>().join(", "))
        }
        Value::Object(m) => format!(
            "({})",
            m.iter().map(|(k, x)| format!("{k}: {}", value_text(x))).collect::<Vec<_>>().join(", ")
        ),
        other => other.to_string(),
    }
}

/// What names a list item: its `name` (with its `size`, if it has one) or its `offset`.
fn item_key(v: &serde_json::Value) -> Option<String> {
    let m = v.as_object()?;
    if let Some(name) = m.get("name").and_then(|n| n.as_str()) {
        return Some(match m.get("size") {
            Some(size) => format!("{name} {} m", value_text(size)),
            None => name.to_string(),
        });
    }
    m.get("offset").map(value_text)
}

/// Keys for every item of `items`, if each has one and no two share it.
fn item_keys(items: &[serde_json::Value]) -> Option<Vec<String>> {
    let keys: Vec<String> = items.iter().map(item_key).collect::<Option<_>>()?;
    let unique: std::collections::BTreeSet<&String> = keys.iter().collect();
    (unique.len() == keys.len()).then_some(keys)
}

fn diff_values(
    path: &str,
    a: Option<&serde_json::Value>,
    b: Option<&serde_json::Value>,
    out: &mut Vec<SettingDiff>,
) {
    use serde_json::Value;
    match (a, b) {
        (Some(Value::Object(ma)), Some(Value::Object(mb))) => {
            for (k, va) in ma {
                diff_values(&join_path(path, k), Some(va), mb.get(k), out);
            }
            for (k, vb) in mb.iter().filter(|(k, _)| !ma.contains_key(*k)) {
                diff_values(&join_path(path, k), None, Some(vb), out);
            }
        }
        (Some(Value::Array(la)), Some(Value::Array(lb))) => match (item_keys(la), item_keys(lb)) {
            (Some(ka), Some(kb)) => {
                for (key, va) in ka.iter().zip(la) {
                    let vb = kb.iter().position(|k| k == key).map(|i| &lb[i]);
                    diff_values(&format!("{path}[{key}]"), Some(va), vb, out);
                }
                for (key, vb) in kb.iter().zip(lb).filter(|(k, _)| !ka.contains(k)) {
                    diff_values(&format!("{path}[{key}]"), None, Some(vb), out);
                }
            }
            _ => {
                for i in 0..la.len().max(lb.len()) {
                    diff_values(&format!("{path}[{i}]"), la.get(i), lb.get(i), out);
                }
            }
        },
        (Some(x), Some(y)) if x == y => {}
        (None, None) => {}
        (x, y) => out.push(SettingDiff {
            path: path.to_string(),
            a: x.map(value_text),
            b: y.map(value_text),
        }),
    }
}
