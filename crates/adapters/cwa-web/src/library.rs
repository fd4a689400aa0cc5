//! The folder of path files the GUI lists, edits and saves (`--paths`),
//! kept safe against whoever else can write into it:
//!
//! - names are 1–64 of `A–Z a–z 0–9 _ -` (no separators, no dots);
//! - the folder is opened once, when the server starts (or when the first
//!   save makes it), and every file is named relative to that descriptor
//!   ([`cwa_folder::Folder`]): a folder renamed away and replaced by a
//!   symbolic link afterwards still gets the saves, and nothing lands in
//!   the link's target;
//! - a symbolic link, as the folder or as a file, is refused, never
//!   followed; so is a file with more than one name (a hard link, which
//!   may be another name of a file outside the folder): it is neither
//!   read, nor listed, nor copied into a backup, and a save over it is
//!   refused with the file's name;
//! - a save writes a temporary file with a random name created with
//!   `O_EXCL` in the same folder, syncs it and renames it over the file
//!   (the previous version, a single-name regular file, kept as
//!   `NAME.toml.bak`, written the same way): a planted file or link
//!   under a predictable name cannot be written through;
//! - an error never shows a file's content, nor the folder's absolute path
//!   (clients see names only);
//! - a quota: at most [`MAX_FILES`] files and [`MAX_BYTES`] bytes in the
//!   folder, each file at most [`MAX_FILE_BYTES`].

use cwa_folder::{Folder, FolderError};
use cwa_path::{PathFile, PathFormat};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use thiserror::Error;

/// Files the folder may hold.
pub const MAX_FILES: usize = 1000;
/// Bytes the folder may hold (64 MiB).
pub const MAX_BYTES: u64 = 64 * 1024 * 1024;
/// Bytes one path file may have (4 MiB: 10 000 control points take about
/// 0.5 MB).
pub const MAX_FILE_BYTES: u64 = 4 * 1024 * 1024;

/// How errors name the folder (never by its absolute path).
const LABEL: &str = "the path folder";

/// Why a library request failed; every message names files by their names
/// in the folder only.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum LibraryError {
    /// A name outside the rule.
    #[error(
        "name {0:?}: use 1 to 64 letters, digits, '_' or '-', starting with a letter or digit"
    )]
    BadName(String),
    /// No such path.
    #[error("no path {0:?} in the path folder")]
    NotFound(String),
    /// A symbolic link where a file or the folder should be.
    #[error("{0} is a symbolic link: refused")]
    Symlink(String),
    /// A file with more than one name (a hard link): the whole message.
    #[error("{0}")]
    Linked(String),
    /// Something that is not a regular file, or too large.
    #[error("{0}")]
    NotAFile(String),
    /// A file that does not parse (where, never what it holds).
    #[error("{file} is not a valid path file (line {line}, column {column})")]
    Invalid {
        /// The file's name.
        file: String,
        /// 1-based line of the fault.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// The quota would be passed.
    #[error("{0}")]
    Quota(String),
    /// The file system refused (the operation and the error kind).
    #[error("{0}")]
    Io(String),
}

impl From<FolderError> for LibraryError {
    fn from(e: FolderError) -> Self {
        match e {
            FolderError::Symlink { what } => Self::Symlink(what),
            FolderError::Linked { .. } => Self::Linked(e.to_string()),
            FolderError::NotAFile { .. }
            | FolderError::NotAFolder { .. }
            | FolderError::TooLarge { .. }
            | FolderError::BadName { .. } => Self::NotAFile(e.to_string()),
            FolderError::NotFound { what } => Self::Io(format!(
                "{what} is gone (removed since the server started?)"
            )),
            FolderError::Exists { .. } => Self::Io(e.to_string()),
            // The kind only: the OS's message may hold a path.
            FolderError::Io { what, source } => Self::Io(format!("{what}: {}", source.kind())),
        }
    }
}

/// Checks a path's name (see the module's docs).
pub fn check_name(name: &str) -> Result<(), LibraryError> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        && name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric());
    if ok {
        Ok(())
    } else {
        Err(LibraryError::BadName(name.to_string()))
    }
}

/// 1-based line and column of byte `offset` in `text` (an offset inside
/// a character counts from that character's start).
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut at = offset.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// The folder as the library holds it.
#[derive(Debug)]
enum Held {
    /// Open.
    Open(Arc<Folder>),
    /// Missing at the start: made by the first save.
    Missing,
    /// Refused at the start (a link, not a folder): every request says why.
    Refused(LibraryError),
}

/// The library in one folder.
#[derive(Debug)]
pub struct PathLibrary {
    dir: PathBuf,
    held: Mutex<Held>,
}

