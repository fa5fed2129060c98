//! An adaptive binary range coder (the LZMA design: 11-bit probabilities, each moved 1/16 of
//! the way toward every bit it codes; integers only, so every machine codes alike) and the
//! binarisations the bone-state message uses on top of it.
//!
//! The stream runs to the end of its message: the encoder ends on the shortest tail that
//! still decodes, and the decoder reads zeros past the end — at most [`MAX_PADDING`] of them,
//! so a cut or foreign message stops as an error after a bounded amount of work.

use super::codec::WireError;

const BITS: u32 = 11;
const ONE: u16 = 1 << BITS;
const MOVE: u32 = 4;
const TOP: u32 = 1 << 24;
/// The most zero bytes a decoder reads past the end of its input.
pub const MAX_PADDING: usize = 8;

/// One adaptive probability (that the next bit is 0, out of 2048).
#[derive(Clone, Copy, Debug)]
pub struct Prob(u16);

impl Default for Prob {
    fn default() -> Self {
        Prob(ONE / 2)
    }
}

/// Writes bits under adaptive probabilities.
#[derive(Debug)]
pub struct RangeEncoder {
    low: u64,
    range: u32,
    cache: u8,
    cache_size: u64,
    first: bool,
    out: Vec<u8>,
}

impl Default for RangeEncoder {
    fn default() -> Self {
        Self { low: 0, range: u32::MAX, cache: 0, cache_size: 1, first: true, out: Vec::new() }
    }
}

impl RangeEncoder {
    fn shift_low(&mut self) {
        if (self.low as u32) < 0xFF00_0000 || (self.low >> 32) != 0 {
            let carry = (self.low >> 32) as u8;
            let mut temp = self.cache;
            loop {
                // The very first byte is always 0: it is not written (the decoder knows it).
                if self.first {
                    self.first = false;
                } else {
                    self.out.push(temp.wrapping_add(carry));
                }
                temp = 0xFF;
                self.cache_size -= 1;
                if self.cache_size == 0 {
                    break;
                }
            }
            self.cache = ((self.low >> 24) & 0xFF) as u8;
        }
        self.cache_size += 1;
        self.low = (self.low & 0x00FF_FFFF) << 8;
    }

    /// Codes `bit` under `p`, then adapts `p`.
    pub fn bit(&mut self, p: &mut Prob, bit: bool) {
        let bound = (self.range >> BITS) * u32::from(p.0);
        if bit {
            self.low += u64::from(bound);
            self.range -= bound;
            p.0 -= p.0 >> MOVE;
        } else {
            self.range = bound;
            p.0 += (ONE - p.0) >> MOVE;
        }
        while self.range < TOP {
            self.range <<= 8;
            self.shift_low();
        }
    }

    /// Codes the low `n` bits of `v`, high bit first, each at probability 1/2.
    pub fn direct(&mut self, v: u32, n: u32) {
        for i in (0..n).rev() {
            let mut p = Prob::default();
            self.bit(&mut p, (v >> i) & 1 == 1);
        }
    }

    /// Ends the stream on the shortest tail that decodes (trailing zero bytes dropped, at most
    /// [`MAX_PADDING`] of them).
    pub fn finish(mut self) -> Vec<u8> {
        // Any value in [low, low + range) decodes alike; take the one with the most trailing
        // zero bytes (range ≥ 2^24 here, so one with its low 24 bits zero is in it).
        self.low = (self.low + 0x00FF_FFFF) & !0x00FF_FFFF;
        for _ in 0..5 {
            self.shift_low();
        }
        // The decoder reads at most MAX_PADDING zeros past the end: drop no more than that
        // (a body of many zero bits ends in a longer run of zero bytes).
        let mut dropped = 0;
        while dropped < MAX_PADDING && self.out.last() == Some(&0) {
            self.out.pop();
            dropped += 1;
        }
        self.out
    }
}

/// Reads what [`RangeEncoder`] wrote.
#[derive(Debug)]
pub struct RangeDecoder<'a> {
    data: &'a [u8],
    pos: usize,
    code: u32,
    range: u32,
    base: usize,
}

impl<'a> RangeDecoder<'a> {
    /// Starts decoding `data` (offsets in errors count from `base`).
    pub fn new(data: &'a [u8], base: usize) -> Result<Self, WireError> {
        let mut d = Self { data, pos: 0, code: 0, range: u32::MAX, base };
        for _ in 0..4 {
            d.code = (d.code << 8) | u32::from(d.next()?);
        }
        Ok(d)
    }

    fn next(&mut self) -> Result<u8, WireError> {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        if self.pos > self.data.len() + MAX_PADDING {
            return Err(WireError::Truncated {
                at: self.base + self.data.len(),
                field: "coded body",
            });
        }
        Ok(b)
    }

    /// Decodes one bit under `p`, then adapts `p`.
    pub fn bit(&mut self, p: &mut Prob) -> Result<bool, WireError> {
        let bound = (self.range >> BITS).wrapping_mul(u32::from(p.0));
        let bit = if self.code < bound {
            self.range = bound;
            p.0 += (ONE - p.0) >> MOVE;
            false
        } else {
            self.code = self.code.wrapping_sub(bound);
            self.range = self.range.wrapping_sub(bound);
            p.0 -= p.0 >> MOVE;
            true
        };
        while self.range < TOP {
            if self.range == 0 {
                return Err(WireError::Invalid {
                    at: self.base + self.pos.min(self.data.len()),
                    field: "coded body",
                    expected: "a range-coded stream".into(),
                });
            }
            self.range <<= 8;
            self.code = (self.code << 8) | u32::from(self.next()?);
        }
        Ok(bit)
    }

