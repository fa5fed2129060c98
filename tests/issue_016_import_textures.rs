//! An imported ship draws: the block kinds the default map adds (`rigid`, `unknown`) have
//! textures in `assets/textures/`, so the renderer's assets load for an imported scenario's
//! configuration (before, `rigid.png` was missing and every picture of an imported ship failed:
//! `dentlab run --png`, the sandbox's viewport).

use dentlab::import::map::BlueprintMap;
use dentlab::render::headless::load_assets;
use dentlab::scenario::load_scenario;
use std::path::Path;

#[test]
fn every_kind_of_the_default_map_has_a_texture() {
    let loaded = load_scenario(Path::new("scenarios/imported_corvette.ron")).unwrap();
    let names: Vec<&str> = loaded.config.blocks.iter().map(|b| b.name.as_str()).collect();
    for kind in ["rigid", "unknown"] {
        assert!(names.contains(&kind), "the corvette uses {kind}: {names:?}");
    }
    load_assets(&loaded.config, None).expect("the imported ship's textures load");
    // And any ship the default map makes: its configuration with every kind the map defines.
    let config = BlueprintMap::default_map()
        .extend_config(&dentlab_components::config::SimulationConfiguration::standard());
    load_assets(&config, None).expect("every kind of the default map has a texture");
}