/// Whether `meta` is a regular file with one name (not a link of either
/// kind).
fn single_file(meta: &std::fs::Metadata) -> bool {
    meta.file_type().is_file() && meta.nlink() == 1
}

impl PathLibrary {
    /// The library in `dir`, opened now (made by the first save if it
    /// does not exist yet; refused, on every request, if it is a link or
    /// not a folder).
    pub fn new(dir: PathBuf) -> Self {
        let held = match Folder::open(&dir, LABEL) {
            Ok(f) => Held::Open(Arc::new(f)),
            Err(FolderError::NotFound { .. }) => Held::Missing,
            Err(e) => Held::Refused(e.into()),
        };
        Self {
            dir,
            held: Mutex::new(held),
        }
    }

    /// The folder; `None` if it does not exist yet. With `make`, a missing
    /// folder is made (and then held).
    fn folder(&self, make: bool) -> Result<Option<Arc<Folder>>, LibraryError> {
        let mut held = self
            .held
            .lock()
            .map_err(|_| LibraryError::Io(format!("{LABEL}: an earlier request failed")))?;
        match &*held {
            Held::Open(f) => return Ok(Some(f.clone())),
            Held::Refused(e) => return Err(e.clone()),
            Held::Missing => {}
        }
        let opened = if make {
            Folder::open_or_make(&self.dir, LABEL, 0o755)
        } else {
            Folder::open(&self.dir, LABEL)
        };
        match opened {
            Ok(f) => {
                let f = Arc::new(f);
                *held = Held::Open(f.clone());
                Ok(Some(f))
            }
            Err(FolderError::NotFound { .. }) if !make => Ok(None),
            Err(e) => Err(e.into()),
        }
    }

    /// The names of the path files (`NAME.toml` or `NAME.json` with a good
    /// name; links of either kind and other entries left out), sorted.
    pub fn list(&self) -> Result<Vec<String>, LibraryError> {
        let Some(dir) = self.folder(false)? else {
            return Ok(Vec::new());
        };
        let mut names = Vec::new();
        for e in dir.entries()? {
            let p = Path::new(&e.name);
            let is_path = p
                .extension()
                .and_then(|x| x.to_str())
                .and_then(PathFormat::from_extension)
                .is_some();
            if let (true, true, Some(stem)) = (
                single_file(&e.meta),
                is_path,
                p.file_stem().and_then(|s| s.to_str()),
            ) {
                if check_name(stem).is_ok() {
                    names.push(stem.to_string());
                }
            }
        }
        names.sort();
        names.dedup();
        Ok(names)
    }

    /// Reads the path `name` (`NAME.toml`, else `NAME.json`).
    pub fn read(&self, name: &str) -> Result<PathFile, LibraryError> {
        check_name(name)?;
        let Some(dir) = self.folder(false)? else {
            return Err(LibraryError::NotFound(name.into()));
        };
        for format in [PathFormat::Toml, PathFormat::Json] {
            let ext = match format {
                PathFormat::Toml => "toml",
                PathFormat::Json => "json",
            };
            let file = format!("{name}.{ext}");
            let Some(bytes) = dir.read(&file, MAX_FILE_BYTES)? else {
                continue;
            };
            return parse(&file, format, bytes);
        }
        Err(LibraryError::NotFound(name.into()))
    }

    /// Files and bytes in the folder now, leaving out `except`.
    fn usage(dir: &Folder, except: &[String]) -> Result<(usize, u64), LibraryError> {
        let (mut files, mut bytes) = (0usize, 0u64);
        for e in dir.entries()? {
            if except.contains(&e.name) {
                continue;
            }
            files += 1;
            bytes += e.meta.len();
        }
        Ok((files, bytes))
    }

    /// Saves `text` as `NAME.toml` (see the module's docs for how); the
    /// previous version, if any, is kept as `NAME.toml.bak`.
    pub fn save(&self, name: &str, text: &str) -> Result<(), LibraryError> {
        check_name(name)?;
        let Some(dir) = self.folder(true)? else {
            return Err(LibraryError::Io(format!("{LABEL} could not be made")));
        };
        let file = format!("{name}.toml");
        let bak = format!("{file}.bak");
        for f in [&file, &bak] {
            match dir.entry(f)? {
                Some(m) if m.file_type().is_symlink() => {
                    return Err(LibraryError::Symlink(dir.what(f)))
                }
                Some(m) if !m.is_file() => {
                    return Err(LibraryError::NotAFile(format!(
                        "{} is not a regular file",
                        dir.what(f)
                    )))
                }
                _ => {}
            }
        }
        // Read by descriptor: a link of either kind is refused here, so
        // the backup only ever holds the folder's own file.
        let old = dir.read(&file, MAX_FILE_BYTES)?;
        let (files, bytes) = Self::usage(&dir, &[file.clone(), bak.clone()])?;
        let adding = text.len() as u64 + old.as_ref().map_or(0, |o| o.len() as u64);
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(LibraryError::Quota(format!(
                "the path file would have {} bytes; at most {MAX_FILE_BYTES}",
                text.len()
            )));
        }
        if files + 2 > MAX_FILES || bytes + adding > MAX_BYTES {
            return Err(LibraryError::Quota(format!(
                "the path folder is full ({files} files, {bytes} bytes; at most {MAX_FILES} \
                 files and {MAX_BYTES} bytes): remove some"
            )));
        }
        if let Some(old) = old {
            dir.write(&bak, &old, 0o644)?;
        }
        dir.write(&file, text.as_bytes(), 0o644)?;
        Ok(())
    }
}

