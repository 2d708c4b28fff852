//! Crash-safe file replacement: temp file in the same directory, fsync, atomic rename,
//! fsync of the directory. At every point the destination holds the old content or the new.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Result, io_err};

/// The steps of a save, in order, where a fault can be injected (tests) or a crash can
/// happen (life).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Step {
    /// Creating the temporary file.
    CreateTemp,
    /// Writing the bytes from this offset on (one step per block).
    Write(usize),
    /// `fsync` of the temporary file.
    SyncFile,
    /// The atomic rename over the destination.
    Rename,
    /// `fsync` of the directory, making the rename durable.
    SyncDir,
}

/// Called before each step; an error aborts the save there.
pub(crate) trait Hooks {
    /// Before `step`.
    fn before(&mut self, step: Step) -> io::Result<()>;
    /// Whether to remove the temporary file after a failure (a crash would not).
    fn cleanup(&self) -> bool {
        true
    }
}

/// No faults.
pub(crate) struct NoFaults;

impl Hooks for NoFaults {
    fn before(&mut self, _: Step) -> io::Result<()> {
        Ok(())
    }
}

const BLOCK: usize = 64 * 1024;

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary path next to `path`: `.NAME.tmp-PID-N`.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = format!(".{name}.tmp-{}-{n}", std::process::id());
    path.with_file_name(tmp)
}

/// The directory holding `path` (`.` for a bare file name).
pub(crate) fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `fsync` of a directory, so a rename in it survives a power cut.
pub(crate) fn sync_dir(dir: &Path) -> Result<()> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io_err(dir, "fsync the directory"))
}

/// Writes `bytes` to `path` crash-safely.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8], hooks: &mut dyn Hooks) -> Result<()> {
    let tmp = temp_path(path);
    let result = write_steps(path, &tmp, bytes, hooks);
    if result.is_err() && hooks.cleanup() {
        // Best effort: the error that matters is the one being returned.
        let _ = fs::remove_file(&tmp);
    }
    result
}

fn write_steps(path: &Path, tmp: &Path, bytes: &[u8], hooks: &mut dyn Hooks) -> Result<()> {
    hooks
        .before(Step::CreateTemp)
        .map_err(io_err(tmp, "create a temporary file"))?;
    let mut file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(tmp)
        .map_err(io_err(tmp, "create a temporary file"))?;
    for (i, block) in bytes.chunks(BLOCK).enumerate() {
        hooks
            .before(Step::Write(i * BLOCK))
            .map_err(io_err(tmp, "write"))?;
        file.write_all(block).map_err(io_err(tmp, "write"))?;
    }
    hooks.before(Step::SyncFile).map_err(io_err(tmp, "fsync"))?;
    file.sync_all().map_err(io_err(tmp, "fsync"))?;
    drop(file);
    hooks
        .before(Step::Rename)
        .map_err(io_err(path, "rename the temporary file over"))?;
    fs::rename(tmp, path).map_err(io_err(path, "rename the temporary file over"))?;
    let dir = parent_dir(path);
    hooks
        .before(Step::SyncDir)
        .map_err(io_err(&dir, "fsync the directory"))?;
    sync_dir(&dir)
}

/// Renames a finished temporary file over `path` and makes it durable (the file itself
/// must already be synced). Used by the streaming log writer.
pub(crate) fn commit(tmp: &Path, path: &Path) -> Result<()> {
    fs::rename(tmp, path).map_err(io_err(path, "rename the temporary file over"))?;
    sync_dir(&parent_dir(path))
}
