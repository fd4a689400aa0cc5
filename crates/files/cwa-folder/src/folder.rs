//! A folder held open by its descriptor, and the files in it.

use crate::error::FolderError;
use crate::temp::TempFile;
use rustix::fs::{AtFlags, Mode, OFlags, CWD};
use std::fs::{File, Metadata};
use std::io::Read;
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::os::unix::fs::MetadataExt;
use std::path::{Component, Path, PathBuf};

/// A folder, opened once; its files are named relative to it (see the
/// crate's docs).
pub struct Folder {
    fd: OwnedFd,
    label: String,
}

impl std::fmt::Debug for Folder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Folder({})", self.label)
    }
}

/// One entry of a folder: its name and what it is (not followed: a link
/// is described as a link).
#[derive(Debug)]
pub struct Entry {
    /// The entry's name (entries whose name is not UTF-8 are left out).
    pub name: String,
    /// Its metadata (`fstat` of an `O_PATH | O_NOFOLLOW` descriptor).
    pub meta: Metadata,
}

/// Flags that open a folder and refuse a link as its last component.
fn dir_flags() -> OFlags {
    OFlags::RDONLY | OFlags::DIRECTORY | OFlags::NOFOLLOW | OFlags::CLOEXEC
}

/// Opens the folder `path` relative to `dirfd`, refusing a link as its
/// last component: `O_DIRECTORY | O_NOFOLLOW` answers `ENOTDIR` for a
/// link, which is then told apart from a file.
fn open_dir<Fd: AsFd>(dirfd: Fd, path: &Path, label: &str) -> Result<OwnedFd, FolderError> {
    let dirfd = dirfd.as_fd();
    match rustix::fs::openat(dirfd, path, dir_flags(), Mode::empty()) {
        Ok(fd) => Ok(fd),
        Err(rustix::io::Errno::NOTDIR) => {
            let flags = OFlags::PATH | OFlags::NOFOLLOW | OFlags::CLOEXEC;
            let link = rustix::fs::openat(dirfd, path, flags, Mode::empty())
                .ok()
                .and_then(|fd| File::from(fd).metadata().ok())
                .is_some_and(|m| m.file_type().is_symlink());
            let what = label.to_string();
            Err(if link {
                FolderError::Symlink { what }
            } else {
                FolderError::NotAFolder { what }
            })
        }
        Err(e) => Err(FolderError::from_os(label.to_string(), e)),
    }
}

/// `path` without a trailing `/` or `.` (which would make the kernel
/// follow a link as the last component).
fn plain(path: &Path) -> PathBuf {
    let p: PathBuf = path.components().collect();
    if p.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        p
    }
}

/// Refuses a name that is not one plain entry of a folder.
pub(crate) fn check_name(name: &str) -> Result<(), FolderError> {
    if name.is_empty() || name == "." || name == ".." || name.contains(['/', '\0']) {
        return Err(FolderError::BadName {
            what: format!("{name:?}"),
        });
    }
    Ok(())
}

impl Folder {
    /// Opens the existing folder `path`; `label` names it in errors ("the
    /// path folder"). A symbolic link as its last component is refused
    /// ([`FolderError::Symlink`]); links earlier in `path` are followed
    /// (they are the choice of whoever wrote the path).
    pub fn open(path: &Path, label: impl Into<String>) -> Result<Self, FolderError> {
        let label = label.into();
        let fd = open_dir(CWD, &plain(path), &label)?;
        Ok(Self { fd, label })
    }

    /// Opens the folder `path`, making it first when it does not exist
    /// (with `mode`, e.g. `0o700`, less the umask; missing parents with
    /// the default mode). The folder is made and opened relative to its
    /// parent's descriptor, so nothing can be swapped in between.
    pub fn open_or_make(
        path: &Path,
        label: impl Into<String>,
        mode: u32,
    ) -> Result<Self, FolderError> {
        let label = label.into();
        match Self::open(path, label.clone()) {
            Err(FolderError::NotFound { .. }) => {}
            other => return other,
        }
        let (parent, name) = Self::parent_of(path, &format!("the folder holding {label}"), true)?;
        parent.make_folder(&name, label, mode)
    }

