//! The rules of the layout, kept by tests: the floors of ARCHITECTURE.md
//! are the folders `cargo metadata` finds the crates in, no dependency
//! points up a floor, and the binary stays thin.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../..")
}

/// ARCHITECTURE.md's crate table: (floor, crate) in the order listed, the
/// floors from the bottom up.
fn table(text: &str) -> Vec<(String, String)> {
    text.lines()
        .skip_while(|l| !l.starts_with("| floor | crate |"))
        .skip(2)
        .take_while(|l| l.starts_with("| "))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells[1].to_string(), cells[2].trim_matches('`').to_string())
        })
        .collect()
}

/// What the floors say that the workspace disagrees with (empty: none).
fn disagreements(rows: &[(String, String)], metadata: &Value, root: &Path) -> Vec<String> {
    let mut why = Vec::new();
    // Floors in the order they first appear, each in one run of rows.
    let mut floors: Vec<&str> = Vec::new();
    for (floor, _) in rows {
        if floors.last() != Some(&floor.as_str()) {
            if floors.contains(&floor.as_str()) {
                why.push(format!("floor {floor} is listed in two places"));
            }
            floors.push(floor);
        }
    }
    let rank = |f: &str| floors.iter().position(|x| *x == f);
    let mut floor_of: BTreeMap<&str, &str> = BTreeMap::new();
    for (floor, krate) in rows {
        if floor_of.insert(krate, floor).is_some() {
            why.push(format!("{krate} is listed twice"));
        }
    }
    let packages = metadata["packages"].as_array().cloned().unwrap_or_default();
    let names: Vec<&str> = packages.iter().filter_map(|p| p["name"].as_str()).collect();
    for krate in floor_of.keys() {
        if !names.contains(krate) {
            why.push(format!("{krate} is in the table but not in the workspace"));
        }
    }
    let root = root.canonicalize().unwrap();
    for p in &packages {
        let name = p["name"].as_str().unwrap_or("?");
        let Some(floor) = floor_of.get(name) else {
            why.push(format!("{name} is in the workspace but not in the table"));
            continue;
        };
        let dir = Path::new(p["manifest_path"].as_str().unwrap_or(""))
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let want = root.join("crates").join(floor).join(name);
        if dir != want {
            why.push(format!(
                "{name} is on floor {floor} but lives in {}",
                dir.display()
            ));
        }
        for d in p["dependencies"].as_array().into_iter().flatten() {
            let dep = d["name"].as_str().unwrap_or("?");
            let Some(dep_floor) = floor_of.get(dep) else {
                continue;
            };
            if d["kind"] != "dev" && rank(dep_floor) > rank(floor) {
                why.push(format!(
                    "{name} (floor {floor}) depends on {dep} (floor {dep_floor}, above it)"
                ));
            }
        }
    }
    why
}

