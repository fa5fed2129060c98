//! The Help tab: the keys and mouse.

/// Keys and mouse.
pub fn help_ui(ui: &mut egui::Ui) {
    ui.heading("Keys");
    // One wrapped line per key: the panel's width, never wider (a grid of unwrapped rows
    // widened the panel for good).
    for (k, what) in HELP {
        ui.horizontal_wrapped(|ui| {
            ui.label(egui::RichText::new(*k).monospace().strong());
            ui.add(egui::Label::new(*what).wrap());
        });
    }
}

/// The shortcuts, as the help panel and docs/sandbox.md list them.
pub const HELP: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    (". or N", "one tick"),
    (",", "one tick back (the timeline's ‹ step)"),
    ("click / drag on the timeline", "go to that tick: back from a keyframe, forward by running"),
    ("Esc", "stop running to a tick"),
    ("[ ]", "half / double speed"),
    ("R", "reset to the scenario's start (new journal; asks first when work is not exported)"),
    ("F", "frame the grid"),
    ("V", "next view: shaded, heatmap, gizmos, wireframe, cause"),
    ("P", "screenshot of the viewport (PNG)"),
    (
        "1 … 0, B",
        "tools: inspect, destroy, remove, grind, damage, repair, shoot, explode, impact, throw; B place",
    ),
    ("left click", "use the tool on the cell under the cursor"),
    ("left drag", "orbit"),
    ("right / middle drag, Shift+left drag", "pan"),
    ("wheel, + / -", "zoom"),
    ("arrows", "orbit"),
    ("F1 or H", "this help"),
    ("Ctrl+Q", "quit (asks first when work is not exported, as the window's close button does)"),
    ("Ctrl+Z", "undo the last action (a tool click, a tuning change, a placed block)"),
    ("Ctrl+Shift+Z or Ctrl+Y", "redo"),
    ("Ctrl+O", "open a scenario, replay or snapshot (File › Open…; or drop a file on the window)"),
];
