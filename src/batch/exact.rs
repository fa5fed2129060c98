//! Sums of `f32` values kept exactly, so that they do not depend on the order they were added
//! in: a sweep's statistics are the same whatever the number of threads that ran its seeds and
//! whatever the shards its seeds were split into (`dentlab merge` adds the shards' sums).
//!
//! A floating-point sum depends on its order (`(a + b) + c` need not be `a + (b + c)`); these
//! are fixed-point integers wide enough for every finite `f32` (and every square of one), so
//! adding is exact and therefore associative. Only the final conversion to `f64` rounds (to
//! nearest).

use std::fmt;

/// A fixed-point number: a two's-complement integer of `LIMBS` 64-bit limbs (least
/// significant first) in units of 2^−`LOW`. A value that stopped being finite is kept as
/// such ([`Self::is_finite`]).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Fixed<const LIMBS: usize, const LOW: u32> {
    limbs: [u64; LIMBS],
    finite: bool,
}

/// A sum of up to 2²⁰ `f32` values, exactly: units of 2⁻¹⁴⁹ (the smallest `f32`), 320 bits
/// (every `f32` is below 2¹²⁸).
pub type SumF32 = Fixed<5, 149>;

/// A sum of up to 2²⁰ squares of `f32` values (three a run, one per axis), exactly: units of
/// 2⁻²⁹⁸ (the smallest square), 640 bits.
pub type SumSquaresF32 = Fixed<10, 298>;

/// At most this many bits of magnitude a value read from a file may have (its sums with
/// others are checked: [`Fixed::checked_add`]).
const fn max_bits(limbs: usize) -> u32 {
    (limbs as u32) * 64 - 2
}

impl<const LIMBS: usize, const LOW: u32> Default for Fixed<LIMBS, LOW> {
    fn default() -> Self {
        Self::ZERO
    }
}

impl<const LIMBS: usize, const LOW: u32> Fixed<LIMBS, LOW> {
    /// Zero.
    pub const ZERO: Self = Self { limbs: [0; LIMBS], finite: true };

    /// Whether every value added was finite.
    pub fn is_finite(&self) -> bool {
        self.finite
    }

    fn is_negative(&self) -> bool {
        self.limbs[LIMBS - 1] >> 63 == 1
    }

    fn negated(mut limbs: [u64; LIMBS]) -> [u64; LIMBS] {
        let mut carry = true;
        for l in &mut limbs {
            let (v, c) = (!*l).overflowing_add(u64::from(carry));
            *l = v;
            carry = c;
        }
        limbs
    }

    fn add_limbs(a: &[u64; LIMBS], b: &[u64; LIMBS]) -> [u64; LIMBS] {
        let mut out = [0u64; LIMBS];
        let mut carry = false;
        for i in 0..LIMBS {
            let (v, c1) = a[i].overflowing_add(b[i]);
            let (v, c2) = v.overflowing_add(u64::from(carry));
            out[i] = v;
            carry = c1 || c2;
        }
        out
    }

    /// Adds `m · 2^(e)` where `m · 2^e` lies on this type's grid and within its range (the
    /// callers guarantee it: `f32` values and their squares). Only the limbs it touches and
    /// a carry or borrow past them change.
    fn add_scaled(&mut self, negative: bool, m: u64, e: i32) {
        if m == 0 {
            return;
        }
        // Bits below 2^−LOW are zero for the values callers give: drop them exactly.
        let shift = e + LOW as i32;
        let (m, shift) = if shift < 0 {
            debug_assert!(m.trailing_zeros() >= shift.unsigned_abs(), "off the grid");
            (m >> shift.unsigned_abs(), 0u32)
        } else {
            (m, shift as u32)
        };
        let (i, o) = ((shift / 64) as usize, shift % 64);
        if i >= LIMBS {
            return;
        }
        let parts = [m << o, if o == 0 { 0 } else { m >> (64 - o) }];
        let mut carry = false;
        let mut j = i;
        while j < LIMBS && (j < i + 2 || carry) {
            let part = if j < i + 2 { parts[j - i] } else { 0 };
            let (v, c1, c2) = if negative {
                let (v, c1) = self.limbs[j].overflowing_sub(part);
                let (v, c2) = v.overflowing_sub(u64::from(carry));
                (v, c1, c2)
            } else {
                let (v, c1) = self.limbs[j].overflowing_add(part);
                let (v, c2) = v.overflowing_add(u64::from(carry));
                (v, c1, c2)
            };
            self.limbs[j] = v;
            carry = c1 || c2;
            j += 1;
        }
    }

    /// Adds `x` exactly. `x` must be an `f32`, or for [`SumSquaresF32`] the product of two
    /// (exact in `f64`); anything not finite makes the sum not finite.
    fn add_f64_exact(&mut self, x: f64) {
        if !x.is_finite() {
            self.finite = false;
            return;
        }
        let bits = x.to_bits();
        let negative = bits >> 63 == 1;
        let exp = ((bits >> 52) & 0x7ff) as i32;
        let frac = bits & ((1u64 << 52) - 1);
        let (m, e) = if exp == 0 { (frac, -1074) } else { (frac | (1 << 52), exp - 1075) };
        self.add_scaled(negative, m, e);
    }

