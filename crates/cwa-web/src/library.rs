//! The folder of path files the GUI lists, edits and saves (`--paths`),
//! kept safe against whoever else can write into it:
//!
//! - names are 1–64 of `A–Z a–z 0–9 _ -` (no separators, no dots);
//! - a symbolic link, as the folder or as a file, is refused, never
//!   followed (files are opened with `O_NOFOLLOW`);
//! - a save writes a temporary file with a random name created with
//!   `O_EXCL` in the same folder, syncs it and renames it over the file
//!   (the previous version kept as `NAME.toml.bak`, written the same way):
//!   a planted file or link under a predictable name cannot be written
//!   through;
//! - an error never shows a file's content, nor the folder's absolute path
//!   (clients see names only);
//! - a quota: at most [`MAX_FILES`] files and [`MAX_BYTES`] bytes in the
//!   folder, each file at most [`MAX_FILE_BYTES`].

use cwa_path::{PathFile, PathFormat};
use std::io::{Read, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Files the folder may hold.
pub const MAX_FILES: usize = 1000;
/// Bytes the folder may hold (64 MiB).
pub const MAX_BYTES: u64 = 64 * 1024 * 1024;
/// Bytes one path file may have (4 MiB: 10 000 control points take about
/// 0.5 MB).
pub const MAX_FILE_BYTES: u64 = 4 * 1024 * 1024;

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

fn io(what: &str, e: &std::io::Error) -> LibraryError {
    if e.raw_os_error() == Some(libc::ELOOP) {
        return LibraryError::Symlink(what.to_string());
    }
    LibraryError::Io(format!("{what}: {}", e.kind()))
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

/// The library in one folder.
#[derive(Debug, Clone)]
pub struct PathLibrary {
    dir: PathBuf,
}

impl PathLibrary {
    /// The library in `dir` (created on the first save).
    pub fn new(dir: PathBuf) -> Self {
        Self { dir }
    }

    /// The folder, refused if it is a symbolic link; `None` if it does not
    /// exist yet.
    fn folder(&self) -> Result<Option<&Path>, LibraryError> {
        match std::fs::symlink_metadata(&self.dir) {
            Ok(m) if m.file_type().is_symlink() => {
                Err(LibraryError::Symlink("the path folder".into()))
            }
            Ok(m) if m.is_dir() => Ok(Some(&self.dir)),
            Ok(_) => Err(LibraryError::NotAFile(
                "the path folder is not a folder".into(),
            )),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(io("the path folder", &e)),
        }
    }

    /// The names of the path files (`NAME.toml` or `NAME.json` with a good
    /// name; links and other entries left out), sorted.
    pub fn list(&self) -> Result<Vec<String>, LibraryError> {
        let Some(dir) = self.folder()? else {
            return Ok(Vec::new());
        };
        let mut names = Vec::new();
        for e in std::fs::read_dir(dir)
            .map_err(|e| io("the path folder", &e))?
            .flatten()
        {
            let regular = e.file_type().is_ok_and(|t| t.is_file());
            let p = e.path();
            let is_path = p
                .extension()
                .and_then(|x| x.to_str())
                .and_then(PathFormat::from_extension)
                .is_some();
            if let (true, true, Some(stem)) =
                (regular, is_path, p.file_stem().and_then(|s| s.to_str()))
            {
                if check_name(stem).is_ok() {
                    names.push(stem.to_string());
                }
            }
        }
        names.sort();
        names.dedup();
        Ok(names)
    }

    /// Opens `file` (a name in the folder) for reading without following a
    /// link, and reads it whole if it is a regular file within the bound.
    fn read_bytes(&self, dir: &Path, file: &str) -> Result<Option<Vec<u8>>, LibraryError> {
        let f = match std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
            .open(dir.join(file))
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io(file, &e)),
        };
        let meta = f.metadata().map_err(|e| io(file, &e))?;
        if !meta.is_file() {
            return Err(LibraryError::NotAFile(format!(
                "{file} is not a regular file"
            )));
        }
        if meta.len() > MAX_FILE_BYTES {
            return Err(LibraryError::NotAFile(format!(
                "{file} has {} bytes; a path file has at most {MAX_FILE_BYTES}",
                meta.len()
            )));
        }
        let mut bytes = Vec::new();
        f.take(MAX_FILE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| io(file, &e))?;
        Ok(Some(bytes))
    }

    /// Reads the path `name` (`NAME.toml`, else `NAME.json`).
    pub fn read(&self, name: &str) -> Result<PathFile, LibraryError> {
        check_name(name)?;
        let Some(dir) = self.folder()? else {
            return Err(LibraryError::NotFound(name.into()));
        };
        for format in [PathFormat::Toml, PathFormat::Json] {
            let ext = match format {
                PathFormat::Toml => "toml",
                PathFormat::Json => "json",
            };
            let file = format!("{name}.{ext}");
            let Some(bytes) = self.read_bytes(dir, &file)? else {
                continue;
            };
            let text = String::from_utf8(bytes).map_err(|e| {
                let (line, column) = line_col(
                    &String::from_utf8_lossy(e.as_bytes()),
                    e.utf8_error().valid_up_to(),
                );
                LibraryError::Invalid {
                    file: file.clone(),
                    line,
                    column,
                }
            })?;
            let invalid = |offset: usize| {
                let (line, column) = line_col(&text, offset);
                LibraryError::Invalid {
                    file: file.clone(),
                    line,
                    column,
                }
            };
            return match format {
                PathFormat::Toml => toml::from_str::<PathFile>(&text)
                    .map_err(|e| invalid(e.span().map_or(0, |s| s.start))),
                PathFormat::Json => {
                    serde_json::from_str::<PathFile>(&text).map_err(|e| LibraryError::Invalid {
                        file: file.clone(),
                        line: e.line(),
                        column: e.column(),
                    })
                }
            };
        }
        Err(LibraryError::NotFound(name.into()))
    }

    /// Files and bytes in the folder now, leaving out `except`.
    fn usage(&self, dir: &Path, except: &[String]) -> Result<(usize, u64), LibraryError> {
        let (mut files, mut bytes) = (0usize, 0u64);
        for e in std::fs::read_dir(dir)
            .map_err(|e| io("the path folder", &e))?
            .flatten()
        {
            if except.iter().any(|x| e.file_name() == x.as_str()) {
                continue;
            }
            files += 1;
            bytes += e.metadata().map_or(0, |m| m.len());
        }
        Ok((files, bytes))
    }

    /// Saves `text` as `NAME.toml` (see the module's docs for how); the
    /// previous version, if any, is kept as `NAME.toml.bak`.
    pub fn save(&self, name: &str, text: &str) -> Result<(), LibraryError> {
        check_name(name)?;
        if self.folder()?.is_none() {
            std::fs::create_dir_all(&self.dir).map_err(|e| io("the path folder", &e))?;
        }
        let Some(dir) = self.folder()? else {
            return Err(LibraryError::Io("the path folder could not be made".into()));
        };
        let file = format!("{name}.toml");
        let bak = format!("{file}.bak");
        for f in [&file, &bak] {
            match std::fs::symlink_metadata(dir.join(f)) {
                Ok(m) if m.file_type().is_symlink() => {
                    return Err(LibraryError::Symlink(f.clone()))
                }
                Ok(m) if !m.is_file() => {
                    return Err(LibraryError::NotAFile(format!("{f} is not a regular file")))
                }
                _ => {}
            }
        }
        let old = self.read_bytes(dir, &file)?;
        let (files, bytes) = self.usage(dir, &[file.clone(), bak.clone()])?;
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
            write_new_then_rename(dir, &bak, &old)?;
        }
        write_new_then_rename(dir, &file, text.as_bytes())
    }
}

/// Writes `bytes` to a fresh temporary file (random name, `O_EXCL`) in
/// `dir`, syncs it, renames it to `file` and syncs the folder.
fn write_new_then_rename(dir: &Path, file: &str, bytes: &[u8]) -> Result<(), LibraryError> {
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{file}."))
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| io(file, &e))?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .map_err(|e| io(file, &e))?;
    tmp.persist(dir.join(file))
        .map_err(|e| io(file, &e.error))?;
    let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cwa-web-lib-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const GOOD: &str = "control_points = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]\n";

    #[test]
    fn saves_keep_a_backup_and_reads_refuse_links() {
        let d = temp("links");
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
        assert_eq!(e, LibraryError::Symlink("leak.toml".into()));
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
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn a_planted_temporary_name_is_not_written_through() {
        let d = temp("planted");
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
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn parse_errors_say_where_never_what() {
        let d = temp("parse");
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
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn positions_inside_a_character_do_not_panic() {
        assert_eq!(line_col("é\nx", 1), (1, 1));
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
        assert_eq!(line_col("ab", 99), (1, 3));
    }

    #[test]
    fn the_quota_holds() {
        let d = temp("quota");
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
        let _ = std::fs::remove_dir_all(d);
    }
}
