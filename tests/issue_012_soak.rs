//! Issue 12, soak under load, in 100 ticks. `benches/soak.rs` runs the soak (the
//! 100,000-block ship, 10,000 rounds in flight, 100 blasts a tick, 10,000 ticks) in release;
//! a debug test build is far too slow for that ship, so this runs the same load shape on a
//! smaller one (20 × 20 × 10 m, 4,000 blocks) with 1,000 rounds in flight and the full 100
//! deformation-only blasts (r ≤ 10 m) every tick. After every tick no bone may be NaN or
//! longer than `MaxBoneOffset`, and no cell inverted (spec §2, over every stored bone); and
//! on a few ticks the no-inversion pass as it was before (every lattice point of every
//! touched box as a seed) must give the same bones as the current one.

mod soak_support;

use glam::IVec3;
use soak_support::{SoakParams, run_soak};

#[test]
fn a_hundred_ticks_under_rounds_and_blasts_keep_every_bone_sound() {
    let p = SoakParams {
        ship: IVec3::new(20, 20, 10),
        rounds: 1_000,
        ticks: 100,
        compare_every: Some(25),
        ..SoakParams::FULL
    };
    let r = run_soak(p, |_, _| {});
    assert_eq!(r.violation, None, "{}", r.describe());
    assert_eq!(r.ticks, 100);
    assert_eq!(r.blasts, 100 * 100);
    assert!(r.hits > 1_000, "the rounds reach the ship and are refired: {}", r.describe());
    assert!(r.pairs_fixed > 0, "the blasts gave the no-inversion pass work: {}", r.describe());
    assert!(r.largest_offset_m > 0.1, "{}", r.describe());
    // On every 25th tick the pass as it was before issue 12 gave the same bones.
    assert_eq!(r.compared, 4);
}
