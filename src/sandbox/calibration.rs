//! The calibration sheet: the same corner destroyed at all 16 positions a block corner can
//! take in the bone lattice, side by side (`scenarios/all_16_corner_positions.ron`), with each
//! position's corner displacement, measured in the run and predicted by the table's model.

use crate::calibrate::fit::{fit_table, position_looks};
use crate::render::headless::load_assets;
use crate::render::{Camera, Gpu, Renderer, View};
use crate::scenario::{LoadedScenario, ScenarioError, build_simulation, parse_scenario};
use dentlab_components::config::{CORNER_TABLE_KEYS, SimulationConfiguration};
use glam::Vec3;
use std::path::Path;

/// The sheet's scenario, built into the binary.
pub const SHEET_SCENARIO: &str = include_str!("../../scenarios/all_16_corner_positions.ron");

/// The corner's cell coordinate for position index 0..4 along an axis.
const CORNER_CELLS: [i32; 4] = [40, 99, 158, 217];

/// One position of the sheet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetEntry {
    /// `(ou, ov)`.
    pub position: (u8, u8),
    /// The table key it uses.
    pub key: (u8, u8),
    /// The corner point in grid metres (x, y; the edge runs along z).
    pub corner_m: (f32, f32),
    /// Displacement of the corner point (mid-edge, 1.25 m up) in the run, metres: the
    /// trilinear sample of the bones, as the mesh moves there.
    pub measured_m: f32,
    /// The model's corner displacement, in units of `s(n) · MaxBoneOffset`.
    pub predicted: f64,
}

/// The sheet's scenario under `config`.
pub fn sheet_scenario(config: &SimulationConfiguration) -> LoadedScenario {
    let mut l = parse_scenario(Path::new("all_16_corner_positions.ron"), SHEET_SCENARIO)
        .expect("the built-in sheet scenario parses");
    l.config = config.clone();
    l
}

/// Runs the sheet under `config`: each position's numbers, row by row (`ou`, then `ov`).
pub fn measure(config: &SimulationConfiguration) -> Result<Vec<SheetEntry>, ScenarioError> {
    let loaded = sheet_scenario(config);
    let mut built = build_simulation(&loaded, None)?;
    built.run(loaded.scenario.ticks, |_, _| {});
    let sim = &mut built.sim;
    let grid = {
        let mut q =
            sim.world.query::<(bevy_ecs::entity::Entity, &dentlab_components::grid::GridId)>();
        q.iter(&sim.world).map(|(e, _)| e).next().expect("one grid")
    };
    let bones = sim.bones(grid);
    let looks = position_looks(&config.cube_grid_deformation.lookup());
    let mut out = Vec::new();
    for (i, look) in looks.iter().enumerate() {
        let (ou, ov) = (i / 4, i % 4);
        let cx = CORNER_CELLS[ou] as f32 * 0.25;
        let cy = CORNER_CELLS[ov] as f32 * 0.25;
        let measured = bones.sample(Vec3::new(cx, cy, 1.25)).length();
        out.push(SheetEntry {
            position: look.position,
            key: look.key,
            corner_m: (cx, cy),
            measured_m: measured,
            predicted: look.corner_displacement,
        });
    }
    Ok(out)
}

/// The auto-fit's proposal: the table's 10 entries fitted to the reference dent.
pub fn proposed_table(config: &SimulationConfiguration) -> SimulationConfiguration {
    let mut c = config.clone();
    let fit = fit_table();
    for (key, t) in CORNER_TABLE_KEYS.iter().zip(fit) {
        if let Some(e) = c
            .cube_grid_deformation
            .corner_deformation_intensities
            .iter_mut()
            .find(|e| e.offset == *key)
        {
            e.intensities = t;
        }
    }
    c
}

/// The camera of the sheet: from above and slightly south, all 16 positions in view.
pub fn sheet_camera() -> Camera {
    Camera { eye: Vec3::new(32.0, -14.0, 62.0), target: Vec3::new(32.0, 31.0, 0.0), fov_deg: 45.0 }
}

/// The size the sandbox renders the sheet at, pixels (its Open large window's full size).
pub const SHEET_SIZE: (u32, u32) = (960, 720);

/// A position's labels on the sheet, top to bottom: its corner position, its table key, its
/// measured corner displacement (`ou 1 ov 2`, `key (1, 2)`, `470 mm`).
pub fn sheet_labels(e: &SheetEntry) -> [String; 3] {
    [
        format!("ou {} ov {}", e.position.0, e.position.1),
        format!("key ({}, {})", e.key.0, e.key.1),
        format!("{:.0} mm", e.measured_m * 1000.0),
    ]
}

/// Renders the sheet under `config` (heatmap, each position labelled with its measured corner
/// displacement in millimetres on the block, and below the block its corner position and the
/// table key it uses: [`sheet_labels`]).
pub fn render_sheet(
    gpu: Gpu,
    config: &SimulationConfiguration,
    size: (u32, u32),
) -> Result<image::RgbaImage, crate::render::headless::RenderError> {
    let loaded = sheet_scenario(config);
    let assets = load_assets(config, None)?;
    let mut built = build_simulation(&loaded, None)?;
    crate::render::bones::follow(&mut built.sim.world);
    built.run(loaded.scenario.ticks, |_, _| {});
    let entries = measure(config)?;
    let mut renderer = Renderer::new(gpu, config, &assets);
    let cam = sheet_camera();
    let mut img = renderer.frame(&mut built.sim.world, &cam, View::Heatmap, size);
    let px = glam::Vec2::new(size.0 as f32, size.1 as f32);
    // Glyph pixels: 3 at 960 px tall, 2 at 720.
    let scale = (i64::from(size.1) / 320).max(1);
    for e in &entries {
        let [position, key, mm] = sheet_labels(e);
        let p = Vec3::new(e.corner_m.0, e.corner_m.1, 2.5);
        if let Some(at) = super::view::project(&cam, p, px) {
            let (x, y) = (at.x as i64, at.y as i64);
            crate::render::legend::draw_text(&mut img, &mm, x + 14 * scale, y + 11 * scale, scale);
        }
        // Under the group of blocks: its nearest bottom edge (2.5 m south of the corner).
        let below = Vec3::new(e.corner_m.0, e.corner_m.1 - 2.5, 0.0);
        if let Some(at) = super::view::project(&cam, below, px) {
            let (x, y) = (at.x as i64, at.y as i64);
            crate::render::legend::draw_text_centred(&mut img, &position, x, y + 6 * scale, scale);
            crate::render::legend::draw_text_centred(&mut img, &key, x, y + 13 * scale, scale);
        }
    }
    Ok(img)
}

/// `dentlab calibrate --png FILE`: writes the sheet.
pub fn write_sheet(config: &SimulationConfiguration, file: &Path) -> Result<String, String> {
    let gpu = Gpu::new().map_err(|e| e.to_string())?;
    let adapter = gpu.info.name.clone();
    let img = render_sheet(gpu, config, (1280, 960)).map_err(|e| e.to_string())?;
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", file.display()))?;
    }
    crate::output::write_png(file, &img).map_err(|e| e.to_string())?;
    Ok(adapter)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_position_dents_and_the_fit_keeps_the_table_valid() {
        let c = SimulationConfiguration::standard();
        let e = measure(&c).unwrap();
        assert_eq!(e.len(), 16);
        assert!(e.iter().all(|x| x.measured_m > 0.0), "{e:?}");
        assert!(proposed_table(&c).validate().is_ok());
    }
}
