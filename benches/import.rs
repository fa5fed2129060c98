//! Importing a big blueprint: generates a 100,000-block ship (in memory, as a `bp.sbc` writes
//! it: one `MyObjectBuilder_CubeBlock` element per block with its subtype, `Min`,
//! orientation, colour and the fields dentlab skips), then times its parse, its mapping into
//! dentlab grids and its report separately, and prints blocks/s; then writes, loads and
//! builds the scenario of the ship as large-grid (2.5 m) and small-grid (0.5 m) blocks.
//!
//! Run with `cargo bench --bench import` (`-- --quick` for 10,000 blocks).

use dentlab::import::{ImportedShip, convert, map::BlueprintMap, sbc};
use dentlab::scenario::{LoadedScenario, build_simulation, parse_scenario};
use dentlab_components::config::SimulationConfiguration;
use std::path::Path;
use std::time::Instant;

/// A ship of `n` blocks: a solid box 50 cubes wide and 40 high, as long as it takes, most of
/// it armour cubes, every 16th block a slope, every 97th a 1 × 1 × 2 thruster laid along x
/// (the next block's place left free for its second cube).
fn blueprint(n: usize, size: &str) -> String {
    let mut s = String::with_capacity(n * 330);
    s.push_str(
        "<?xml version=\"1.0\"?>\n<Definitions xmlns:xsd=\"http://www.w3.org/2001/XMLSchema\" \
         xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <ShipBlueprints>\n    \
         <ShipBlueprint xsi:type=\"MyObjectBuilder_ShipBlueprintDefinition\">\n      <Id \
         Type=\"MyObjectBuilder_ShipBlueprintDefinition\" Subtype=\"Bench\" />\n      \
         <DisplayName>Bench ship</DisplayName>\n      <CubeGrids>\n        <CubeGrid>\n",
    );
    s.push_str(&format!("          <GridSizeEnum>{size}</GridSizeEnum>\n          <CubeBlocks>\n"));
    let (w, h) = (50usize, 40usize);
    let mut i = 0usize;
    let mut slot = 0usize;
    while i < n {
        let (x, y, z) = (slot % w, (slot / w) % h, slot / (w * h));
        slot += 1;
        let (sub, orient) = if i % 97 == 96 && x + 1 < w {
            slot += 1;
            ("LargeBlockSmallThrust", "<BlockOrientation Forward=\"Left\" Up=\"Up\" />")
        } else if i % 16 == 15 {
            ("LargeBlockArmorSlope", "<BlockOrientation Forward=\"Down\" Up=\"Forward\" />")
        } else {
            ("LargeBlockArmorBlock", "")
        };
        s.push_str(&format!(
            "            <MyObjectBuilder_CubeBlock xsi:type=\"MyObjectBuilder_CubeBlock\">\n              \
             <SubtypeName>{sub}</SubtypeName>\n              <EntityId>{}</EntityId>\n              \
             <Min x=\"{x}\" y=\"{y}\" z=\"-{z}\" />\n              {orient}\n              \
             <ColorMaskHSV x=\"0.575\" y=\"0\" z=\"0\" />\n              \
             <BuiltBy>144115188075855895</BuiltBy>\n            </MyObjectBuilder_CubeBlock>\n",
            72_000_000_000_000_000u64 + i as u64
        ));
        i += 1;
    }
    s.push_str(
        "          </CubeBlocks>\n        </CubeGrid>\n      </CubeGrids>\n    </ShipBlueprint>\n  \
         </ShipBlueprints>\n</Definitions>\n",
    );
    s
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Parses, maps and reports one blueprint, printing the times; the ship.
fn import(text: &str, what: &str) -> ImportedShip {
    let path = Path::new("bench.sbc");
    let map = BlueprintMap::default_map();
    let t = Instant::now();
    let bp = sbc::parse_blueprint(path, text).expect("the bench blueprint parses");
    let parse = ms(t);
    let t = Instant::now();
    let ship = convert(
        path,
        text,
        &bp,
        &map,
        Path::new("default map"),
        &SimulationConfiguration::standard(),
        0,
    )
    .expect("the bench blueprint maps");
    let mapping = ms(t);
    let t = Instant::now();
    let report = ship.report.to_string();
    let reporting = ms(t);
    let n = bp.grids[0].blocks.len() as f64;
    let total = parse + mapping + reporting;
    println!(
        "{what}: {:.1} MB, {} blocks → {} dentlab blocks: parse {parse:.1} ms, map {mapping:.1} ms, \
         report {reporting:.2} ms ({} lines); import {total:.1} ms, {:.0} blocks/s",
        text.len() as f64 / 1e6,
        bp.grids[0].blocks.len(),
        ship.report.cubes,
        report.lines().count(),
        n / (total / 1e3)
    );
    ship
}

fn build(ship: ImportedShip, what: &str) {
    let t = Instant::now();
    let text = dentlab::import::scenario_text(&ship);
    let write = ms(t);
    let t = Instant::now();
    let loaded: LoadedScenario =
        parse_scenario(Path::new("bench.ron"), &text).expect("the imported scenario loads");
    let load = ms(t);
    let t = Instant::now();
    let built = build_simulation(&loaded, None).expect("the world builds");
    let world = ms(t);
    drop(built);
    println!(
        "{what}: scenario text {:.1} MB written in {write:.0} ms, loaded in {load:.0} ms, world built in {world:.0} ms",
        text.len() as f64 / 1e6
    );
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let n = if quick { 10_000 } else { 100_000 };
    let t = Instant::now();
    let large = blueprint(n, "Large");
    println!("generated a {n}-block large-grid blueprint in {:.0} ms", ms(t));
    // Warm the allocator and caches once; the second run is timed.
    drop(import(&large, "warm-up"));
    let ship = import(&large, "large grid");
    match ship.check_limits() {
        Ok(ship) => build(ship, "large grid"),
        Err(e) => println!("large grid: refused by the scenario limits: {e}"),
    }
    let small =
        large.replace("<GridSizeEnum>Large</GridSizeEnum>", "<GridSizeEnum>Small</GridSizeEnum>");
    let ship = import(&small, "small grid");
    match ship.check_limits() {
        Ok(ship) => build(ship, "small grid"),
        Err(e) => println!("small grid: refused: {e}"),
    }
}
