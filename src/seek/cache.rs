//! The keyframe cache: the keyframes [`super::Seeker::open`] built for a replay, kept in a
//! file so that the next open of the same bytes starts at once (docs/keyframes.md).
//!
//! A cache names the replay it belongs to by the xxh3 and length of the replay file's bytes,
//! and the keyframes' codec by its version: any difference is a stale cache, which is rebuilt.
//! Its bytes end with their own xxh3, so a corrupt cache is refused whole and rebuilt; and a
//! keyframe that decodes is still checked against the recorded hash of its tick before a seek
//! starts from it. A cache is never a reason to trust a state.
//!
//! Layout (little-endian):
//!
//! ```text
//! dentlab-keyframes 1\n          the first line, as every versioned file has
//! replay_len   u64               the replay file's length in bytes
//! replay_xxh3  u64               xxh3-64 of the replay file's bytes
//! codec        u32               the keyframe codec's version
//! every        u64               keyframe spacing in ticks (≥ 1)
//! count        u32               keyframes (≤ MAX_KEYFRAMES)
//! count × { tick u64, len u64, bytes [len] }   ticks strictly increasing, each ≥ 1
//! checksum     u64               xxh3-64 of every byte before it
//! ```

use super::{Keyframe, MAX_KEYFRAMES};
use crate::formats::KEYFRAMES;
use std::path::{Path, PathBuf};

/// The largest cache file read (bytes).
pub const MAX_CACHE_BYTES: u64 = 1 << 30;

/// What a cache holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyframeCache {
    /// xxh3-64 of the replay file's bytes.
    pub replay_xxh3: u64,
    /// The replay file's length.
    pub replay_len: u64,
    /// The codec's version.
    pub codec: u32,
    /// Keyframe spacing (ticks).
    pub every: u64,
    /// The keyframes, by tick.
    pub keyframes: Vec<Keyframe>,
}

/// Why a cache was not used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CacheError {
    /// Not a cache, or not whole, or its checksum is wrong.
    #[error("{}: {what}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong, at which byte.
        what: String,
    },
    /// A cache of other bytes, or of another codec.
    #[error("{}: stale: {what}", path.display())]
    Stale {
        /// The file.
        path: PathBuf,
        /// What differs.
        what: String,
    },
}

/// The key of a replay's bytes: (length, xxh3-64).
pub fn replay_key(replay_bytes: &[u8]) -> (u64, u64) {
    (replay_bytes.len() as u64, xxhash_rust::xxh3::xxh3_64(replay_bytes))
}

