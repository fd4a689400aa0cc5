//! The folder's rules, tried with the things someone could plant in it.

use crate::{Folder, FolderError};
use std::os::unix::fs::MetadataExt;

fn folder() -> (tempfile::TempDir, Folder) {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("f")).unwrap();
    let f = Folder::open(&d.path().join("f"), "the test folder").unwrap();
    (d, f)
}

#[test]
fn a_hard_link_is_refused_by_name_and_its_bytes_never_read() {
    let (d, f) = folder();
    let outside = d.path().join("secret");
    std::fs::write(&outside, "password = hunter2\n").unwrap();
    std::fs::hard_link(&outside, d.path().join("f/p.toml")).unwrap();
    let e = f.read("p.toml", 1024).unwrap_err();
    assert!(
        matches!(&e, FolderError::Linked { links: 2, what } if what == "p.toml in the test folder"),
        "{e}"
    );
    let text = e.to_string();
    assert!(
        text.contains("p.toml") && text.contains("2 names"),
        "{text}"
    );
    assert!(!text.contains("hunter2"), "{text}");
    // Writing over the name replaces the entry, never the linked file.
    f.write("p.toml", b"new", 0o644).unwrap();
    assert_eq!(std::fs::read(&outside).unwrap(), b"password = hunter2\n");
    assert_eq!(std::fs::metadata(&outside).unwrap().nlink(), 1);
    assert_eq!(f.read("p.toml", 1024).unwrap().unwrap(), b"new");
}

#[test]
fn links_pipes_and_folders_are_not_files() {
    let (d, f) = folder();
    std::fs::write(d.path().join("target"), "x").unwrap();
    std::os::unix::fs::symlink(d.path().join("target"), d.path().join("f/link")).unwrap();
    assert!(matches!(
        f.read("link", 10),
        Err(FolderError::Symlink { .. })
    ));
    std::fs::create_dir(d.path().join("f/sub")).unwrap();
    assert!(matches!(
        f.read("sub", 10),
        Err(FolderError::NotAFile { .. })
    ));
    let fifo = d.path().join("f/pipe");
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(status.success());
    assert!(matches!(
        f.read("pipe", 10),
        Err(FolderError::NotAFile { .. })
    ));
    assert!(f.read("missing", 10).unwrap().is_none());
    assert!(matches!(
        f.read("../target", 10),
        Err(FolderError::BadName { .. })
    ));
    // The link's entry is described as a link, not followed.
    let entries = f.entries().unwrap();
    let link = entries.iter().find(|e| e.name == "link").unwrap();
    assert!(link.meta.file_type().is_symlink());
}

#[test]
fn a_large_file_is_refused_before_it_is_read() {
    let (d, f) = folder();
    std::fs::write(d.path().join("f/big"), vec![b'x'; 101]).unwrap();
    assert!(matches!(
        f.read("big", 100),
        Err(FolderError::TooLarge {
            len: 101,
            max: 100,
            ..
        })
    ));
    assert_eq!(f.read("big", 101).unwrap().unwrap().len(), 101);
}

#[test]
fn a_folder_swapped_for_a_link_keeps_the_writes() {
    let (d, f) = folder();
    let elsewhere = d.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    std::fs::rename(d.path().join("f"), d.path().join("moved")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, d.path().join("f")).unwrap();
    f.write("a.toml", b"kept", 0o644).unwrap();
    assert_eq!(
        std::fs::read(d.path().join("moved/a.toml")).unwrap(),
        b"kept"
    );
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    // Opened anew, the link is refused.
    let e = Folder::open(&d.path().join("f"), "the test folder").unwrap_err();
    assert!(matches!(e, FolderError::Symlink { .. }), "{e}");
    let e = Folder::open(&d.path().join("f/"), "the test folder").unwrap_err();
    assert!(matches!(e, FolderError::Symlink { .. }), "{e}");
}

#[test]
fn writes_are_atomic_and_leave_no_temporary_file() {
    let (d, f) = folder();
    f.write("a.toml", b"one", 0o600).unwrap();
    f.write("a.toml", b"two", 0o600).unwrap();
    assert_eq!(std::fs::read(d.path().join("f/a.toml")).unwrap(), b"two");
    let mode = std::fs::metadata(d.path().join("f/a.toml")).unwrap().mode() & 0o777;
    assert_eq!(mode, 0o600);
    let e = f.write_new("a.toml", b"three", 0o600).unwrap_err();
    assert!(matches!(e, FolderError::Exists { .. }), "{e}");
    assert_eq!(std::fs::read(d.path().join("f/a.toml")).unwrap(), b"two");
    {
        let mut t = f.temp("b.toml", 0o600).unwrap();
        t.write_all(b"never committed").unwrap();
    }
    let names: Vec<String> = f.entries().unwrap().into_iter().map(|e| e.name).collect();
    assert_eq!(names, vec!["a.toml".to_string()]);
}

#[test]
fn a_missing_folder_is_made_without_following_a_planted_link() {
    let d = tempfile::tempdir().unwrap();
    let f = Folder::open_or_make(&d.path().join("a/b"), "the made folder", 0o700).unwrap();
    assert!(f.metadata().unwrap().is_dir());
    let mode = std::fs::metadata(d.path().join("a/b")).unwrap().mode() & 0o777;
    assert_eq!(mode & 0o077, 0);
    let target = d.path().join("target");
    std::fs::create_dir(&target).unwrap();
    std::os::unix::fs::symlink(&target, d.path().join("a/c")).unwrap();
    let e = Folder::open_or_make(&d.path().join("a/c"), "the made folder", 0o700).unwrap_err();
    assert!(matches!(e, FolderError::Symlink { .. }), "{e}");
    let sub = f.make_folder("s", "the sub-folder", 0o755).unwrap();
    sub.write("x", b"1", 0o644).unwrap();
    assert_eq!(std::fs::read(d.path().join("a/b/s/x")).unwrap(), b"1");
}

#[test]
fn a_new_file_is_made_under_its_name_and_never_over_or_through_one() {
    use std::io::Write;
    let (d, f) = folder();
    let mut file = f.create_new("session.mcap", 0o600).unwrap();
    file.write_all(b"first").unwrap();
    drop(file);
    assert_eq!(
        std::fs::read(d.path().join("f/session.mcap")).unwrap(),
        b"first"
    );
    // A second session into the same folder does not overwrite it.
    let e = f.create_new("session.mcap", 0o600).unwrap_err();
    assert!(matches!(e, FolderError::Exists { .. }), "{e}");
    assert_eq!(
        std::fs::read(d.path().join("f/session.mcap")).unwrap(),
        b"first"
    );
    // A planted link is not written through.
    let outside = d.path().join("outside");
    std::os::unix::fs::symlink(&outside, d.path().join("f/other.mcap")).unwrap();
    assert!(f.create_new("other.mcap", 0o600).is_err());
    assert!(!outside.exists());
}
