//! Fuzzes the snapshot loader: any bytes are decoded (as a whole file, and as a payload
//! without its header and checksum, so mutations reach the payload's decoder too), checked
//! and restored, or refused with an error — never a panic, never unbounded memory. Worlds
//! that restore and are small run two ticks.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for decoded in [dentlab::snapshot::decode(data), dentlab::snapshot::decode_payload(data)] {
        let Ok(snapshot) = decoded else { continue };
        let Ok(mut sim) = snapshot.restore() else { continue };
        if snapshot.block_count() <= 4_096 {
            sim.step();
            sim.step();
        }
    }
});