impl KeyframeCache {
    /// The file's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = format!("{}\n", KEYFRAMES.magic()).into_bytes();
        out.extend(self.replay_len.to_le_bytes());
        out.extend(self.replay_xxh3.to_le_bytes());
        out.extend(self.codec.to_le_bytes());
        out.extend(self.every.to_le_bytes());
        out.extend((self.keyframes.len() as u32).to_le_bytes());
        for k in &self.keyframes {
            out.extend(k.tick.to_le_bytes());
            out.extend((k.bytes.len() as u64).to_le_bytes());
            out.extend(&k.bytes);
        }
        let sum = xxhash_rust::xxh3::xxh3_64(&out);
        out.extend(sum.to_le_bytes());
        out
    }

    /// Reads a cache's bytes (`path` names it in errors); whether it belongs to the replay
    /// and codec is [`Self::check_for`]'s question.
    ///
    /// # Errors
    /// [`CacheError::Corrupt`] saying what is wrong and at which byte: another kind or
    /// version of file, a checksum that does not match, a count over [`MAX_KEYFRAMES`], a
    /// length past the end, ticks out of order, bytes after the last keyframe.
    pub fn decode(path: &Path, bytes: &[u8]) -> Result<Self, CacheError> {
        let bad = |what: String| CacheError::Corrupt { path: path.to_path_buf(), what };
        let nl = bytes
            .iter()
            .take(64)
            .position(|b| *b == b'\n')
            .ok_or_else(|| bad("not a keyframe cache: no first line".into()))?;
        let first = std::str::from_utf8(&bytes[..nl])
            .map_err(|_| bad("not a keyframe cache: the first line is not text".into()))?;
        KEYFRAMES.version_of(first).map_err(|(col, m)| bad(format!("byte {}: {m}", col - 1)))?;
        if bytes.len() < nl + 1 + 8 {
            return Err(bad(format!("{} bytes: too short for its checksum", bytes.len())));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let sum = u64::from_le_bytes(sum.try_into().expect("8 bytes"));
        if xxhash_rust::xxh3::xxh3_64(body) != sum {
            return Err(bad("the checksum does not match its bytes".into()));
        }
        let mut r = Reader { bytes: body, at: nl + 1 };
        let field = |r: &mut Reader<'_>, n: usize, name: &str| r.field(n, name).map_err(bad);
        let u64_of = |b: Vec<u8>| u64::from_le_bytes(b.try_into().expect("8 bytes"));
        let u32_of = |b: Vec<u8>| u32::from_le_bytes(b.try_into().expect("4 bytes"));
        let replay_len = u64_of(field(&mut r, 8, "replay_len")?);
        let replay_xxh3 = u64_of(field(&mut r, 8, "replay_xxh3")?);
        let codec = u32_of(field(&mut r, 4, "codec")?);
        let every_at = r.at;
        let every = u64_of(field(&mut r, 8, "every")?);
        if every == 0 {
            return Err(bad(format!("byte {every_at}: `every` must be at least 1")));
        }
        let count_at = r.at;
        let count = u32_of(field(&mut r, 4, "count")?);
        if u64::from(count) > MAX_KEYFRAMES {
            return Err(bad(format!(
                "byte {count_at}: {count} keyframes; at most {MAX_KEYFRAMES}"
            )));
        }
        let mut keyframes: Vec<Keyframe> = Vec::new();
        for i in 0..count {
            let at = r.at;
            let tick = u64_of(field(&mut r, 8, "tick")?);
            if tick == 0 || keyframes.last().is_some_and(|k| k.tick >= tick) {
                return Err(bad(format!(
                    "byte {at}: keyframe {i} at tick {tick}: ticks start at 1 and increase"
                )));
            }
            let len_at = r.at;
            let len = u64_of(field(&mut r, 8, "len")?);
            let left = (r.bytes.len() - r.at) as u64;
            if len > left {
                return Err(bad(format!(
                    "byte {len_at}: keyframe {i} says {len} bytes, {left} are left"
                )));
            }
            let data = r.field(len as usize, "bytes").map_err(bad)?;
            keyframes.push(Keyframe { tick, bytes: data });
        }
        if r.at != r.bytes.len() {
            return Err(bad(format!(
                "byte {}: {} bytes after the last keyframe",
                r.at,
                r.bytes.len() - r.at
            )));
        }
        Ok(Self { replay_xxh3, replay_len, codec, every, keyframes })
    }

    /// Whether this cache is of `replay_bytes` under codec version `codec`.
    ///
    /// # Errors
    /// [`CacheError::Stale`] saying what differs.
    pub fn check_for(
        &self,
        path: &Path,
        replay_bytes: &[u8],
        codec: u32,
    ) -> Result<(), CacheError> {
        let stale = |what: String| CacheError::Stale { path: path.to_path_buf(), what };
        let (len, xxh3) = replay_key(replay_bytes);
        if (len, xxh3) != (self.replay_len, self.replay_xxh3) {
            return Err(stale(format!(
                "made for a replay of {} bytes with xxh3 {:#018x}; this one has {len} bytes, {xxh3:#018x}",
                self.replay_len, self.replay_xxh3
            )));
        }
        if codec != self.codec {
            return Err(stale(format!(
                "keyframes of codec version {}; this dentlab's is {codec}",
                self.codec
            )));
        }
        Ok(())
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// The next `n` bytes of the field `name` (copied: fields are short).
    fn field(&mut self, n: usize, name: &str) -> Result<Vec<u8>, String> {
        let end = self.at.checked_add(n).filter(|e| *e <= self.bytes.len());
        let end = end.ok_or_else(|| format!("byte {}: ends inside `{name}`", self.at))?;
        let s = self.bytes[self.at..end].to_vec();
        self.at = end;
        Ok(s)
    }
}

/// Where the cache of a replay whose bytes hash to `replay_xxh3` lives: under
/// `$DENTLAB_KEYFRAME_CACHE`, else `$XDG_CACHE_HOME/dentlab/keyframes`, else
/// `~/.cache/dentlab/keyframes`; `None` when none of those is set.
pub fn cache_path(replay_xxh3: u64) -> Option<PathBuf> {
    let dir = std::env::var_os("DENTLAB_KEYFRAME_CACHE")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("XDG_CACHE_HOME").map(|d| PathBuf::from(d).join("dentlab/keyframes"))
        })
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/dentlab/keyframes"))
        })?;
    Some(dir.join(format!("{replay_xxh3:016x}.keyframes")))
}

