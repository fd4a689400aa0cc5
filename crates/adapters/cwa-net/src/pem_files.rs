//! The PEM files of a TLS identity, read through one descriptor each:
//! named by the person (links in the path followed), or kept in the TLS
//! folder (read relative to its descriptor, links of either kind
//! refused).

use crate::token::{check_private, folder_error};
use crate::NetError;
use cwa_folder::{Folder, FolderError};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// The names of a self-signed identity's files in its folder.
pub(crate) const CERT_FILE: &str = "cert.pem";
/// See [`CERT_FILE`].
pub(crate) const KEY_FILE: &str = "key.pem";

/// The most bytes a PEM file is read with (a chain of a few certificates,
/// or one key).
const MAX_PEM_BYTES: u64 = 1024 * 1024;

/// Reads the file `path` names (links in it followed: the person named
/// it), opened once and checked through that descriptor: a regular file,
/// with one name and private (mode 0600 or stricter, ours) when
/// `private`.
pub(crate) fn read_named(path: &Path, private: bool) -> Result<Vec<u8>, NetError> {
    use std::io::Read;
    use std::os::unix::fs::MetadataExt;
    let what = path.display().to_string();
    let io = |e: std::io::Error| NetError::Io(format!("{what}: {e}"));
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(path)
        .map_err(io)?;
    let meta = f.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(NetError::Tls(format!("{what} is not a regular file")));
    }
    if private {
        if meta.nlink() > 1 {
            return Err(folder_error(FolderError::Linked {
                what: what.clone(),
                links: meta.nlink(),
            }));
        }
        check_private(&meta, &what)?;
    }
    let mut bytes = Vec::new();
    f.take(MAX_PEM_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_PEM_BYTES {
        return Err(NetError::Tls(format!(
            "{what}: more than {MAX_PEM_BYTES} bytes; not a PEM file"
        )));
    }
    Ok(bytes)
}

/// Reads `name` from the kept identity's `folder`: a regular file with
/// one name, not a link; private (mode 0600 or stricter, ours) when
/// `private`.
pub(crate) fn read_kept(folder: &Folder, name: &str, private: bool) -> Result<Vec<u8>, NetError> {
    use std::io::Read;
    let what = folder.what(name);
    let (f, meta) = folder
        .open_file(name)
        .map_err(folder_error)?
        .ok_or_else(|| NetError::Tls(format!("{what} is missing")))?;
    if private {
        check_private(&meta, &what)?;
    }
    let mut bytes = Vec::new();
    f.take(MAX_PEM_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| NetError::Io(format!("{what}: {e}")))?;
    if bytes.len() as u64 > MAX_PEM_BYTES {
        return Err(NetError::Tls(format!(
            "{what}: more than {MAX_PEM_BYTES} bytes; not a PEM file"
        )));
    }
    Ok(bytes)
}
