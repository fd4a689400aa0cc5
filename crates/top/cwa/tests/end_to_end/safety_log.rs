//! docs/SAFETY.md, the hazard log, names only tests that exist: each
//! line `` - `NAME` (CRATE) `` is a test function `NAME` in crate `CRATE`.

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../..")
}

/// The `(test, crate)` pairs of the log's test lines.
fn named_tests(log: &str) -> Vec<(String, String)> {
    log.lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("- `")?;
            let (name, rest) = rest.split_once("` (")?;
            let krate = rest.strip_suffix(')')?;
            let ok = |s: &str| {
                !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            };
            (ok(name) && ok(krate)).then(|| (name.to_string(), krate.to_string()))
        })
        .collect()
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Whether `text` has a test function `name`: `fn name(` with `#[test]`
/// or `#[tokio::test]` (or a `proptest!` block) in the lines just above it.
fn has_test(text: &str, name: &str) -> bool {
    let lines: Vec<&str> = text.lines().collect();
    let head = format!("fn {name}(");
    lines.iter().enumerate().any(|(i, l)| {
        l.contains(&head)
            && lines[i.saturating_sub(6)..i].iter().any(|a| {
                let a = a.trim_start();
                a.starts_with("#[test]")
                    || a.starts_with("#[tokio::test")
                    || a.contains("proptest!")
            })
    })
}

/// The crate's folder, `crates/<floor>/<crate>`.
fn crate_dir(krate: &str) -> Option<PathBuf> {
    std::fs::read_dir(repo().join("crates"))
        .ok()?
        .flatten()
        .map(|floor| floor.path().join(krate))
        .find(|p| p.join("Cargo.toml").is_file())
}

fn missing(log: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (name, krate) in named_tests(log) {
        let Some(dir) = crate_dir(&krate) else {
            out.push(format!("{name}: no crate {krate}"));
            continue;
        };
        let mut files = Vec::new();
        sources(&dir, &mut files);
        let found = files
            .iter()
            .any(|f| has_test(&std::fs::read_to_string(f).unwrap_or_default(), &name));
        if !found {
            out.push(format!("{name}: no such test in {krate}"));
        }
    }
    out
}

/// Every test docs/SAFETY.md names is a test of the crate it names.
#[test]
fn the_safety_log_names_only_tests_that_exist() {
    let log = std::fs::read_to_string(repo().join("docs/SAFETY.md")).unwrap();
    let named = named_tests(&log);
    assert!(named.len() > 100, "only {} tests named", named.len());
    let gone = missing(&log);
    assert!(
        gone.is_empty(),
        "docs/SAFETY.md names tests that do not exist: {gone:#?}"
    );
}

/// The check finds a renamed test, a wrong crate and a function that is
/// not a test.
#[test]
fn the_safety_log_check_finds_a_name_that_is_not_a_test() {
    let log = "- `the_safety_log_names_only_tests_that_exist` (cwa)\n\
               - `a_test_nobody_wrote` (cwa)\n\
               - `the_safety_log_names_only_tests_that_exist` (cwa-runtime)\n\
               - `named_tests` (cwa)\n";
    assert_eq!(
        missing(log),
        [
            "a_test_nobody_wrote: no such test in cwa",
            "the_safety_log_names_only_tests_that_exist: no such test in cwa-runtime",
            "named_tests: no such test in cwa",
        ]
    );
}
