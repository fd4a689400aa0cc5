//! Atomic file output: nothing half-written is ever left under the final name.

use crate::error::SimError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A temporary name beside `file` (same directory, so `rename` is atomic).
pub fn temp_beside(file: &Path) -> PathBuf {
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = format!(".{name}.tmp-{}", std::process::id());
    // Keep the extension last: some writers pick the format from it.
    let ext = file
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    file.with_file_name(format!("{tmp}{ext}"))
}

/// Writes `bytes` to `file` atomically: a temporary file beside it,
/// flushed and synced, then renamed over `file` ([`commit_temp`]).
pub fn write_atomic(file: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let tmp = temp_beside(file);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)
    })();
    if let Err(source) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(SimError::Io {
            path: file.display().to_string(),
            source,
        });
    }
    commit_temp(&tmp, file)
}

/// The one way every output reaches its name: the finished temporary file
/// `tmp` is synced to disk, renamed over `file` (atomic on one file
/// system), and the directory synced; on any error the temporary file is
/// removed and nothing under `file` changes.
pub fn commit_temp(tmp: &Path, file: &Path) -> Result<(), SimError> {
    let result = (|| {
        std::fs::OpenOptions::new()
            .write(true)
            .open(tmp)?
            .sync_all()?;
        std::fs::rename(tmp, file)?;
        if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
            // Best effort: some file systems refuse to sync a directory.
            let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(tmp);
    }
    result.map_err(|source| SimError::Io {
        path: file.display().to_string(),
        source,
    })
}

/// The largest input file read, bytes (16 MiB): a scenario, path or preset
/// file larger than this, or one that is not a regular file (`/dev/zero`),
/// is refused before it is read.
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// Reads a text input file of at most [`MAX_INPUT_BYTES`], refusing
/// anything that is not a regular file.
pub fn read_text(file: &Path) -> Result<String, SimError> {
    use std::io::Read;
    let io = |source| SimError::Io {
        path: file.display().to_string(),
        source,
    };
    let meta = std::fs::metadata(file).map_err(io)?;
    if !meta.is_file() {
        return Err(io(std::io::Error::other("not a regular file")));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(io(std::io::Error::other(format!(
            "{} bytes; input files are at most {MAX_INPUT_BYTES} bytes",
            meta.len()
        ))));
    }
    let mut text = String::new();
    std::fs::File::open(file)
        .map_err(io)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(io(std::io::Error::other(
            "grew past the input limit while read",
        )));
    }
    Ok(text)
}
