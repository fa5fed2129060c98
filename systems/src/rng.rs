//! Portable seeded randomness: one PCG stream per event.
//!
//! Each event's stream is derived from the scenario seed and the event's identity (what kind
//! of event, tick, grid, position, size) by hashing, so a draw never depends on how many
//! draws other events made, on iteration order, thread count or frame rate. Only raw
//! `next_u32`/`next_u64` are used and converted by hand, so the numbers do not change if
//! `rand`'s distribution code does.

use glam::{IVec4, Vec3, Vec4};
use rand_core::Rng;
use rand_pcg::Pcg64Mcg;
use xxhash_rust::xxh3::xxh3_128_with_seed;

/// The most identity words a stream takes (more are ignored).
pub const MAX_IDENTITY_WORDS: usize = 8;

/// The kinds of event that draw random numbers; part of every stream's identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum StreamKind {
    /// The random pass after a destruction pattern.
    DestructionRandomPass = 1,
}

/// A random stream for one event.
pub struct EventRng(Pcg64Mcg);

impl EventRng {
    /// The stream of event `identity` (any words that name the event uniquely) of `kind`:
    /// PCG-64 (MCG variant) whose 128-bit state is the xxh3-128 hash of (seed, kind,
    /// identity) in little-endian bytes: each event has its own stream.
    pub fn new(seed: u64, kind: StreamKind, identity: &[i64]) -> Self {
        let mut bytes = [0u8; 12 + 8 * MAX_IDENTITY_WORDS];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        bytes[8..12].copy_from_slice(&(kind as u32).to_le_bytes());
        let words = identity.len().min(MAX_IDENTITY_WORDS);
        for (i, w) in identity[..words].iter().enumerate() {
            bytes[12 + 8 * i..20 + 8 * i].copy_from_slice(&w.to_le_bytes());
        }
        let used = &bytes[..12 + 8 * words];
        Self(Pcg64Mcg::new(xxh3_128_with_seed(used, 0x5eed)))
    }

    /// A direction uniform on the unit sphere (Marsaglia 1972: only `+ − × sqrt`) and a
    /// uniform `u` in `[0, 1)` with 16 bits of resolution, from about 1.27 64-bit draws: the
    /// low 24 bits and the next 24 give a point of the square `(-1, 1)²`, redrawn until it
    /// lies inside the unit disc, and the top 16 bits give `u`.
    #[inline]
    pub fn direction_and_unit(&mut self) -> (Vec3, f32) {
        let coord = |bits: u64| (bits as u32 & 0xff_ffff) as f32 * STEP + (0.5 * STEP - 1.0);
        loop {
            let r = self.0.next_u64();
            let (a, b) = (coord(r), coord(r >> 24));
            let s = a * a + b * b;
            if s < 1.0 {
                let k = 2.0 * (1.0 - s).sqrt();
                let u = (r >> 48) as u32 as f32 * (1.0 / 65_536.0);
                return (Vec3::new(a * k, b * k, 1.0 - 2.0 * s), u);
            }
        }
    }

    /// A direction uniform on the unit sphere.
    #[inline]
    pub fn unit_vector(&mut self) -> Vec3 {
        self.direction_and_unit().0
    }

    /// The draws that the next `n` calls of [`Self::direction_and_unit`] would keep (those
    /// whose point lies in the disc), in order, into `out`, followed by at least four more
    /// entries of padding; [`directions4`] turns them into the same results. The acceptance
    /// test is the scalar one, lane for lane. It may draw up to three more numbers from the
    /// stream than `n` calls would, so use it for an event's last draws only (the random pass
    /// is).
    pub fn accepted_draws(&mut self, n: usize, out: &mut Vec<u64>) {
        out.clear();
        out.resize(n + 8, 0);
        let mut kept = 0;
        while kept < n {
            let r: [u64; 4] = core::array::from_fn(|_| self.0.next_u64());
            let (a, b) = coords4(r);
            let inside = (a * a + b * b).cmplt(Vec4::ONE).bitmask();
            for (i, &ri) in r.iter().enumerate() {
                out[kept] = ri;
                kept += (inside >> i) as usize & 1;
            }
        }
    }
}

