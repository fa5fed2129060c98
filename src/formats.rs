//! Versions of the files dentlab writes and reads back, one scheme for all of them.
//!
//! Every such file starts with one line, `dentlab-KIND VERSION` (`dentlab-replay 2`): the kind
//! of file and the version of its format. A reader knows which versions it reads
//! ([`FileKind::reads`]) and writes only the newest ([`FileKind::writes`]); a file of another
//! kind, or of a version it does not know, is refused with the versions it does read and what
//! would read this one. Fields of a header that a later change may need to tell apart (the
//! state-hash version, [`STATE_HASH_VERSION`]) follow the first line, one `NAME VALUE` line
//! each. `docs/formats.md` holds the table of every kind and version.

use dentlab_components::hash::StateHashVersion;

/// The version of the state hash this build records (`Simulation::state_hash`: the canonical
/// bytes it reads and how it digests them, [`StateHashVersion::LATEST`]). Recorded in every
/// replay and journal (`hash-version N`) so that a file recorded under an older hash is
/// checked against that hash ([`check_hash_version`]) or refused, never compared against the
/// wrong one.
pub const STATE_HASH_VERSION: u32 = StateHashVersion::LATEST.number();

/// A kind of file dentlab writes and reads back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FileKind {
    /// The word after `dentlab-` on the first line (`replay`).
    pub name: &'static str,
    /// The versions this build reads, oldest first.
    pub reads: &'static [u32],
    /// The version this build writes.
    pub writes: u32,
}

/// Replays (`dentlab run --record`) and sandbox journals: one format.
pub const REPLAY: FileKind = FileKind { name: "replay", reads: &[1, 2], writes: 2 };

/// Keyframe caches (`src/seek/cache.rs`): a replay's keyframes, kept between opens.
pub const KEYFRAMES: FileKind = FileKind { name: "keyframes", reads: &[1], writes: 1 };

impl FileKind {
    /// The first line of a file of this kind as written now (`dentlab-replay 2`).
    pub fn magic(&self) -> String {
        format!("dentlab-{} {}", self.name, self.writes)
    }

    /// Whether `line` names this kind of file, whatever its version.
    pub fn names(&self, line: &str) -> bool {
        line.strip_prefix("dentlab-")
            .and_then(|r| r.strip_prefix(self.name))
            .is_some_and(|r| r.starts_with(' '))
    }

    /// The version `line` (a file's first line) declares, if this build reads it.
    ///
    /// # Errors
    /// `(column, what was expected)` when the line names another kind of file, or a version
    /// this build does not read (saying which versions it reads, and whether a newer dentlab
    /// is needed).
    pub fn version_of(&self, line: &str) -> Result<u32, (usize, String)> {
        let expected = self.supported();
        let Some(rest) = line.strip_prefix("dentlab-").and_then(|r| r.strip_prefix(self.name))
        else {
            return Err((
                1,
                format!("not a {}: expected `dentlab-{} VERSION`", self.name, self.name),
            ));
        };
        let col = "dentlab-".len() + self.name.len() + 2;
        let Some(v) = rest.strip_prefix(' ').and_then(|v| v.parse::<u32>().ok()) else {
            return Err((col, format!("expected a format version ({expected})")));
        };
        if self.reads.contains(&v) {
            Ok(v)
        } else if v > self.writes {
            Err((
                col,
                format!(
                    "{} format version {v} is newer than this dentlab reads ({expected}): \
                     a newer dentlab is needed",
                    self.name
                ),
            ))
        } else {
            Err((
                col,
                format!(
                    "{} format version {v} is not one this dentlab reads ({expected})",
                    self.name
                ),
            ))
        }
    }

    /// `versions 1 and 2` (or `version 1`, `versions 1, 2 and 3`).
    pub fn supported(&self) -> String {
        let v: Vec<String> = self.reads.iter().map(u32::to_string).collect();
        match v.as_slice() {
            [one] => format!("version {one}"),
            [init @ .., last] => format!("versions {} and {last}", init.join(", ")),
            [] => "no version".into(),
        }
    }
}

/// The state-hash version a header's `hash-version N` value names, if this build computes it
/// (every version up to [`STATE_HASH_VERSION`] stays computable).
///
/// # Errors
/// What is needed when the file was recorded under a state hash this build does not compute
/// (its hashes cannot be compared with this build's).
pub fn check_hash_version(v: u32) -> Result<StateHashVersion, String> {
    StateHashVersion::from_number(v).ok_or_else(|| {
        let known: Vec<String> =
            StateHashVersion::ALL.iter().map(|v| v.number().to_string()).collect();
        let known = match known.as_slice() {
            [one] => format!("version {one}"),
            [init @ .., last] => format!("versions {} and {last}", init.join(", ")),
            [] => "no version".into(),
        };
        let needed = if v > STATE_HASH_VERSION {
            "a newer dentlab is needed".to_string()
        } else {
            format!("use a dentlab of state-hash version {v}")
        };
        format!(
            "recorded under state-hash version {v}; this dentlab computes state-hash {known}, \
             so its hashes cannot be checked here: {needed}"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_known_version_is_read_and_others_say_what_is_needed() {
        assert_eq!(REPLAY.magic(), "dentlab-replay 2");
        assert_eq!(REPLAY.version_of("dentlab-replay 1"), Ok(1));
        assert_eq!(REPLAY.version_of("dentlab-replay 2"), Ok(2));
        let (col, e) = REPLAY.version_of("dentlab-replay 3").unwrap_err();
        assert_eq!(col, 16);
        assert!(e.contains("version 3") && e.contains("versions 1 and 2"), "{e}");
        assert!(e.contains("newer dentlab"), "{e}");
        let (_, e) = REPLAY.version_of("dentlab-replay 0").unwrap_err();
        assert!(e.contains("version 0") && e.contains("versions 1 and 2"), "{e}");
        let (col, e) = REPLAY.version_of("dentlab-replay two").unwrap_err();
        assert_eq!((col, e.contains("format version")), (16, true));
        let (col, e) = REPLAY.version_of("dentlab-snapshot 1").unwrap_err();
        assert_eq!((col, e.contains("not a replay")), (1, true));
        assert!(REPLAY.names("dentlab-replay 9") && !REPLAY.names("dentlab-replayx 1"));
    }

    #[test]
    fn both_state_hash_versions_are_checked_and_others_are_refused_with_the_version_needed() {
        assert_eq!(STATE_HASH_VERSION, 2);
        assert_eq!(check_hash_version(1), Ok(StateHashVersion::V1));
        assert_eq!(check_hash_version(2), Ok(StateHashVersion::V2));
        let e = check_hash_version(3).unwrap_err();
        assert_eq!(
            e,
            "recorded under state-hash version 3; this dentlab computes state-hash versions 1 \
             and 2, so its hashes cannot be checked here: a newer dentlab is needed"
        );
        let e = check_hash_version(0).unwrap_err();
        assert!(e.contains("state-hash version 0") && e.contains("versions 1 and 2"), "{e}");
    }
}
