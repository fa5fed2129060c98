//! Byte-level helpers of the wire formats: LEB128 varints, zigzag integers, little-endian
//! `f32`, and a reader that names the field and byte offset of every error.

/// Why a wire message could not be decoded: the byte offset where decoding stopped, the field
/// it was reading and what was expected. Never a panic.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// The message ends inside a field.
    #[error("byte {at}: {field}: the message ends early")]
    Truncated {
        /// Byte offset of the field.
        at: usize,
        /// The field being read.
        field: &'static str,
    },
    /// A field holds a value the format does not allow.
    #[error("byte {at}: {field}: {expected}")]
    Invalid {
        /// Byte offset of the field.
        at: usize,
        /// The field being read.
        field: &'static str,
        /// What was expected there.
        expected: String,
    },
}

/// An append-only message buffer.
#[derive(Clone, Debug, Default)]
pub struct Writer {
    /// The bytes written so far.
    pub buf: Vec<u8>,
}

impl Writer {
    /// Appends one byte.
    pub fn u8(&mut self, b: u8) {
        self.buf.push(b);
    }

    /// Appends `v` as an unsigned LEB128 varint (7 bits a byte, low bits first).
    pub fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.buf.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.buf.push(v as u8);
    }

    /// Appends `v` zigzag-mapped (0, −1, 1, −2, … → 0, 1, 2, 3, …) as a varint.
    pub fn zigzag(&mut self, v: i64) {
        self.varint(((v << 1) ^ (v >> 63)) as u64);
    }

    /// Appends `v` as 4 little-endian bytes.
    pub fn f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Appends raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }
}

/// Reads a message front to back; every read is bounded by the bytes left.
#[derive(Clone, Debug)]
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Added to offsets in errors (a body decompressed from inside a message).
    base: usize,
}

impl<'a> Reader<'a> {
    /// A reader over `data`; offsets in errors count from `base`.
    pub fn new(data: &'a [u8], base: usize) -> Self {
        Self { data, pos: 0, base }
    }

    /// Byte offset of the next read (with the base).
    pub fn at(&self) -> usize {
        self.base + self.pos
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// An [`WireError::Invalid`] at the current offset.
    pub fn invalid(&self, field: &'static str, expected: impl Into<String>) -> WireError {
        WireError::Invalid { at: self.at(), field, expected: expected.into() }
    }

    /// One byte.
    pub fn u8(&mut self, field: &'static str) -> Result<u8, WireError> {
        let b = *self.data.get(self.pos).ok_or(WireError::Truncated { at: self.at(), field })?;
        self.pos += 1;
        Ok(b)
    }

    /// An unsigned LEB128 varint of at most 10 bytes that fits in `u64`.
    pub fn varint(&mut self, field: &'static str) -> Result<u64, WireError> {
        let start = self.at();
        let mut v: u64 = 0;
        for i in 0..10u32 {
            let b = self.u8(field)?;
            let low = u64::from(b & 0x7f);
            if i == 9 && low > 1 {
                break;
            }
            v |= low << (7 * i);
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(WireError::Invalid { at: start, field, expected: "a varint of at most 64 bits".into() })
    }

    /// A varint of at most `max`.
    pub fn varint_max(&mut self, field: &'static str, max: u64) -> Result<u64, WireError> {
        let at = self.at();
        let v = self.varint(field)?;
        if v > max {
            return Err(WireError::Invalid {
                at,
                field,
                expected: format!("at most {max}, got {v}"),
            });
        }
        Ok(v)
    }

    /// A zigzag-mapped signed varint.
    pub fn zigzag(&mut self, field: &'static str) -> Result<i64, WireError> {
        let u = self.varint(field)?;
        Ok(((u >> 1) as i64) ^ -((u & 1) as i64))
    }

    /// 4 little-endian bytes as an `f32`.
    pub fn f32(&mut self, field: &'static str) -> Result<f32, WireError> {
        let b = self.bytes(4, field)?;
        Ok(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// The next `n` bytes.
    pub fn bytes(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], WireError> {
        if n > self.remaining() {
            return Err(WireError::Truncated { at: self.at(), field });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Everything not read yet.
    pub fn rest(&mut self) -> &'a [u8] {
        let s = &self.data[self.pos..];
        self.pos = self.data.len();
        s
    }

    /// An error unless every byte was read.
    pub fn finish(&self, field: &'static str) -> Result<(), WireError> {
        if self.remaining() == 0 {
            Ok(())
        } else {
            Err(self.invalid(
                field,
                format!("the end of the message, {} byte(s) more", self.remaining()),
            ))
        }
    }
}

/// Compresses `raw` with zstd at `level`.
pub fn zstd_compress(raw: &[u8], level: i32) -> Vec<u8> {
    // Compressing an in-memory buffer cannot fail but for allocation.
    zstd::bulk::compress(raw, level).unwrap_or_default()
}

/// Decompresses a zstd frame that must give exactly `len` bytes (`len` already checked
/// against the format's limit, so the buffer is bounded).
pub fn zstd_decompress(
    frame: &[u8],
    len: usize,
    at: usize,
    field: &'static str,
) -> Result<Vec<u8>, WireError> {
    let out = zstd::bulk::decompress(frame, len).map_err(|e| WireError::Invalid {
        at,
        field,
        expected: format!("a zstd frame of {len} byte(s) ({e})"),
    })?;
    if out.len() != len {
        return Err(WireError::Invalid {
            at,
            field,
            expected: format!("{len} byte(s) once decompressed, got {}", out.len()),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_and_zigzags_read_back_what_was_written() {
        let mut w = Writer::default();
        for v in [0u64, 1, 127, 128, 300, u64::MAX] {
            w.varint(v);
        }
        for v in [0i64, -1, 1, -64, 64, i64::MIN, i64::MAX] {
            w.zigzag(v);
        }
        // Hand-written: 300 = 0b10_0101100 -> 0xAC 0x02.
        assert_eq!(&w.buf[3..6], &[0x80, 0x01, 0xAC]);
        let mut r = Reader::new(&w.buf, 0);
        for v in [0u64, 1, 127, 128, 300, u64::MAX] {
            assert_eq!(r.varint("v").unwrap(), v);
        }
        for v in [0i64, -1, 1, -64, 64, i64::MIN, i64::MAX] {
            assert_eq!(r.zigzag("v").unwrap(), v);
        }
        r.finish("end").unwrap();
    }

    #[test]
    fn an_overlong_or_cut_varint_is_an_error_at_its_offset() {
        let mut r = Reader::new(&[0xff; 11], 5);
        assert!(matches!(r.varint("n"), Err(WireError::Invalid { at: 5, .. })));
        let mut r = Reader::new(&[0x80], 0);
        assert_eq!(r.varint("n"), Err(WireError::Truncated { at: 1, field: "n" }));
    }
}