/// [`EventRng::direction_and_unit`]'s result for each of four kept draws: the planes of the
/// directions' x, y and z, and `u`.
#[inline(always)]
pub fn directions4(r: [u64; 4]) -> [Vec4; 4] {
    let (a, b) = coords4(r);
    let s = a * a + b * b;
    let k = Vec4::splat(2.0) * (Vec4::ONE - s).sqrt();
    let top = IVec4::from_array(r.map(|r| (r >> 48) as i32)).as_vec4();
    [a * k, b * k, Vec4::ONE - Vec4::splat(2.0) * s, top * (1.0 / 65_536.0)]
}

/// Spacing of the 24-bit coordinates of a Marsaglia point: `2 / 2²⁴`.
const STEP: f32 = 2.0 / (1u32 << 24) as f32;

/// The Marsaglia point of each of four draws: bits 0–23 and 24–47 as coordinates in `(-1, 1)`.
#[inline(always)]
fn coords4(r: [u64; 4]) -> (Vec4, Vec4) {
    let bits = |shift: u32| {
        IVec4::from_array(r.map(|r| ((r >> shift) as u32 & 0xff_ffff) as i32)).as_vec4()
    };
    let c = |v: Vec4| v * STEP + Vec4::splat(0.5 * STEP - 1.0);
    (c(bits(0)), c(bits(24)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct_per_event() {
        let draw = |seed, id: &[i64]| {
            let mut r = EventRng::new(seed, StreamKind::DestructionRandomPass, id);
            (0..4).map(|_| r.direction_and_unit().1.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7, &[1, 2, 3]), draw(7, &[1, 2, 3]));
        assert_ne!(draw(7, &[1, 2, 3]), draw(7, &[1, 2, 4]));
        assert_ne!(draw(7, &[1, 2, 3]), draw(8, &[1, 2, 3]));
    }

    const GOLDEN: [u32; 8] = [
        0x3c84_9748,
        0xbf4e_d56e,
        0xbf16_cb1c,
        0x3e99_0800,
        0x3f3a_6100,
        0xbf1f_6645,
        0x3e92_d7c6,
        0x3d2a_7000,
    ];

    #[test]
    fn the_stream_of_an_event_is_pinned() {
        // Golden values of what the random pass draws: a change here changes every replay.
        let mut r = EventRng::new(42, StreamKind::DestructionRandomPass, &[0, 0, 0, 0, 0, 10]);
        let got: Vec<u32> = (0..2)
            .flat_map(|_| {
                let (d, u) = r.direction_and_unit();
                [d.x, d.y, d.z, u].map(f32::to_bits)
            })
            .collect();
        assert_eq!(got, GOLDEN, "got {got:#x?}");
    }

    #[test]
    fn the_batched_draws_are_the_scalar_draws() {
        for (seed, n) in [(1, 0), (2, 1), (3, 5), (4, 64), (5, 125), (6, 1000)] {
            let id = [seed as i64, n as i64];
            let mut one = EventRng::new(seed, StreamKind::DestructionRandomPass, &id);
            let mut many = EventRng::new(seed, StreamKind::DestructionRandomPass, &id);
            let mut kept = Vec::new();
            many.accepted_draws(n, &mut kept);
            assert!(kept.len() >= n + 4);
            for i in 0..n {
                let (d, u) = one.direction_and_unit();
                let [x, y, z, w] = directions4(kept[i..i + 4].try_into().unwrap());
                let got = [x.x, y.x, z.x, w.x];
                assert_eq!(
                    [d.x, d.y, d.z, u].map(f32::to_bits),
                    got.map(f32::to_bits),
                    "seed {seed}, draw {i} of {n}"
                );
            }
        }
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