/// Parses the bytes of `file` as a path file of `format`; an error says
/// where, never what the file holds.
fn parse(file: &str, format: PathFormat, bytes: Vec<u8>) -> Result<PathFile, LibraryError> {
    let text = String::from_utf8(bytes).map_err(|e| {
        let (line, column) = line_col(
            &String::from_utf8_lossy(e.as_bytes()),
            e.utf8_error().valid_up_to(),
        );
        LibraryError::Invalid {
            file: file.to_string(),
            line,
            column,
        }
    })?;
    match format {
        PathFormat::Toml => toml::from_str::<PathFile>(&text).map_err(|e| {
            let (line, column) = line_col(&text, e.span().map_or(0, |s| s.start));
            LibraryError::Invalid {
                file: file.to_string(),
                line,
                column,
            }
        }),
        PathFormat::Json => {
            serde_json::from_str::<PathFile>(&text).map_err(|e| LibraryError::Invalid {
                file: file.to_string(),
                line: e.line(),
                column: e.column(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder for `name` (removed when its guard drops, so a
    /// failing test leaks nothing) and the path the test uses.
    fn temp(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let d = tempfile::Builder::new()
            .prefix(&format!("cwa-web-lib-{name}-"))
            .tempdir()
            .unwrap();
        let p = d.path().to_path_buf();
        (d, p)
    }

    const GOOD: &str = "control_points = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]\n";

    #[test]
    fn saves_keep_a_backup_and_reads_refuse_links() {
        let (_d_guard, d) = temp("links");
        let lib = PathLibrary::new(d.join("paths"));
        assert_eq!(lib.list().unwrap(), Vec::<String>::new());
        lib.save("p1", GOOD).unwrap();
        lib.save("p1", &GOOD.replace("2.0", "3.0")).unwrap();
        assert_eq!(
            std::fs::read_to_string(d.join("paths/p1.toml.bak")).unwrap(),
            GOOD
        );
        assert_eq!(lib.read("p1").unwrap().control_points[2], [3.0, 0.0]);
        // A secret beside the folder, linked in as a path name.
        let secret = d.join("secret.txt");
        std::fs::write(&secret, "password = hunter2\n").unwrap();
        std::os::unix::fs::symlink(&secret, d.join("paths/leak.toml")).unwrap();
        let e = lib.read("leak").unwrap_err();
        assert_eq!(
            e,
            LibraryError::Symlink("leak.toml in the path folder".into())
        );
        assert!(!e.to_string().contains("hunter2"));
        assert!(!lib.list().unwrap().contains(&"leak".to_string()));
        // Saving over the link is refused, and the secret untouched.
        assert!(matches!(
            lib.save("leak", GOOD),
            Err(LibraryError::Symlink(_))
        ));
        assert_eq!(
            std::fs::read_to_string(&secret).unwrap(),
            "password = hunter2\n"
        );
        // The folder itself a link: refused.
        std::os::unix::fs::symlink(d.join("paths"), d.join("linked")).unwrap();
        let lib2 = PathLibrary::new(d.join("linked"));
        assert!(matches!(lib2.list(), Err(LibraryError::Symlink(_))));
        assert!(matches!(
            lib2.save("x", GOOD),
            Err(LibraryError::Symlink(_))
        ));
    }

    #[test]
    fn a_planted_hard_link_is_neither_read_nor_backed_up() {
        let (_d_guard, d) = temp("hardlink");
        let lib = PathLibrary::new(d.join("paths"));
        lib.save("p1", GOOD).unwrap();
        let secret = d.join("secret.toml");
        let bytes = "control_points = [[0.0, 0.0], [9.0, 9.0]]\npassword = \"hunter2\"\n";
        std::fs::write(&secret, bytes).unwrap();
        // Planted under a new name, and over the name of a saved path.
        std::fs::hard_link(&secret, d.join("paths/leak.toml")).unwrap();
        std::fs::remove_file(d.join("paths/p1.toml")).unwrap();
        std::fs::hard_link(&secret, d.join("paths/p1.toml")).unwrap();
        for name in ["leak", "p1"] {
            let e = lib.read(name).unwrap_err();
            let text = e.to_string();
            assert!(matches!(e, LibraryError::Linked(_)), "{text}");
            assert!(
                text.contains(&format!("{name}.toml in the path folder"))
                    && text.contains("3 names"),
                "{text}"
            );
            assert!(!text.contains("hunter2") && !text.contains(&d.display().to_string()));
            let e = lib.save(name, GOOD).unwrap_err();
            assert!(matches!(e, LibraryError::Linked(_)), "{e}");
        }
        assert_eq!(lib.list().unwrap(), Vec::<String>::new());
        assert_eq!(std::fs::read_to_string(&secret).unwrap(), bytes);
        assert!(!d.join("paths/leak.toml.bak").exists());
        assert!(!d.join("paths/p1.toml.bak").exists());
    }

    #[test]
    fn a_folder_swapped_for_a_link_after_the_start_keeps_the_saves() {
        let (_d_guard, d) = temp("swapped");
        std::fs::create_dir_all(d.join("paths")).unwrap();
        let lib = PathLibrary::new(d.join("paths"));
        let elsewhere = d.join("elsewhere");
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::fs::rename(d.join("paths"), d.join("moved")).unwrap();
        std::os::unix::fs::symlink(&elsewhere, d.join("paths")).unwrap();
        lib.save("p2", GOOD).unwrap();
        assert_eq!(
            std::fs::read_to_string(d.join("moved/p2.toml")).unwrap(),
            GOOD
        );
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
        assert_eq!(lib.list().unwrap(), vec!["p2".to_string()]);
        // A server started now refuses the link.
        let e = PathLibrary::new(d.join("paths")).list().unwrap_err();
        assert!(matches!(e, LibraryError::Symlink(_)), "{e}");
    }

    #[test]
    fn a_planted_temporary_name_is_not_written_through() {
        let (_d_guard, d) = temp("planted");
        let lib = PathLibrary::new(d.join("paths"));
        lib.save("p1", GOOD).unwrap();
        let victim = d.join("victim.txt");
        std::fs::write(&victim, "keep me").unwrap();
        // Every name the old writer would have used.
        for n in [
            format!(".p1.toml.tmp-{}.toml", std::process::id()),
            ".p1.toml.tmp".to_string(),
        ] {
            std::os::unix::fs::symlink(&victim, d.join("paths").join(n)).unwrap();
        }
        lib.save("p1", &GOOD.replace("2.0", "5.0")).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        assert_eq!(lib.read("p1").unwrap().control_points[2], [5.0, 0.0]);
    }

    #[test]
    fn parse_errors_say_where_never_what() {
        let (_d_guard, d) = temp("parse");
        std::fs::write(
            d.join("bad.toml"),
            "control_points = [[0.0, 0.0]]\ntoken = \"s3cr3t\"\n",
        )
        .unwrap();
        std::fs::write(
            d.join("bad2.json"),
            "{\"control_points\": [[0, \"s3cr3t\"]]}",
        )
        .unwrap();
        let lib = PathLibrary::new(d.clone());
        for (name, file) in [("bad", "bad.toml"), ("bad2", "bad2.json")] {
            let e = lib.read(name).unwrap_err();
            let text = e.to_string();
            assert!(
                matches!(&e, LibraryError::Invalid { file: f, .. } if f == file),
                "{text}"
            );
            assert!(
                !text.contains("s3cr3t") && !text.contains(&d.display().to_string()),
                "{text}"
            );
        }
        assert!(matches!(
            lib.read("bad").unwrap_err(),
            LibraryError::Invalid { line: 2, .. }
        ));
    }

    #[test]
    fn positions_inside_a_character_do_not_panic() {
        assert_eq!(line_col("é\nx", 1), (1, 1));
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
        assert_eq!(line_col("ab", 99), (1, 3));
    }

    #[test]
    fn the_quota_holds() {
        let (_d_guard, d) = temp("quota");
        let lib = PathLibrary::new(d.clone());
        for i in 0..(MAX_FILES - 1) {
            std::fs::write(d.join(format!("f{i}.txt")), "").unwrap();
        }
        let e = lib.save("one-more", GOOD).unwrap_err();
        assert!(matches!(e, LibraryError::Quota(_)), "{e}");
        assert!(!d.join("one-more.toml").exists());
        let big = "x".repeat(MAX_FILE_BYTES as usize + 1);
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        assert!(matches!(lib.save("big", &big), Err(LibraryError::Quota(_))));
    }
}
