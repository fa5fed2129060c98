//! Fuzzes the keyframe cache loader: any bytes are a cache or refused with an error — never a
//! panic, never unbounded memory. A cache that decodes has its first keyframes restored the
//! way a seek would (snapshot decode and restore), so bytes that pass the cache's own checks
//! reach the snapshot reader too.
#![no_main]

use dentlab::seek::cache::KeyframeCache;
use dentlab::seek::{SnapshotCodec, StateCodec};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(cache) = KeyframeCache::decode(Path::new("fuzz.keyframes"), data) else { return };
    let _ = cache.check_for(Path::new("fuzz.keyframes"), data, 1);
    for k in cache.keyframes.iter().take(2) {
        let _ = SnapshotCodec.restore(&k.bytes);
    }
});
