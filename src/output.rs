//! Files dentlab writes, whole or not at all: bone dumps, pictures, replays, exported
//! scenarios, screenshots, saved configurations, sweep statistics.
//!
//! Every one goes through [`AtomicFile`]: the bytes go to a new temporary file in the folder of
//! the output (`.NAME.PID-N.tmp`), which is flushed to the disk and renamed over the output
//! only once all of it is written. A failure on the way (a full disk, a file-size limit, an
//! encoder error) removes the temporary file and leaves the old output as it was; the error
//! names the output. Only a journal, which must be readable while it grows, is written in
//! place (it is created new, never over another file: [`create_new_unique`]).
//!
//! An output that exists and is not a regular file (a pipe, `/dev/stdout`, `/dev/null`) is
//! written directly: there is nothing there to keep. A symbolic link is followed: the file it
//! points to is replaced, the link stays.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writing an output failed; nothing at [`Self::path`] changed (unless it is not a regular
/// file, which is written directly).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct OutputError {
    /// The output, as given.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

impl OutputError {
    /// `path: error`.
    pub fn new(path: &Path, e: impl std::fmt::Display) -> Self {
        Self { path: path.to_path_buf(), message: e.to_string() }
    }
}

/// Numbers temporary files within this process (with the pid, unique on the machine).
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

enum Target {
    /// Written to `temp`, renamed over `real` (the output, links followed).
    Replace { real: PathBuf, temp: PathBuf },
    /// A pipe or device: written as it is.
    Direct,
}

/// An output being written: [`Self::commit`] puts it in place; dropped without a commit, it
/// leaves the old output as it was.
pub struct AtomicFile {
    path: PathBuf,
    target: Target,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `path`, making its folder first if it is missing (every output alike).
    ///
    /// # Errors
    /// The folder cannot be made or cannot take a new file (read-only, a file where a folder
    /// should be), or `path` is a folder.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let err = |e: io::Error| OutputError::new(path, e);
        let given_dir = path.parent().filter(|d| !d.as_os_str().is_empty());
        make_folder(path, given_dir.unwrap_or(Path::new(".")))?;
        let real = match std::fs::symlink_metadata(path) {
            Ok(m) if m.file_type().is_symlink() => {
                std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
            }
            _ => path.to_path_buf(),
        };
        let existing = match std::fs::metadata(&real) {
            Ok(m) => Some(m),
            Err(e) if e.kind() == io::ErrorKind::NotFound => None,
            Err(e) => return Err(err(e)),
        };
        if let Some(m) = &existing {
            if m.is_dir() {
                return Err(OutputError::new(path, "is a folder, not a file"));
            }
            if !m.is_file() {
                let f = OpenOptions::new().write(true).open(&real).map_err(err)?;
                return Ok(Self {
                    path: path.to_path_buf(),
                    target: Target::Direct,
                    out: Some(BufWriter::new(f)),
                });
            }
        }
        let name = real.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let dir = real.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let mut tries = 0;
        let (file, temp) = loop {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{}-{n}.tmp", std::process::id()));
            match OpenOptions::new().write(true).create_new(true).open(&temp) {
                Ok(f) => break (f, temp),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && tries < 100 => tries += 1,
                Err(e) => return Err(err(e)),
            }
        };
        // The output keeps its permissions.
        if let Some(m) = &existing {
            let _ = file.set_permissions(m.permissions());
        }
        Ok(Self {
            path: path.to_path_buf(),
            target: Target::Replace { real, temp },
            out: Some(BufWriter::new(file)),
        })
    }

    /// The output, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes everything to the disk and puts the new file in place of the old.
    ///
    /// # Errors
    /// A write, flush or rename failed: the old output is as it was.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let err = |e: io::Error| OutputError::new(&self.path, e);
        let out = self.out.take().expect("only commit takes the writer");
        let file = out.into_inner().map_err(|e| err(e.into_error()))?;
        match &self.target {
            Target::Direct => Ok(()),
            Target::Replace { real, temp } => {
                // A full disk may show only here (delayed allocation, network folders).
                file.sync_all().map_err(err)?;
                drop(file);
                std::fs::rename(temp, real).map_err(err)?;
                self.target = Target::Direct;
                Ok(())
            }
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.out.as_mut().expect("written before commit").write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.as_mut().expect("written before commit").flush()
    }
}

