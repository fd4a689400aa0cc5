//! `cwa experiment fit`: a run identified, and its population run.

use crate::cli::temp_dir;
use crate::support::{cwa, repo, Run};
use std::path::{Path, PathBuf};

#[test]
fn experiment_fit_identifies_a_run_and_run_takes_the_population() {
    let dir = temp_dir("fit");
    let small = case2_ty4_one_subject(&dir);
    let (run, pop) = (dir.join("run"), dir.join("population.toml"));
    // The default traces are thinned (10 Hz): the fit refuses them, naming
    // the trial and saying what it needs.
    let thin = dir.join("thin");
    cwa()
        .args(["experiment", "run"])
        .arg(&small)
        .args(["--seed", "3", "--out"])
        .arg(&thin)
        .ok();
    let e = cwa()
        .args(["experiment", "fit"])
        .arg(&thin)
        .arg("--protocol")
        .arg(&small)
        .arg("--out")
        .arg(dir.join("no.toml"))
        .fails();
    assert!(
        e.contains("Ty4 trial 1") && e.contains("--trace-every 1"),
        "{e}"
    );
    assert!(!dir.join("no.toml").exists());
    cwa()
        .args(["experiment", "run"])
        .arg(&small)
        .args(["--seed", "3", "--trace-every", "1", "--out"])
        .arg(&run)
        .ok();
    let said = cwa()
        .args(["experiment", "fit"])
        .arg(&run)
        .arg("--protocol")
        .arg(&small)
        .arg("--out")
        .arg(&pop)
        .ok();
    assert!(said.contains("1 subjects fitted"), "{said}");
    let fitted = std::fs::read_to_string(&pop).unwrap();
    assert!(
        fitted.contains("[[subject]]") && fitted.contains("reaction_time_s"),
        "{fitted}"
    );
    // The fitted subject's parameters are near the drawn ones (manifest).
    let manifest = std::fs::read_to_string(run.join("manifest.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    let drawn = m["driver_parameters"][0]["preferred_speed"]
        .as_f64()
        .unwrap();
    let f: toml::Table = toml::from_str(&fitted).unwrap();
    let est = f["subject"][0]["params"]["preferred_speed"]
        .as_float()
        .unwrap();
    assert!((est - drawn).abs() < 0.1, "{est} vs {drawn}");
    // Run the fitted population: its manifest carries the fitted values.
    let again = dir.join("again");
    cwa()
        .args(["experiment", "run"])
        .arg(&small)
        .arg("--population")
        .arg(&pop)
        .args(["--no-traces", "--out"])
        .arg(&again)
        .ok();
    let m2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(again.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(
        m2["driver_parameters"][0]["preferred_speed"].as_f64(),
        Some(est)
    );
    a_bad_population_file_is_refused_by_name(&dir, &small);
}

/// One subject, one trial of Case 2 in Ty4 (vision and force feedback,
/// its last condition): a small study to fit, written to
/// `dir/small.toml`.
fn case2_ty4_one_subject(dir: &Path) -> PathBuf {
    let case2 = repo().join("examples/protocols/case2-obstacle.toml");
    let text = std::fs::read_to_string(&case2).unwrap();
    let scenario = repo().join("examples/scenarios/08_obstacle_before_doorway.toml");
    let text = text
        .replace(
            "\"../scenarios/08_obstacle_before_doorway.toml\"",
            &format!("{:?}", scenario.display().to_string()),
        )
        .replace("trials_per_condition = 5", "trials_per_condition = 1")
        .replace("subjects = 6 ", "subjects = 1 ");
    // Only its last condition (Ty4, vision and force feedback).
    let parts: Vec<&str> = text.split("[[conditions]]").collect();
    let text = format!("{}[[conditions]]{}", parts[0], parts[parts.len() - 1]);
    let small = dir.join("small.toml");
    std::fs::write(&small, text).unwrap();
    small
}

/// A population file without subjects is refused by `experiment run` of
/// the protocol `small`, naming the file.
fn a_bad_population_file_is_refused_by_name(dir: &Path, small: &Path) {
    std::fs::write(
        dir.join("bad.toml"),
        "protocol = \"x\"\nmethod = \"y\"\nsubject = []\n",
    )
    .unwrap();
    let e = cwa()
        .args(["experiment", "run"])
        .arg(small)
        .arg("--population")
        .arg(dir.join("bad.toml"))
        .args(["--no-traces", "--out"])
        .arg(dir.join("bad"))
        .fails();
    assert!(
        e.contains("bad.toml") && e.contains("no [[subject]]"),
        "{e}"
    );
}
