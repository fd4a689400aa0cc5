//! Why a folder or a file in it was refused.

use thiserror::Error;

/// Why a folder or one of its files was refused. `what` names the file
/// and its folder ("p1.toml in the path folder"), or the folder alone.
#[derive(Debug, Error)]
pub enum FolderError {
    /// A symbolic link where a file or a folder should be.
    #[error("{what} is a symbolic link: refused, links are not followed here")]
    Symlink {
        /// The file or folder.
        what: String,
    },
    /// A file with more than one name (hard links).
    #[error(
        "{what} has {links} names (hard links): refused, since another of its names may be \
         a file outside the folder; a file here must have exactly one name"
    )]
    Linked {
        /// The file.
        what: String,
        /// How many names it has (`st_nlink`).
        links: u64,
    },
    /// Something that is not a regular file (a folder, a device, a pipe).
    #[error("{what} is not a regular file")]
    NotAFile {
        /// The entry.
        what: String,
    },
    /// Something that is not a folder.
    #[error("{what} is not a folder")]
    NotAFolder {
        /// The entry.
        what: String,
    },
    /// A file larger than its reader takes.
    #[error("{what} has {len} bytes; at most {max} are read")]
    TooLarge {
        /// The file.
        what: String,
        /// Its size, bytes.
        len: u64,
        /// The bound, bytes.
        max: u64,
    },
    /// A file that is to be made new exists already.
    #[error("{what} exists already: it is not replaced")]
    Exists {
        /// The file.
        what: String,
    },
    /// A folder that does not exist.
    #[error("{what} does not exist")]
    NotFound {
        /// The folder.
        what: String,
    },
    /// A name that is not one entry of the folder (empty, `.`, `..`, or
    /// holding a `/`).
    #[error("{what}: not a plain file name")]
    BadName {
        /// The name.
        what: String,
    },
    /// The operating system refused.
    #[error("{what}: {source}")]
    Io {
        /// The file or folder, and what was done to it.
        what: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

impl FolderError {
    /// The error for `err` from an operation on `what`: a refused link
    /// (`ELOOP` under `O_NOFOLLOW`) and a missing folder get their own
    /// variants.
    pub(crate) fn from_os(what: String, err: rustix::io::Errno) -> Self {
        match err {
            rustix::io::Errno::LOOP => Self::Symlink { what },
            rustix::io::Errno::NOTDIR => Self::NotAFolder { what },
            rustix::io::Errno::NOENT => Self::NotFound { what },
            rustix::io::Errno::EXIST => Self::Exists { what },
            e => Self::Io {
                what,
                source: std::io::Error::from(e),
            },
        }
    }

    /// The error for a failed read, write or sync of `what`.
    pub(crate) fn io(what: String, source: std::io::Error) -> Self {
        Self::Io { what, source }
    }

    /// Whether this says that a file or folder does not exist.
    pub fn is_not_found(&self) -> bool {
        matches!(self, Self::NotFound { .. })
    }
}
