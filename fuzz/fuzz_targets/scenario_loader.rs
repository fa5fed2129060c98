//! Fuzzes the scenario loader: any bytes are loaded or refused with an error, never a panic,
//! never unbounded memory. Small valid scenarios are also built (blocks placed).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(loaded) = dentlab::scenario::parse_scenario(Path::new("fuzz.ron"), text) {
        let blocks: usize = loaded.scenario.grids.iter().map(|g| g.blocks.len()).sum();
        if blocks < 64 {
            let _ = dentlab::scenario::build_simulation(&loaded, None);
        }
    }
});