    /// The folder that holds `path` (opened, links followed; made first
    /// with its parents when `make` is set), named `parent_label` in
    /// errors, and `path`'s last component.
    pub fn parent_of(
        path: &Path,
        parent_label: &str,
        make: bool,
    ) -> Result<(Folder, String), FolderError> {
        let path = plain(path);
        let name = match path.components().next_back() {
            Some(Component::Normal(n)) => n.to_str().map(str::to_string),
            _ => None,
        }
        .ok_or_else(|| FolderError::BadName {
            what: path.display().to_string(),
        })?;
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let parent_label = parent_label.to_string();
        if make {
            std::fs::create_dir_all(parent)
                .map_err(|e| FolderError::io(parent_label.clone(), e))?;
        }
        let fd = rustix::fs::openat(
            CWD,
            parent,
            OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC,
            Mode::empty(),
        )
        .map_err(|e| FolderError::from_os(parent_label.clone(), e))?;
        Ok((
            Folder {
                fd,
                label: parent_label,
            },
            name,
        ))
    }

    /// The folder `name` in this one, if it exists (a link refused).
    pub fn folder(
        &self,
        name: &str,
        label: impl Into<String>,
    ) -> Result<Option<Folder>, FolderError> {
        check_name(name)?;
        let label = label.into();
        match open_dir(&self.fd, Path::new(name), &label) {
            Ok(fd) => Ok(Some(Folder { fd, label })),
            Err(FolderError::NotFound { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The folder `name` in this one, made first (with `mode` less the
    /// umask) when it does not exist; a link refused.
    pub fn make_folder(
        &self,
        name: &str,
        label: impl Into<String>,
        mode: u32,
    ) -> Result<Folder, FolderError> {
        check_name(name)?;
        let label = label.into();
        match rustix::fs::mkdirat(&self.fd, name, Mode::from_raw_mode(mode)) {
            Ok(()) | Err(rustix::io::Errno::EXIST) => {}
            Err(e) => return Err(FolderError::from_os(label, e)),
        }
        let fd = open_dir(&self.fd, Path::new(name), &label)?;
        Ok(Folder { fd, label })
    }

    /// How errors name this folder.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// How errors name the file `name` in this folder.
    pub fn what(&self, name: &str) -> String {
        format!("{name} in {}", self.label)
    }

    pub(crate) fn fd(&self) -> BorrowedFd<'_> {
        self.fd.as_fd()
    }

    /// The folder's own metadata (its mode and owner), of the folder held
    /// open, whatever its path names now.
    pub fn metadata(&self) -> Result<Metadata, FolderError> {
        let what = || self.label.clone();
        let dup = self
            .fd
            .try_clone()
            .map_err(|e| FolderError::io(what(), e))?;
        File::from(dup)
            .metadata()
            .map_err(|e| FolderError::io(what(), e))
    }

    /// What `name` is, not following a link; `None` if there is no such
    /// entry.
    pub fn entry(&self, name: &str) -> Result<Option<Metadata>, FolderError> {
        check_name(name)?;
        let flags = OFlags::PATH | OFlags::NOFOLLOW | OFlags::CLOEXEC;
        match rustix::fs::openat(&self.fd, name, flags, Mode::empty()) {
            Ok(fd) => File::from(fd)
                .metadata()
                .map(Some)
                .map_err(|e| FolderError::io(self.what(name), e)),
            Err(rustix::io::Errno::NOENT) => Ok(None),
            Err(e) => Err(FolderError::from_os(self.what(name), e)),
        }
    }

    /// The folder's entries (without `.` and `..`), in no set order.
    pub fn entries(&self) -> Result<Vec<Entry>, FolderError> {
        let dir = rustix::fs::Dir::read_from(&self.fd)
            .map_err(|e| FolderError::from_os(self.label.clone(), e))?;
        let mut out = Vec::new();
        for e in dir {
            let e = e.map_err(|e| FolderError::from_os(self.label.clone(), e))?;
            let Ok(name) = e.file_name().to_str() else {
                continue;
            };
            if name == "." || name == ".." {
                continue;
            }
            // An entry removed since the listing is left out.
            if let Some(meta) = self.entry(name)? {
                out.push(Entry {
                    name: name.to_string(),
                    meta,
                });
            }
        }
        Ok(out)
    }

    /// Opens the file `name` for reading, if it exists: a symbolic link
    /// ([`FolderError::Symlink`]), anything but a regular file
    /// ([`FolderError::NotAFile`]) and a file with more than one name
    /// ([`FolderError::Linked`]) are refused. The metadata is of the file
    /// opened.
    pub fn open_file(&self, name: &str) -> Result<Option<(File, Metadata)>, FolderError> {
        check_name(name)?;
        let what = || self.what(name);
        // O_NONBLOCK: a planted pipe does not block the open.
        let flags =
            OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::NONBLOCK | OFlags::NOCTTY | OFlags::CLOEXEC;
        let f = match rustix::fs::openat(&self.fd, name, flags, Mode::empty()) {
            Ok(fd) => File::from(fd),
            Err(rustix::io::Errno::NOENT) => return Ok(None),
            Err(e) => return Err(FolderError::from_os(what(), e)),
        };
        let meta = f.metadata().map_err(|e| FolderError::io(what(), e))?;
        if !meta.is_file() {
            return Err(FolderError::NotAFile { what: what() });
        }
        if meta.nlink() > 1 {
            return Err(FolderError::Linked {
                what: what(),
                links: meta.nlink(),
            });
        }
        Ok(Some((f, meta)))
    }

    /// Reads the file `name` whole, as [`Folder::open_file`] opens it,
    /// refusing one of more than `max_bytes`; `None` if it does not exist.
    pub fn read(&self, name: &str, max_bytes: u64) -> Result<Option<Vec<u8>>, FolderError> {
        let Some((f, meta)) = self.open_file(name)? else {
            return Ok(None);
        };
        read_bounded(f, meta.len(), max_bytes, &self.what(name)).map(Some)
    }

    /// A fresh temporary file for `name` in this folder (file mode `mode`
    /// less the umask), to fill and then commit under `name`.
    pub fn temp(&self, name: &str, mode: u32) -> Result<TempFile<'_>, FolderError> {
        TempFile::new(self, name, mode)
    }

    /// Writes `bytes` as `name`, atomically, replacing the entry `name`
    /// (never writing through it: a planted file or link is replaced, the
    /// file it pointed at untouched).
    pub fn write(&self, name: &str, bytes: &[u8], mode: u32) -> Result<(), FolderError> {
        let mut t = self.temp(name, mode)?;
        t.write_all(bytes)?;
        t.commit()
    }

    /// Writes `bytes` as the new file `name`, atomically; refused
    /// ([`FolderError::Exists`]) when `name` exists.
    pub fn write_new(&self, name: &str, bytes: &[u8], mode: u32) -> Result<(), FolderError> {
        let mut t = self.temp(name, mode)?;
        t.write_all(bytes)?;
        t.commit_new()
    }

    /// Creates the new file `name` for writing, under its final name
    /// (`O_CREAT | O_EXCL | O_NOFOLLOW`, mode `mode` less the umask): for a
    /// file written as it grows, such as a recording, whose every whole
    /// part should survive the process. Refused ([`FolderError::Exists`])
    /// when `name` exists: nothing is ever written through or over it.
    pub fn create_new(&self, name: &str, mode: u32) -> Result<File, FolderError> {
        check_name(name)?;
        let flags =
            OFlags::WRONLY | OFlags::CREATE | OFlags::EXCL | OFlags::NOFOLLOW | OFlags::CLOEXEC;
        rustix::fs::openat(&self.fd, name, flags, Mode::from_raw_mode(mode))
            .map(File::from)
            .map_err(|e| FolderError::from_os(self.what(name), e))
    }

    /// Removes the entry `name` (not a folder); `false` if there was none.
    pub fn remove(&self, name: &str) -> Result<bool, FolderError> {
        check_name(name)?;
        match rustix::fs::unlinkat(&self.fd, name, AtFlags::empty()) {
            Ok(()) => Ok(true),
            Err(rustix::io::Errno::NOENT) => Ok(false),
            Err(e) => Err(FolderError::from_os(self.what(name), e)),
        }
    }

    /// Syncs the folder's entries to disk (best effort: some file systems
    /// refuse to sync a folder).
    pub fn sync(&self) {
        let _ = rustix::fs::fsync(&self.fd);
    }
}

/// Reads `f` (of `len` bytes when opened) whole, refusing more than
/// `max_bytes`, even if it grows while read.
fn read_bounded(f: File, len: u64, max_bytes: u64, what: &str) -> Result<Vec<u8>, FolderError> {
    let too_large = |len| FolderError::TooLarge {
        what: what.to_string(),
        len,
        max: max_bytes,
    };
    if len > max_bytes {
        return Err(too_large(len));
    }
    let mut bytes = Vec::new();
    f.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| FolderError::io(what.to_string(), e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}