fn metadata() -> Value {
    let out = Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(repo_root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// ARCHITECTURE.md's table and `cargo metadata` agree: every workspace
/// crate listed once, in `crates/<floor>/<crate>`, the floors in one run
/// each, and no normal or build dependency on a crate of a higher floor.
#[test]
fn the_floors_are_the_folders() {
    let root = repo_root();
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let rows = table(&text);
    assert!(rows.len() >= 19, "the table was not found: {rows:?}");
    let why = disagreements(&rows, &metadata(), &root);
    assert!(
        why.is_empty(),
        "ARCHITECTURE.md disagrees:\n{}",
        why.join("\n")
    );
}

/// The check fails when it should: a crate moved to another floor, a
/// crate missing from the table, a dependency pointing up.
#[test]
fn the_floor_check_finds_each_disagreement() {
    let root = repo_root();
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let meta = metadata();
    let rows = table(&text);
    let moved: Vec<(String, String)> = rows
        .iter()
        .map(|(f, c)| {
            let f = if c == "cwa-sim" { "math" } else { f };
            (f.to_string(), c.clone())
        })
        .collect();
    let why = disagreements(&moved, &meta, &root);
    assert!(
        why.iter()
            .any(|w| w.contains("math is listed in two places")),
        "{why:?}"
    );
    assert!(
        why.iter()
            .any(|w| w.starts_with("cwa-sim is on floor math but lives in")),
        "{why:?}"
    );
    assert!(
        why.iter()
            .any(|w| w.starts_with("cwa-sim (floor math) depends on cwa-runtime")),
        "{why:?}"
    );
    let missing: Vec<(String, String)> = rows
        .iter()
        .filter(|(_, c)| c != "cwa-web")
        .cloned()
        .collect();
    let why = disagreements(&missing, &meta, &root);
    assert!(
        why.contains(&"cwa-web is in the workspace but not in the table".to_string()),
        "{why:?}"
    );
}

/// The binary stays thin: parse, dispatch, print. At most 1 200 lines of
/// `src/` outside test modules (the rest belongs in the library crates).
#[test]
fn the_binary_stays_thin() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut total = 0;
    let mut files = Vec::new();
    for e in std::fs::read_dir(&src).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&path).unwrap();
            let n = text
                .lines()
                .take_while(|l| l.trim() != "#[cfg(test)]")
                .count();
            files.push((n, path.file_name().unwrap().to_string_lossy().into_owned()));
            total += n;
        }
    }
    files.sort();
    assert!(
        total <= 1200,
        "crates/top/cwa/src holds {total} non-test lines (at most 1 200): {files:?}"
    );
}

/// The commit that wrote the conventions down (CONTRIBUTING.md): every
/// commit after it has a subject of at most 72 characters.
const CONVENTIONS_FROM: &str = "bdba59ad47c2e507f1d0860a3240a72bb8f0f3d1";

/// Commit subjects after CONTRIBUTING.md stay at most 72 characters (the
/// detail goes in the body). Skipped, saying so, where the checkout has
/// no history (a source archive, a shallow clone without that commit).
#[test]
fn commit_subjects_stay_short() {
    let root = repo_root();
    let out = Command::new("git")
        .args([
            "log",
            "--format=%h %s",
            &format!("{CONVENTIONS_FROM}..HEAD"),
        ])
        .current_dir(&root)
        .output();
    let Ok(out) = out.map_err(|e| eprintln!("skipped: git: {e}")) else {
        return;
    };
    if !out.status.success() {
        eprintln!(
            "skipped: no history to read here: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return;
    }
    let log = String::from_utf8_lossy(&out.stdout);
    let long: Vec<&str> = log
        .lines()
        .filter(|l| {
            l.split_once(' ')
                .is_some_and(|(_, s)| s.chars().count() > 72)
        })
        .collect();
    assert!(
        long.is_empty(),
        "commit subjects over 72 characters (CONTRIBUTING.md):\n{}",
        long.join("\n")
    );
}

/// The ROS 2 node for a real chair builds without the simulator: its
/// normal dependencies (default features) hold no cwa-sim, plotters or
/// mcap; `cwa ros2-sim`'s simulated robot is behind cwa-ros2's feature
/// `sim`.
#[test]
fn the_ros2_node_depends_on_no_simulator() {
    let out = Command::new(env!("CARGO"))
        .args([
            "tree",
            "-p",
            "cwa-ros2",
            "-e",
            "normal",
            "--offline",
            "--prefix",
            "none",
        ])
        .current_dir(repo_root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cargo tree: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.contains("ros2-client"), "not the node's tree:\n{tree}");
    assert!(
        tree.lines().any(|l| l.starts_with("cwa-scenario ")),
        "the node reads its scenario with cwa-scenario:\n{tree}"
    );
    let found: Vec<&str> = tree
        .lines()
        .filter(|l| {
            ["cwa-sim ", "plotters ", "mcap "]
                .iter()
                .any(|c| l.starts_with(c))
        })
        .collect();
    assert!(found.is_empty(), "the node depends on {found:?}");
}