    /// Adds two sums, or `None` if the result would not fit (only sums read from a file can
    /// get there: values from runs stay far inside).
    pub fn checked_add(&self, other: &Self) -> Option<Self> {
        let limbs = Self::add_limbs(&self.limbs, &other.limbs);
        let out = Self { limbs, finite: self.finite && other.finite };
        // Two's-complement overflow: both operands of one sign, the result of the other.
        let (a, b, r) = (self.is_negative(), other.is_negative(), out.is_negative());
        if a == b && r != a {
            return None;
        }
        // Keep the headroom that [`Self::parse`] keeps for each value.
        (out.magnitude_bits() <= max_bits(LIMBS)).then_some(out)
    }

    fn magnitude(&self) -> [u64; LIMBS] {
        if self.is_negative() { Self::negated(self.limbs) } else { self.limbs }
    }

    fn magnitude_bits(&self) -> u32 {
        let m = self.magnitude();
        match m.iter().rposition(|&l| l != 0) {
            None => 0,
            Some(j) => 64 * j as u32 + (64 - m[j].leading_zeros()),
        }
    }

    /// The sum rounded to the nearest `f64` (ties to even); NaN if a value added was not
    /// finite.
    pub fn to_f64(&self) -> f64 {
        if !self.finite {
            return f64::NAN;
        }
        let m = self.magnitude();
        let bits = self.magnitude_bits();
        if bits == 0 {
            return 0.0;
        }
        // The top 64 bits of the magnitude, with a sticky bit for everything below them:
        // converting that to `f64` rounds as the whole number would (64 ≥ 53 + 2 bits).
        let low = bits.saturating_sub(64);
        let (i, o) = ((low / 64) as usize, low % 64);
        let mut top = m[i] >> o;
        if o != 0 && i + 1 < LIMBS {
            top |= m[i + 1] << (64 - o);
        }
        let below = m[..i].iter().any(|&l| l != 0) || (o != 0 && m[i] & ((1u64 << o) - 1) != 0);
        let top = top | u64::from(below);
        let scale = low as i32 - LOW as i32;
        let v = top as f64 * pow2(scale);
        if self.is_negative() { -v } else { v }
    }

    /// `0x…` (or `-0x…`): the integer in units of 2^−LOW, in hexadecimal; `nan` for a sum
    /// that is not finite.
    pub fn to_hex(&self) -> String {
        if !self.finite {
            return "nan".into();
        }
        let m = self.magnitude();
        let mut s = String::new();
        for l in m.iter().rev() {
            if s.is_empty() {
                if *l != 0 {
                    s = format!("{l:x}");
                }
            } else {
                s.push_str(&format!("{l:016x}"));
            }
        }
        if s.is_empty() {
            s.push('0');
        }
        if self.is_negative() { format!("-0x{s}") } else { format!("0x{s}") }
    }

    /// Reads [`Self::to_hex`]'s form back.
    ///
    /// # Errors
    /// Not that form, or a magnitude over the range kept for sums of values from files.
    pub fn parse(text: &str) -> Result<Self, String> {
        if text == "nan" {
            return Ok(Self { limbs: [0; LIMBS], finite: false });
        }
        let (negative, digits) = match text.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, text),
        };
        let bad = || format!("{text:?} is not a sum: expected 0x… or -0x… in hexadecimal");
        let digits = digits.strip_prefix("0x").ok_or_else(bad)?;
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad());
        }
        let digits = digits.trim_start_matches('0');
        let too_large = || format!("{text:?} is over the range of a sum");
        if digits.len() > LIMBS * 16 {
            return Err(too_large());
        }
        let mut limbs = [0u64; LIMBS];
        for (i, chunk) in digits.as_bytes().rchunks(16).enumerate() {
            let chunk = std::str::from_utf8(chunk).map_err(|_| bad())?;
            limbs[i] = u64::from_str_radix(chunk, 16).map_err(|_| bad())?;
        }
        let value = Self { limbs, finite: true };
        if value.magnitude_bits() > max_bits(LIMBS) {
            return Err(too_large());
        }
        Ok(if negative { Self { limbs: Self::negated(limbs), finite: true } } else { value })
    }
}

impl SumF32 {
    /// Adds `v` exactly.
    pub fn add_f32(&mut self, v: f32) {
        self.add_f64_exact(f64::from(v));
    }
}

impl SumSquaresF32 {
    /// Adds `v²` exactly.
    pub fn add_square(&mut self, v: f32) {
        let v = f64::from(v);
        // 24 × 24 bits: exact in an f64's 53.
        self.add_f64_exact(v * v);
    }
}

