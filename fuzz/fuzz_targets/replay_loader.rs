//! Fuzzes the replay (and journal) loader: any bytes are loaded or refused with an error —
//! never a panic, never unbounded memory. Replays that load are checked (their ticks run),
//! so a recorded input that hangs or bloats a tick is in reach too.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The loader reads files: one scratch file per fuzzing process.
fn scratch() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| std::env::temp_dir().join(format!("dentlab-fuzz-{}.replay", std::process::id())))
}

fuzz_target!(|data: &[u8]| {
    let path = scratch();
    if std::fs::write(path, data).is_err() {
        return;
    }
    if let Ok(replay) = dentlab::replay::load_replay(path)
        && replay.ticks.len() <= 64
    {
        let _ = dentlab::replay::check_replay(&replay);
    }
});
