//! The Inspect tab (a bone's offset and causes, the per-trigger costs) and the words for
//! cells and bones.

use super::SandboxUi;
use dentlab_systems::prelude::*;

impl SandboxUi {
    pub(super) fn inspect_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Bone");
        match self.inspected {
            None => {
                ui.label("Pick the Inspect tool (1) and click the hull.");
            }
            Some((g, b)) => {
                if let Some(e) = self.session.grid_entity(g) {
                    let bones = self.session.built.sim.bones(e);
                    let v = bones.get(b);
                    let cause = bones.cause(b);
                    ui.monospace(format!("grid {} bone {}", g.0, bone_text(b)));
                    ui.monospace(format!("offset ({:+.4}, {:+.4}, {:+.4}) m", v.x, v.y, v.z));
                    ui.monospace(format!("length {:.4} m", v.length()));
                    ui.monospace(match cause.last {
                        Some(t) => format!("last moved by {}", t.label()),
                        None => "never moved".to_string(),
                    });
                    egui::Grid::new("cause").show(ui, |ui| {
                        for (t, m) in Trigger::ALL.iter().zip(cause.moved_m) {
                            ui.label(t.label());
                            ui.monospace(format!("{m:.4} m")).on_hover_text(format!(
                                "the pushes {} asked of this bone, summed, metres",
                                t.label()
                            ));
                            ui.end_row();
                        }
                    });
                    ui.weak("pushes asked of the bone, summed, before the MaxBoneOffset clamp");
                }
            }
        }
        ui.separator();
        ui.heading("Grids");
        for (id, e) in self.session.grids() {
            let grid = self.session.built.sim.grid(e);
            let (blocks, grid_bytes) = (grid.len(), grid.memory_bytes());
            let bones = self.session.built.sim.bones(e);
            let moved = bones.iter_nonzero().count();
            ui.monospace(format!(
                "grid {}: {blocks} blocks, {} bones stored ({moved} off rest), {:.1} MiB bones + {:.1} MiB cells",
                id.0,
                bones.stored_bones(),
                (bones.memory_bytes() + bones.attribution_bytes()) as f64 / (1 << 20) as f64,
                grid_bytes as f64 / (1 << 20) as f64
            ));
        }
        ui.separator();
        ui.heading("Cost per trigger");
        let recent: Vec<_> = self.session.costs.iter().rev().take(60).collect();
        ui.label(format!("the last {} ticks", recent.len()));
        egui::Grid::new("costs").striped(true).show(ui, |ui| {
            ui.strong("phase").on_hover_text("the tick's phases, in the order they run");
            ui.strong("events").on_hover_text("events the phase handled, summed over the ticks");
            ui.strong("bones").on_hover_text("bone writes by the phase, summed over the ticks");
            ui.strong("µs").on_hover_text("the phase's wall time, microseconds, summed");
            ui.strong("last tick µs").on_hover_text("the phase's wall time in the last tick, µs");
            ui.end_row();
            for (p, name) in crate::runner::PHASES.iter().enumerate() {
                ui.label(*name);
                ui.monospace(recent.iter().map(|c| c.events[p]).sum::<u64>().to_string());
                ui.monospace(recent.iter().map(|c| c.bones[p]).sum::<u64>().to_string());
                ui.monospace(format!(
                    "{:.0}",
                    recent.iter().map(|c| c.time[p].as_secs_f64()).sum::<f64>() * 1e6
                ));
                ui.monospace(format!(
                    "{:.0}",
                    recent.first().map_or(0.0, |c| c.time[p].as_secs_f64() * 1e6)
                ));
                ui.end_row();
            }
        });
        self.wire_cost_ui(ui, &recent);
    }

    /// What the recent ticks would cost to send to clients: events only, bone state, and
    /// SE1's dense boxes for the same changes.
    fn wire_cost_ui(&self, ui: &mut egui::Ui, recent: &[&crate::sandbox::session::TickCost]) {
        use crate::wire::WireTotals;
        let mut sum = WireTotals::default();
        for c in recent {
            sum.add(&c.wire);
        }
        let (s, t) = (sum.sum, sum.ticks);
        ui.label(format!(
            "Wire, the last {t} ticks: {} events, {} bones changed",
            s.events, s.changed_bones
        ));
        egui::Grid::new("wire_costs").striped(true).show(ui, |ui| {
            ui.strong("encoding").on_hover_text("the wire encodings of docs/wire.md");
            ui.strong("bytes").on_hover_text("bytes for the ticks above, summed");
            ui.strong("B/tick").on_hover_text("bytes per tick");
            ui.strong("B/event").on_hover_text("bytes per event");
            ui.strong("B/changed bone").on_hover_text("bytes per bone whose sent value changed");
            ui.end_row();
            for (name, bytes) in [
                ("events only", s.event_bytes),
                ("bone state", s.bone_bytes),
                ("SE1 dense boxes", s.se1_bytes),
            ] {
                ui.label(name);
                ui.monospace(bytes.to_string());
                ui.monospace(format!("{:.1}", WireTotals::per(bytes, t)));
                ui.monospace(format!("{:.1}", WireTotals::per(bytes, s.events)));
                ui.monospace(format!("{:.2}", WireTotals::per(bytes, s.changed_bones)));
                ui.end_row();
            }
        });
    }
}

/// `v` as shown to two decimals: 0 for what would print as "-0.00".
pub(super) fn shown(v: f32) -> f32 {
    if v.abs() < 0.005 { 0.0 } else { v }
}

/// A cell as a person reads it: its index on the 0.25 m grid and where its minimum corner is.
pub(super) fn cell_text(c: glam::IVec3) -> String {
    let m = c.as_vec3() * dentlab_components::block::CELL_SIZE_M;
    format!(
        "({}, {}, {}) (0.25 m cells; corner at ({:.2}, {:.2}, {:.2}) m)",
        c.x, c.y, c.z, m.x, m.y, m.z
    )
}

/// A bone as a person reads it: its lattice index and where it stands (bones are 1 m apart).
pub(super) fn bone_text(b: glam::IVec3) -> String {
    format!("({}, {}, {}) (1 m lattice; at ({}, {}, {}) m)", b.x, b.y, b.z, b.x, b.y, b.z)
}
