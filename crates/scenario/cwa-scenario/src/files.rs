//! Atomic file output: nothing half-written is ever left under the final name.

use crate::error::ScenarioError;
use std::path::{Path, PathBuf};

/// A new, empty temporary file beside `file` (same directory, so `rename`
/// is atomic): made with `O_EXCL` under a random name (`.NAME.tmp-XXXXXXXX`,
/// the extension kept last, as some writers pick the format from it) and
/// mode 0600, so that nothing planted at a predictable name is written
/// through. Its handle and its path; the caller fills it and commits it
/// ([`commit_temp`]) or removes it.
pub fn temp_file_beside(file: &Path) -> Result<(std::fs::File, PathBuf), ScenarioError> {
    let io = |source| ScenarioError::Io {
        path: file.display().to_string(),
        source,
    };
    let dir = file
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = file
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    tempfile::Builder::new()
        .prefix(&format!(".{name}.tmp-"))
        .suffix(&ext)
        .rand_bytes(8)
        .tempfile_in(dir)
        .map_err(io)?
        .keep()
        .map_err(|e| io(e.error))
}

/// [`temp_file_beside`], for writers that open the file by its name.
pub fn temp_beside(file: &Path) -> Result<PathBuf, ScenarioError> {
    temp_file_beside(file).map(|(_, p)| p)
}

/// Writes `bytes` to `file` atomically: its folder is opened once and a
/// fresh temporary file (`.NAME.tmp-XXXXXXXXXXXXXXXX`, `O_EXCL`, mode
/// 0600) is made, filled, synced and renamed over `file` in that one
/// descriptor ([`cwa_folder::Folder::write`]), so nothing planted at
/// `file` or at a temporary name is written through, and the folder
/// cannot be swapped between the two steps.
pub fn write_atomic(file: &Path, bytes: &[u8]) -> Result<(), ScenarioError> {
    let parent = file
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .map_or_else(|| ".".to_string(), |d| d.display().to_string());
    let (folder, name) = cwa_folder::Folder::parent_of(file, &parent, false)?;
    folder.write(&name, bytes, 0o600)?;
    Ok(())
}

/// The one way every output reaches its name: the finished temporary file
/// `tmp` is synced to disk, renamed over `file` (atomic on one file
/// system), and the directory synced; on any error the temporary file is
/// removed and nothing under `file` changes.
pub fn commit_temp(tmp: &Path, file: &Path) -> Result<(), ScenarioError> {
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
    result.map_err(|source| ScenarioError::Io {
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
pub fn read_text(file: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    let io = |source| ScenarioError::Io {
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