/// Reads the cache at `path` (bounded by [`MAX_CACHE_BYTES`]) and checks it belongs to
/// `replay_bytes` and `codec`.
///
/// # Errors
/// The file cannot be read (or is missing), is corrupt or stale.
pub fn load(path: &Path, replay_bytes: &[u8], codec: u32) -> Result<KeyframeCache, CacheError> {
    let bytes = crate::scenario::read_file_bytes(path, MAX_CACHE_BYTES)
        .map_err(|e| CacheError::Corrupt { path: path.to_path_buf(), what: e.to_string() })?;
    let cache = KeyframeCache::decode(path, &bytes)?;
    cache.check_for(path, replay_bytes, codec)?;
    Ok(cache)
}

/// Writes `cache` to `path`, whole or not at all.
///
/// # Errors
/// The output's.
pub fn store(path: &Path, cache: &KeyframeCache) -> Result<(), crate::output::OutputError> {
    crate::output::write_atomic(path, &cache.encode())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> KeyframeCache {
        KeyframeCache {
            replay_xxh3: 0x0123_4567_89ab_cdef,
            replay_len: 42,
            codec: 7,
            every: 10,
            keyframes: vec![
                Keyframe { tick: 10, bytes: vec![1, 2, 3] },
                Keyframe { tick: 20, bytes: vec![] },
            ],
        }
    }

    #[test]
    fn a_cache_reads_back_as_written_byte_for_byte() {
        let bytes = sample().encode();
        // 20 + 8 + 8 + 4 + 8 + 4 + (16 + 3) + (16 + 0) + 8.
        assert_eq!(bytes.len(), 95);
        assert!(bytes.starts_with(b"dentlab-keyframes 1\n"));
        assert_eq!(KeyframeCache::decode(Path::new("c"), &bytes).unwrap(), sample());
    }

    #[test]
    fn every_cut_and_every_flipped_byte_is_refused() {
        let bytes = sample().encode();
        for n in 0..bytes.len() {
            assert!(KeyframeCache::decode(Path::new("c"), &bytes[..n]).is_err(), "cut at {n}");
            let mut b = bytes.clone();
            b[n] ^= 0x10;
            assert!(KeyframeCache::decode(Path::new("c"), &b).is_err(), "flip at {n}");
        }
    }

    /// Bytes with a good checksum over `body` (what a cache's own writer would make).
    fn sealed(mut body: Vec<u8>) -> Vec<u8> {
        let sum = xxhash_rust::xxh3::xxh3_64(&body);
        body.extend(sum.to_le_bytes());
        body
    }

    #[test]
    fn a_well_sealed_cache_with_impossible_fields_names_the_byte() {
        let header = |every: u64, count: u32| {
            let mut b = b"dentlab-keyframes 1\n".to_vec();
            b.extend(42u64.to_le_bytes());
            b.extend(1u64.to_le_bytes());
            b.extend(7u32.to_le_bytes());
            b.extend(every.to_le_bytes());
            b.extend(count.to_le_bytes());
            b
        };
        let e =
            |b: Vec<u8>| KeyframeCache::decode(Path::new("c"), &sealed(b)).unwrap_err().to_string();
        assert_eq!(e(header(0, 0)), "c: byte 40: `every` must be at least 1");
        assert_eq!(e(header(1, 4097)), "c: byte 48: 4097 keyframes; at most 4096");
        let mut b = header(1, 1);
        b.extend(5u64.to_le_bytes());
        b.extend(u64::MAX.to_le_bytes());
        assert_eq!(e(b), format!("c: byte 60: keyframe 0 says {} bytes, 0 are left", u64::MAX));
        let mut b = header(1, 2);
        for _ in 0..2 {
            b.extend(5u64.to_le_bytes());
            b.extend(0u64.to_le_bytes());
        }
        assert_eq!(e(b), "c: byte 68: keyframe 1 at tick 5: ticks start at 1 and increase");
        let mut b = header(1, 0);
        b.push(0);
        assert_eq!(e(b), "c: byte 52: 1 bytes after the last keyframe");
        let e2 = KeyframeCache::decode(Path::new("c"), b"dentlab-replay 2\nxxxxxxxx").unwrap_err();
        assert!(e2.to_string().contains("not a keyframes"), "{e2}");
    }

    #[test]
    fn a_cache_of_other_bytes_or_another_codec_is_stale() {
        let mut c = sample();
        let replay = b"dentlab-replay 2\n";
        (c.replay_len, c.replay_xxh3) = replay_key(replay);
        assert_eq!(c.check_for(Path::new("c"), replay, 7), Ok(()));
        let e = c.check_for(Path::new("c"), b"dentlab-replay 2\r", 7).unwrap_err();
        assert!(matches!(e, CacheError::Stale { .. }), "{e}");
        let e = c.check_for(Path::new("c"), replay, 8).unwrap_err().to_string();
        assert_eq!(e, "c: stale: keyframes of codec version 7; this dentlab's is 8");
    }
}
