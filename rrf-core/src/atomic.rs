//! Writing files so that a failure never destroys what was there.

use std::fs::{self, File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{CoreError, Result};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `path` through `write`: the content goes to a new temporary file
/// in the same directory, which is flushed to disk and then renamed over
/// `path`. On any error the temporary file is removed and `path` is left as
/// it was, so a failed run never replaces a good file with a partial one
/// (DESIGN §5). Every file the crate family writes goes through this (or
/// [`write_atomically_via`]).
///
/// # Errors
/// [`CoreError::Io`] naming `path`.
pub fn write_atomically(path: &Path, write: impl FnOnce(&mut File) -> io::Result<()>) -> Result<()> {
    write_atomically_via(path, |tmp| {
        let mut file = OpenOptions::new().write(true).truncate(true).open(tmp)?;
        write(&mut file)
    })
}

/// As [`write_atomically`], for writers that open the file themselves:
/// `write` receives the temporary file's path (the file exists, empty) and
/// must write the whole content there.
///
/// # Errors
/// [`CoreError::Io`] naming `path`.
pub fn write_atomically_via(path: &Path, write: impl FnOnce(&Path) -> io::Result<()>) -> Result<()> {
    let io_err = |source| CoreError::Io { path: path.to_owned(), source };
    let name = path
        .file_name()
        .ok_or_else(|| io_err(io::Error::new(io::ErrorKind::InvalidInput, "the path does not name a file")))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    };
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        // Created first, exclusively, so that a clash or an unwritable
        // directory is reported as such.
        drop(OpenOptions::new().write(true).create_new(true).open(&tmp)?);
        write(&tmp)?;
        File::open(&tmp)?.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        // Best effort: the temporary may not exist if creating it failed.
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(io_err)
}

/// Writes `bytes` to `path` atomically, as [`write_atomically`].
pub(crate) fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically(path, |f| io::Write::write_all(f, bytes))
}
