//! Folders held open by their descriptor, for files that someone else may
//! be able to plant things beside.
//!
//! A [`Folder`] is opened once (`openat` with `O_DIRECTORY | O_NOFOLLOW`:
//! its last component is never a symbolic link) and every later file
//! operation is relative to that descriptor, so that a folder renamed
//! away and replaced by a link after the start still receives the writes
//! (nothing lands in the link's target), and no check by path can be
//! raced by an open by path.
//!
//! - reading ([`Folder::open_file`], [`Folder::read`]) opens with
//!   `O_NOFOLLOW` and refuses a symbolic link, anything that is not a
//!   regular file, and a file with more than one name (`st_nlink > 1`: a
//!   hard link planted in the folder may be another name of a file
//!   outside it, which the program must neither show nor copy);
//! - writing ([`Folder::write`], [`Folder::temp`]) fills a fresh file
//!   under a random name made with `O_CREAT | O_EXCL | O_NOFOLLOW` in the
//!   same descriptor, syncs it, renames it over its name (`renameat`) and
//!   syncs the folder: a reader sees the old file or the new one, never a
//!   half-written one, and no planted file or link is written through;
//! - [`Folder::write_new`] never replaces an existing file
//!   (`renameat2` with `RENAME_NOREPLACE`).
//!
//! Errors name the file within the folder and the folder by its label
//! (for example "key.pem in the TLS folder out/tls"), never a file's
//! content.

mod error;
mod folder;
mod temp;

pub use error::FolderError;
pub use folder::{Entry, Folder};
pub use temp::TempFile;

#[cfg(test)]
mod tests;