/// Makes `dir`, the folder of the output `path`, if it is missing; says plainly when a part
/// of it is a file.
fn make_folder(path: &Path, dir: &Path) -> Result<(), OutputError> {
    if dir.is_dir() {
        return Ok(());
    }
    if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
        let what = format!("its folder {} is a file, not a folder", file.display());
        return Err(OutputError::new(path, what));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| OutputError::new(path, format!("{}: {e}", dir.display())))
}

/// Checks before a long run that `path` can be written (its folder made or there, a new file
/// allowed in it), so a run is not lost to an output that fails only at its end. Leaves no
/// file behind but the folder.
///
/// # Errors
/// As [`AtomicFile::create`].
pub fn check_writable(path: &Path) -> Result<(), OutputError> {
    AtomicFile::create(path).map(drop)
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Target::Replace { temp, .. } = &self.target {
            drop(self.out.take());
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Writes `path` whole with what `write` puts into it, or leaves it as it was.
///
/// # Errors
/// The file cannot be made, or `write` or the commit failed; the error names `path`.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let mut f = AtomicFile::create(path)?;
    write(&mut f).map_err(|e| OutputError::new(path, e))?;
    f.commit()
}

/// Writes `bytes` to `path` whole, or leaves it as it was.
///
/// # Errors
/// As [`write_with`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_with(path, |w| w.write_all(bytes))
}

/// Writes `img` as a PNG to `path` whole, or leaves it as it was.
///
/// # Errors
/// As [`write_with`], or the encoder failed.
pub fn write_png(path: &Path, img: &image::RgbaImage) -> Result<(), OutputError> {
    let mut png = Vec::new();
    img.write_to(&mut io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| OutputError::new(path, e))?;
    write_atomic(path, &png)
}

/// Creates a new file at the first free name of `names` (never over an existing file, even
/// one made a moment ago by another process): `names(0)`, `names(1)`, … up to 10 000 tries.
///
/// # Errors
/// The folder cannot take the file, or every name is taken.
pub fn create_new_unique(
    mut names: impl FnMut(u32) -> PathBuf,
) -> Result<(File, PathBuf), OutputError> {
    let mut last = PathBuf::new();
    for n in 0..10_000 {
        let path = names(n);
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(f) => return Ok((f, path)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = path,
            Err(e) => return Err(OutputError::new(&path, e)),
        }
    }
    Err(OutputError::new(&last, "every name of this kind is taken"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dentlab-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_whole_write_replaces_the_file_and_leaves_no_temporary() {
        let d = dir("whole");
        let p = d.join("out.json");
        std::fs::write(&p, "old").unwrap();
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(entries(&d), ["out.json"]);
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_names_the_output() {
        let d = dir("failed");
        let p = d.join("out.replay");
        std::fs::write(&p, "a good old replay\n").unwrap();
        let e = write_with(&p, |w| {
            w.write_all(&[b'x'; 100_000])?;
            Err(io::Error::other("No space left on device"))
        })
        .unwrap_err();
        assert_eq!(e.path, p);
        assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a good old replay\n");
        assert_eq!(entries(&d), ["out.replay"]);
        // Dropped without a commit: the same.
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"half").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a good old replay\n");
        assert_eq!(entries(&d), ["out.replay"]);
    }

    #[test]
    fn a_folder_that_cannot_hold_the_file_is_an_error_naming_the_output() {
        let d = dir("parent");
        let file = d.join("plain");
        std::fs::write(&file, "x").unwrap();
        let p = file.join("out.png");
        let e = write_atomic(&p, b"x").unwrap_err();
        assert_eq!(e.path, p);
        let e = write_atomic(&d, b"x").unwrap_err();
        assert!(e.message.contains("folder"), "{e}");
    }

    #[test]
    fn a_link_is_followed_and_a_device_is_written_directly() {
        let d = dir("link");
        let real = d.join("real.json");
        std::fs::write(&real, "old").unwrap();
        let link = d.join("link.json");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        write_atomic(Path::new("/dev/null"), b"gone").unwrap();
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
        if Path::new("/dev/full").exists() {
            let e = write_atomic(Path::new("/dev/full"), &[0; 1 << 16]).unwrap_err();
            assert_eq!(e.path, Path::new("/dev/full"));
        }
    }

    #[test]
    fn unique_names_skip_the_taken_ones() {
        let d = dir("unique");
        std::fs::write(d.join("s-0"), "").unwrap();
        let (_, a) = create_new_unique(|n| d.join(format!("s-{n}"))).unwrap();
        let (_, b) = create_new_unique(|n| d.join(format!("s-{n}"))).unwrap();
        assert_eq!((a, b), (d.join("s-1"), d.join("s-2")));
    }
}