    /// Decodes `n` bits at probability 1/2, high bit first.
    pub fn direct(&mut self, n: u32) -> Result<u32, WireError> {
        let mut v = 0u32;
        for _ in 0..n {
            let mut p = Prob::default();
            v = (v << 1) | u32::from(self.bit(&mut p)?);
        }
        Ok(v)
    }

    /// Whether the decoder has read no more than the padding allows (always, once it has
    /// returned without an error).
    pub fn consumed(&self) -> usize {
        self.pos
    }
}

/// An adaptive Exp-Golomb code for unsigned integers up to `u32::MAX`: the bit length of
/// `n + 1` in unary, then its bits below the top one, every bit under its own probability.
#[derive(Clone, Debug)]
pub struct UnsignedModel {
    prefix: [Prob; 33],
    suffix: Vec<[Prob; 32]>,
}

impl Default for UnsignedModel {
    fn default() -> Self {
        Self { prefix: [Prob::default(); 33], suffix: vec![[Prob::default(); 32]; 33] }
    }
}

impl UnsignedModel {
    /// Codes `n`.
    pub fn put(&mut self, e: &mut RangeEncoder, n: u32) {
        let v = u64::from(n) + 1;
        let k = 63 - v.leading_zeros();
        for i in 0..k as usize {
            e.bit(&mut self.prefix[i], true);
        }
        if (k as usize) < 32 {
            e.bit(&mut self.prefix[k as usize], false);
        }
        for i in (0..k).rev() {
            e.bit(&mut self.suffix[k as usize][i as usize], (v >> i) & 1 == 1);
        }
    }

    /// Decodes a value coded by [`Self::put`].
    pub fn get(&mut self, d: &mut RangeDecoder<'_>) -> Result<u32, WireError> {
        let mut k = 0usize;
        while k < 32 && d.bit(&mut self.prefix[k])? {
            k += 1;
        }
        let mut v: u64 = 1;
        for i in (0..k).rev() {
            v = (v << 1) | u64::from(d.bit(&mut self.suffix[k][i])?);
        }
        Ok((v - 1).min(u64::from(u32::MAX)) as u32)
    }
}

/// A signed integer: zero or not, the sign, then `|v| − 1` as an [`UnsignedModel`].
#[derive(Clone, Debug, Default)]
pub struct SignedModel {
    zero: Prob,
    sign: Prob,
    magnitude: UnsignedModel,
}

impl SignedModel {
    /// Codes `v` (|v| below 2^32).
    pub fn put(&mut self, e: &mut RangeEncoder, v: i64) {
        e.bit(&mut self.zero, v != 0);
        if v != 0 {
            e.bit(&mut self.sign, v < 0);
            self.magnitude.put(e, (v.unsigned_abs() - 1).min(u64::from(u32::MAX)) as u32);
        }
    }

    /// Decodes a value coded by [`Self::put`].
    pub fn get(&mut self, d: &mut RangeDecoder<'_>) -> Result<i64, WireError> {
        if !d.bit(&mut self.zero)? {
            return Ok(0);
        }
        let neg = d.bit(&mut self.sign)?;
        let m = i64::from(self.magnitude.get(d)?) + 1;
        Ok(if neg { -m } else { m })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_and_integers_decode_to_what_was_coded() {
        let mut e = RangeEncoder::default();
        let (mut u, mut s) = (UnsignedModel::default(), SignedModel::default());
        let mut p = Prob::default();
        let values: Vec<i64> = (-300..300).chain([i64::from(i32::MAX), -(1 << 31)]).collect();
        for (i, v) in values.iter().enumerate() {
            e.bit(&mut p, i % 3 == 0);
            u.put(&mut e, v.unsigned_abs() as u32);
            s.put(&mut e, *v);
        }
        e.direct(0xABCD, 16);
        let bytes = e.finish();
        let mut d = RangeDecoder::new(&bytes, 0).unwrap();
        let (mut u, mut s) = (UnsignedModel::default(), SignedModel::default());
        let mut p = Prob::default();
        for (i, v) in values.iter().enumerate() {
            assert_eq!(d.bit(&mut p).unwrap(), i % 3 == 0);
            assert_eq!(u64::from(u.get(&mut d).unwrap()), v.unsigned_abs());
            assert_eq!(s.get(&mut d).unwrap(), *v);
        }
        assert_eq!(d.direct(16).unwrap(), 0xABCD);
    }

    #[test]
    fn a_run_of_likely_bits_costs_a_fraction_of_a_bit_each() {
        let mut e = RangeEncoder::default();
        let mut p = Prob::default();
        for _ in 0..8000 {
            e.bit(&mut p, false);
        }
        let n = e.finish().len();
        // 8000 bits of a skewed source: far below 1000 bytes (the adaptive floor is about
        // 0.03 bits a bit).
        assert!(n < 60, "{n} bytes");
    }

    #[test]
    fn an_empty_stream_is_empty_and_reading_far_past_the_end_is_an_error() {
        assert!(RangeEncoder::default().finish().is_empty());
        let mut d = RangeDecoder::new(&[], 0).unwrap();
        let mut p = Prob::default();
        let mut err = false;
        for _ in 0..10_000 {
            if d.bit(&mut p).is_err() {
                err = true;
                break;
            }
        }
        assert!(err, "past the padding the decoder stops");
    }
}
