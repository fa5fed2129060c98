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
use wide::{f32x8, i32x8};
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
    /// whose point lies in the disc), in order, into `out`; [`AcceptedDraws::lanes8`] and
    /// [`directions8`] turn them into the same results. The acceptance test is the scalar
    /// one, lane for lane. It may draw up to three more numbers from the stream than `n`
    /// calls would, so use it for an event's last draws only (the random pass is).
    ///
    /// # Panics
    /// When `n` is over [`AcceptedDraws::MAX`].
    pub fn accepted_draws(&mut self, n: usize, out: &mut AcceptedDraws) {
        assert!(n <= AcceptedDraws::MAX, "{n} draws, more than AcceptedDraws::MAX");
        let kept_draws = &mut *out.draws;
        let mut kept = AcceptedDraws::PAD;
        while kept < AcceptedDraws::PAD + n {
            let r: [u64; 4] = core::array::from_fn(|_| self.0.next_u64());
            let (a, b) = coords4(r);
            let inside = (a * a + b * b).cmplt(Vec4::ONE).bitmask();
            for (i, &ri) in r.iter().enumerate() {
                // Every draw is stored where the next kept one goes and stays only if it is
                // kept (no branch). The index never reaches the end (PAD + MAX + 3 < SLOTS):
                // the mask only lets the compiler drop its bounds check.
                kept_draws[kept & (AcceptedDraws::SLOTS - 1)] = ri;
                kept += (inside >> i) as usize & 1;
            }
        }
    }
}

/// The raw 64-bit draws that [`EventRng::accepted_draws`] accepted (those whose Marsaglia point
/// lies in the unit disc), in order, at [`AcceptedDraws::PAD`] entries from the start of a
/// fixed buffer. Entries around them (padding) hold draws of earlier events, rejected draws
/// or zeros: whoever reads them must not use them.
#[derive(Clone, Debug)]
pub struct AcceptedDraws {
    draws: Box<[u64; AcceptedDraws::SLOTS]>,
}

impl Default for AcceptedDraws {
    fn default() -> Self {
        AcceptedDraws { draws: Box::new([0; AcceptedDraws::SLOTS]) }
    }
}

impl AcceptedDraws {
    /// Entries before the draws that [`Self::lanes8`] may read.
    pub const PAD: usize = 8;
    /// The most draws one call keeps: a 2.5 m block's 5 × 5 × 5 bones fit.
    pub const MAX: usize = 128;
    /// Entries in the buffer, a power of two.
    const SLOTS: usize = 256;

    /// Accepted draws `j..j + 8` (`−PAD ≤ j ≤ n + PAD` for `n` kept; entries outside the draws
    /// are padding) as their low and high 32 bits.
    #[inline(always)]
    pub fn lanes8(&self, j: isize) -> (i32x8, i32x8) {
        let at = ((j + Self::PAD as isize) as usize).min(Self::SLOTS - 8);
        let d: [u64; 8] = self.draws[at..at + 8].try_into().expect("8 draws");
        (i32x8::new(d.map(|x| x as i32)), i32x8::new(d.map(|x| (x >> 32) as i32)))
    }
}

const _: () = assert!(
    AcceptedDraws::PAD + AcceptedDraws::MAX + 2 * AcceptedDraws::PAD < AcceptedDraws::SLOTS
);

/// [`EventRng::direction_and_unit`]'s result for each of eight accepted draws (their low and
/// high halves, see [`AcceptedDraws::lanes8`]): the planes of the directions' x, y and z, and
/// `u`, bit for bit. Lanes of padding hold garbage, possibly NaN.
#[inline(always)]
pub fn directions8((lo, hi): (i32x8, i32x8)) -> [f32x8; 4] {
    let m24 = i32x8::splat(0xff_ffff);
    let a_bits = lo & m24;
    let b_bits = ((lo >> 24) & i32x8::splat(0xff)) | ((hi & i32x8::splat(0xffff)) << 8);
    let u_bits = (hi >> 16) & i32x8::splat(0xffff);
    let c = |v: i32x8| f32x8::from_i32x8(v) * STEP + f32x8::splat(0.5 * STEP - 1.0);
    let (a, b) = (c(a_bits), c(b_bits));
    let s = a * a + b * b;
    let k = f32x8::splat(2.0) * (f32x8::ONE - s).sqrt();
    let u = f32x8::from_i32x8(u_bits) * (1.0 / 65_536.0);
    [a * k, b * k, f32x8::ONE - f32x8::splat(2.0) * s, u]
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
        // One buffer for all: the longest first, so that the shorter ones see its draws in
        // their padding.
        let mut kept = AcceptedDraws::default();
        for (seed, n) in [(6, AcceptedDraws::MAX), (1, 0), (2, 1), (3, 5), (4, 64), (5, 125)] {
            let id = [seed as i64, n as i64];
            let mut one = EventRng::new(seed, StreamKind::DestructionRandomPass, &id);
            let mut many = EventRng::new(seed, StreamKind::DestructionRandomPass, &id);
            many.accepted_draws(n, &mut kept);
            let scalar: Vec<[u32; 4]> = (0..n)
                .map(|_| {
                    let (d, u) = one.direction_and_unit();
                    [d.x, d.y, d.z, u].map(f32::to_bits)
                })
                .collect();
            // Every start the random pass may read from, padding before and after included.
            for j in -(AcceptedDraws::PAD as isize)..=(n + AcceptedDraws::PAD) as isize {
                let planes = directions8(kept.lanes8(j)).map(|p| p.to_array());
                for lane in 0..8 {
                    let i = j + lane as isize;
                    if (0..n as isize).contains(&i) {
                        let got = planes.map(|p| p[lane].to_bits());
                        assert_eq!(scalar[i as usize], got, "seed {seed}, draw {i} of {n}");
                    }
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "more than AcceptedDraws::MAX")]
    fn more_batched_draws_than_the_buffer_holds_are_refused() {
        let mut rng = EventRng::new(1, StreamKind::DestructionRandomPass, &[]);
        rng.accepted_draws(AcceptedDraws::MAX + 1, &mut AcceptedDraws::default());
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
