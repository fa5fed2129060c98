//! Portable seeded randomness: one PCG stream per event.
//!
//! Each event's stream is derived from the scenario seed and the event's identity (what kind
//! of event, tick, grid, position, size) by hashing, so a draw never depends on how many
//! draws other events made, on iteration order, thread count or frame rate. Only
//! `next_u32` is used and converted by hand, so the numbers do not change if `rand`'s
//! distribution code does.

use dentlab_components::StateHasher;
use glam::Vec3;
use rand_core::Rng;
use rand_pcg::Pcg32;

/// The kinds of event that draw random numbers; part of every stream's identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum StreamKind {
    /// The random pass after a destruction pattern.
    DestructionRandomPass = 1,
}

/// A random stream for one event.
pub struct EventRng(Pcg32);

impl EventRng {
    /// The stream of event `identity` (any words that name the event uniquely) of `kind`.
    pub fn new(seed: u64, kind: StreamKind, identity: &[i64]) -> Self {
        let word = |salt: u32| {
            let mut h = StateHasher::new();
            h.u32(salt);
            h.u64(seed);
            h.u32(kind as u32);
            for &w in identity {
                h.u64(w as u64);
            }
            h.finish()
        };
        Self(Pcg32::new(word(0x5eed), word(0x57e4)))
    }

    /// Uniform in `[0, 1)` with 24 bits of resolution.
    #[inline]
    pub fn unit(&mut self) -> f32 {
        (self.0.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform in `[lo, hi)`.
    #[inline]
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// A direction uniform on the unit sphere, by rejection from the cube (only `+ − × ÷ sqrt`).
    #[inline]
    pub fn unit_vector(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.unit() * 2.0 - 1.0,
                self.unit() * 2.0 - 1.0,
                self.unit() * 2.0 - 1.0,
            );
            let l2 = v.length_squared();
            if l2 > 1e-6 && l2 <= 1.0 {
                return v / l2.sqrt();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct_per_event() {
        let draw = |seed, id: &[i64]| {
            let mut r = EventRng::new(seed, StreamKind::DestructionRandomPass, id);
            (0..4).map(|_| r.unit().to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7, &[1, 2, 3]), draw(7, &[1, 2, 3]));
        assert_ne!(draw(7, &[1, 2, 3]), draw(7, &[1, 2, 4]));
        assert_ne!(draw(7, &[1, 2, 3]), draw(8, &[1, 2, 3]));
    }

    const GOLDEN: [u32; 3] = [0x3d08_2d90, 0x3e0b_1128, 0x3edb_0ef4];

    #[test]
    fn the_stream_of_an_event_is_pinned() {
        // Golden values: a change here silently changes every replay.
        let mut r = EventRng::new(42, StreamKind::DestructionRandomPass, &[0, 0, 0, 0, 0, 10]);
        let got: Vec<u32> = (0..3).map(|_| r.unit().to_bits()).collect();
        assert_eq!(got, GOLDEN, "got {got:#x?}");
    }

    #[test]
    fn unit_vectors_are_unit_and_cover_the_sphere() {
        let mut r = EventRng::new(1, StreamKind::DestructionRandomPass, &[]);
        let mut mean = Vec3::ZERO;
        for _ in 0..20_000 {
            let v = r.unit_vector();
            assert!((v.length() - 1.0).abs() < 1e-5);
            mean += v;
        }
        assert!((mean / 20_000.0).length() < 0.03, "{mean}");
    }
}
