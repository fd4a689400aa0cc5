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

/// Writes `bytes` to `file` atomically: a temporary file beside it, flushed
/// and synced, then renamed over `file`.
pub fn write_atomic(file: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let io = |source| SimError::Io {
        path: file.display().to_string(),
        source,
    };
    let tmp = temp_beside(file);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, file)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}