/// 2^k for k in −1022..=1023 (a normal `f64`, built from its bits: exact).
fn pow2(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

impl<const LIMBS: usize, const LOW: u32> fmt::Debug for Fixed<LIMBS, LOW> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.to_hex(), self.to_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_are_exact_so_their_order_does_not_matter() {
        // In f32/f64 arithmetic (1e8 + 1) − 1e8 loses the 1; the exact sum keeps it.
        let (big, one) = (1e8f32, 1.0f32);
        let mut a = SumF32::ZERO;
        for v in [big, one, -big] {
            a.add_f32(v);
        }
        assert_eq!(a.to_f64(), 1.0);
        let mut b = SumF32::ZERO;
        for v in [-big, big, one] {
            b.add_f32(v);
        }
        assert_eq!(a, b);
    }

    #[test]
    fn any_order_gives_the_same_bits_and_the_exact_value() {
        // f32(0.1) is 13421773 · 2⁻²⁷; ten of them are 134217730 · 2⁻²⁷ exactly
        // (= 1.00000001490116119384765625, an f64: 28 bits), whatever the order or grouping.
        let v = 0.1f32;
        let mut forward = SumF32::ZERO;
        (0..10).for_each(|_| forward.add_f32(v));
        assert_eq!(forward.to_f64(), 1.000_000_014_901_161_2);
        // Grouped as three shards would: 4 + 3 + 3.
        let part = |n: usize| {
            let mut s = SumF32::ZERO;
            (0..n).for_each(|_| s.add_f32(v));
            s
        };
        let grouped = part(4).checked_add(&part(3)).unwrap().checked_add(&part(3)).unwrap();
        assert_eq!(grouped, forward);
        // Mixed magnitudes and signs, forwards and backwards.
        let values = [3.5e-20f32, -1.25e7, 0.3, 1.25e7, -7.0e-3, 2.0e30, -2.0e30, 1.0e-38];
        let (mut a, mut b) = (SumF32::ZERO, SumF32::ZERO);
        values.iter().for_each(|&x| a.add_f32(x));
        values.iter().rev().for_each(|&x| b.add_f32(x));
        assert_eq!(a, b);
        let (mut qa, mut qb) = (SumSquaresF32::ZERO, SumSquaresF32::ZERO);
        values.iter().for_each(|&x| qa.add_square(x));
        values.iter().rev().for_each(|&x| qb.add_square(x));
        assert_eq!(qa, qb);
    }

    #[test]
    fn the_extremes_of_f32_are_kept() {
        // The smallest subnormal f32 is 2⁻¹⁴⁹: one unit; f32::MAX is (2 − 2⁻²³) · 2¹²⁷.
        let tiny = f32::from_bits(1);
        let mut s = SumF32::ZERO;
        s.add_f32(tiny);
        assert_eq!(s.to_hex(), "0x1");
        s.add_f32(f32::MAX);
        s.add_f32(-f32::MAX);
        assert_eq!(s.to_hex(), "0x1");
        assert_eq!(s.to_f64(), f64::from(tiny));
        let mut q = SumSquaresF32::ZERO;
        q.add_square(tiny);
        assert_eq!(q.to_hex(), "0x1");
        q.add_square(f32::MAX);
        assert_eq!(q.to_f64(), f64::from(f32::MAX) * f64::from(f32::MAX));
    }

    #[test]
    fn conversion_rounds_to_nearest() {
        // 1 + 2⁻⁶⁰ is not an f64: it rounds to 1; −0.5 − 0.25 = −0.75 exactly.
        let mut s = SumF32::ZERO;
        s.add_f32(1.0);
        // 2⁻⁶⁰: exponent field 127 − 60 = 67, 67 << 23 = 0x2180_0000.
        s.add_f32(f32::from_bits(0x2180_0000));
        assert_eq!(s.to_f64(), 1.0);
        let mut n = SumF32::ZERO;
        n.add_f32(-0.5);
        n.add_f32(-0.25);
        assert_eq!(n.to_f64(), -0.75);
        assert_eq!(n.to_hex(), SumF32::parse(&n.to_hex()).unwrap().to_hex());
    }

    #[test]
    fn hex_reads_back_and_bad_text_is_refused() {
        let mut s = SumF32::ZERO;
        s.add_f32(-3.5);
        let back = SumF32::parse(&s.to_hex()).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.to_f64(), -3.5);
        assert_eq!(SumF32::parse("0x0").unwrap(), SumF32::ZERO);
        assert!(!SumF32::parse("nan").unwrap().is_finite());
        for bad in ["", "12", "0x", "0xg", "--0x1", "0x-1"] {
            assert!(SumF32::parse(bad).is_err(), "{bad:?}");
        }
        // 5 limbs keep 318 bits of magnitude: 2³¹⁸ (1 followed by 318 zero bits) is refused.
        let over = format!("0x4{}", "0".repeat(79));
        assert!(SumF32::parse(&over).unwrap_err().contains("over the range"));
        let largest = format!("0x3{}", "f".repeat(79));
        let v = SumF32::parse(&largest).unwrap();
        assert!(v.checked_add(&v).is_none(), "the sum of two would pass the range");
    }

    #[test]
    fn a_value_that_is_not_finite_makes_the_sum_not_finite() {
        let mut s = SumF32::ZERO;
        s.add_f32(1.0);
        s.add_f32(f32::NAN);
        assert!(s.to_f64().is_nan());
        assert_eq!(s.to_hex(), "nan");
    }
}
