//! A temporary file in a held folder, committed under its name by a
//! rename within that folder.

use crate::error::FolderError;
use crate::folder::{check_name, Folder};
use rustix::fs::{AtFlags, Mode, OFlags, RenameFlags};
use std::fs::File;
use std::io::Write;

/// Attempts at a fresh random name before giving up.
const ATTEMPTS: usize = 16;

/// A fresh file under a random name (`.NAME.tmp-HEX.EXT`, the extension
/// kept last) in a [`Folder`], made with `O_EXCL | O_NOFOLLOW`; removed
/// when dropped uncommitted.
pub struct TempFile<'a> {
    folder: &'a Folder,
    file: File,
    name: String,
    target: String,
    done: bool,
}

impl std::fmt::Debug for TempFile<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TempFile({})", self.folder.what(&self.target))
    }
}

impl<'a> TempFile<'a> {
    pub(crate) fn new(folder: &'a Folder, target: &str, mode: u32) -> Result<Self, FolderError> {
        check_name(target)?;
        let what = || folder.what(target);
        let ext = match target.rsplit_once('.') {
            Some((stem, ext)) if !stem.is_empty() => format!(".{ext}"),
            _ => String::new(),
        };
        let flags =
            OFlags::WRONLY | OFlags::CREATE | OFlags::EXCL | OFlags::NOFOLLOW | OFlags::CLOEXEC;
        for _ in 0..ATTEMPTS {
            let mut r = [0u8; 8];
            getrandom::fill(&mut r)
                .map_err(|e| FolderError::io(what(), std::io::Error::other(e.to_string())))?;
            let hex: String = r.iter().map(|b| format!("{b:02x}")).collect();
            let name = format!(".{target}.tmp-{hex}{ext}");
            match rustix::fs::openat(folder.fd(), &name, flags, Mode::from_raw_mode(mode)) {
                Ok(fd) => {
                    return Ok(Self {
                        folder,
                        file: File::from(fd),
                        name,
                        target: target.to_string(),
                        done: false,
                    })
                }
                Err(rustix::io::Errno::EXIST) => continue,
                Err(e) => return Err(FolderError::from_os(what(), e)),
            }
        }
        Err(FolderError::io(
            what(),
            std::io::Error::other(format!("no fresh temporary name in {ATTEMPTS} attempts")),
        ))
    }

    /// The open file, to write (or seek) through.
    pub fn file(&self) -> &File {
        &self.file
    }

    /// Appends `bytes`.
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), FolderError> {
        self.file
            .write_all(bytes)
            .map_err(|e| FolderError::io(self.folder.what(&self.target), e))
    }

    /// Syncs the file, renames it over its name (replacing whatever entry
    /// had it) and syncs the folder.
    pub fn commit(mut self) -> Result<(), FolderError> {
        self.finish(RenameFlags::empty())
    }

    /// As [`TempFile::commit`], but refused ([`FolderError::Exists`]) when
    /// the name exists: nothing is replaced.
    pub fn commit_new(mut self) -> Result<(), FolderError> {
        self.finish(RenameFlags::NOREPLACE)
    }

    fn finish(&mut self, flags: RenameFlags) -> Result<(), FolderError> {
        let what = self.folder.what(&self.target);
        self.file
            .sync_all()
            .map_err(|e| FolderError::io(what.clone(), e))?;
        let fd = self.folder.fd();
        rustix::fs::renameat_with(fd, &self.name, fd, &self.target, flags)
            .map_err(|e| FolderError::from_os(what, e))?;
        self.done = true;
        self.folder.sync();
        Ok(())
    }
}

impl Drop for TempFile<'_> {
    fn drop(&mut self) {
        if !self.done {
            let _ = rustix::fs::unlinkat(self.folder.fd(), &self.name, AtFlags::empty());
        }
    }
}
