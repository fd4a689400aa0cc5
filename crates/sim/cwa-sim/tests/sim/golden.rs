//! Golden summaries of the example scenarios, checked in
//! under `examples/scenarios/golden/`, compared with a tolerance, so that a
//! change of behaviour shows in review. After an intended change, refresh
//! them with `CWA_BLESS=1 cargo test -p cwa-sim --test sim golden::` and review
//! the diff.

use cwa_scenario::Scenario;
use cwa_sim::run;
use std::path::Path;

/// Relative and absolute tolerance on every number of a summary.
const REL: f64 = 1e-6;
const ABS: f64 = 1e-9;

fn close(a: &serde_json::Value, b: &serde_json::Value, key: &str, out: &mut Vec<String>) {
    use serde_json::Value::*;
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            if (x - y).abs() > ABS + REL * x.abs().max(y.abs()) {
                out.push(format!("{key}: {x} now, golden {y}"));
            }
        }
        (Object(x), Object(y)) => {
            for (k, v) in x {
                match y.get(k) {
                    Some(w) => close(v, w, k, out),
                    None => out.push(format!("{k}: new, not in the golden file")),
                }
            }
            for k in y.keys().filter(|k| !x.contains_key(*k)) {
                out.push(format!("{k}: in the golden file, gone now"));
            }
        }
        _ if a != b => out.push(format!("{key}: {a} now, golden {b}")),
        _ => {}
    }
}

#[test]
fn example_summaries_match_their_golden_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/scenarios");
    let golden = root.join("golden");
    let bless = std::env::var_os("CWA_BLESS").is_some();
    let mut files: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut failures = Vec::new();
    for f in &files {
        let sc = Scenario::load(f).unwrap();
        let summary = serde_json::to_value(run(&sc).unwrap().summary).unwrap();
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        let gold = golden.join(format!("{stem}.summary.json"));
        if bless {
            std::fs::create_dir_all(&golden).unwrap();
            let text = serde_json::to_string_pretty(&summary).unwrap() + "\n";
            cwa_scenario::files::write_atomic(&gold, text.as_bytes()).unwrap();
            continue;
        }
        let text = std::fs::read_to_string(&gold)
            .unwrap_or_else(|e| panic!("{}: {e}; bless with CWA_BLESS=1", gold.display()));
        let want: serde_json::Value = serde_json::from_str(&text).unwrap();
        let mut out = Vec::new();
        close(&summary, &want, "", &mut out);
        if !out.is_empty() {
            failures.push(format!("{stem}: {}", out.join("; ")));
        }
    }
    assert!(files.len() >= 8);
    assert!(
        failures.is_empty(),
        "summaries changed:\n{}",
        failures.join("\n")
    );
}
