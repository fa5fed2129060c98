//! Fuzzes the keyframe cache loader: any bytes are a cache or refused with an error — never a
//! panic, never unbounded memory. Each input is tried as it is and re-sealed (its last eight
//! bytes replaced by the checksum of the rest), so mutations reach the fields behind the
//! checksum too. A cache that decodes has its first keyframes restored the way a seek would
//! (a whole snapshot decoded, the deltas after it applied, the state restored), so bytes that
//! pass the cache's own checks reach the snapshot and delta readers.
#![no_main]

use dentlab::seek::cache::KeyframeCache;
use dentlab::snapshot::{apply_delta, decode, is_delta};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fn try_cache(bytes: &[u8]) {
    let path = Path::new("fuzz.keyframes");
    let Ok(cache) = KeyframeCache::decode(path, bytes) else { return };
    let _ = cache.check_for(path, bytes, 1);
    let mut state = None;
    for k in cache.keyframes.iter().take(3) {
        if !is_delta(&k.bytes) {
            state = decode(&k.bytes).ok();
        } else if let Some(s) = state.as_mut()
            && apply_delta(s, &k.bytes).is_err()
        {
            state = None;
        }
    }
    if let Some(s) = state {
        let _ = s.restore();
    }
}

fuzz_target!(|data: &[u8]| {
    try_cache(data);
    if data.len() >= 8 {
        let mut sealed = data.to_vec();
        let body = data.len() - 8;
        let sum = xxhash_rust::xxh3::xxh3_64(&data[..body]);
        sealed[body..].copy_from_slice(&sum.to_le_bytes());
        try_cache(&sealed);
    }
});
