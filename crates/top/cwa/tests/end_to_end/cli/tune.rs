//! `cwa tune h2`: the gains, the chair's preset, the sweep, and the
//! options it refuses.

use super::temp_dir;
use crate::support::{cwa, Run};

#[test]
fn tune_h2_prints_the_thesis_gains_and_writes_a_preset_sim_accepts() {
    let dir = temp_dir("tune");
    let preset = dir.join("h2.toml");
    let stdout = cwa()
        .args(["tune", "h2", "--epsilon", "0.01", "--write"])
        .arg(&preset)
        .ok();
    assert!(stdout.contains("P = 100.005 I, D = 14.178 I"), "{stdout}");
    assert!(
        stdout.contains("0.1418")
            && stdout.contains("0.0014")
            && stdout.contains("H2 norm")
            && stdout.contains("damping ratio")
    );
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, "name = \"h2\"\n[path]\ncontrol_points = [[0.0, 0.0], [10.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.05\n[controller]\npreset = \"h2.toml\"\n[input]\nkeyframes = [{ t_s = 0.0, fx = 10.0, fy = 0.0 }]\n[sim]\nduration_s = 12.0\n[expect]\nreached_end = true\nfinal_abs_lateral_error_m_below = 0.001\n").unwrap();
    cwa()
        .arg("sim")
        .arg(&scenario)
        .arg("--out")
        .arg(dir.join("o"))
        .arg("--check")
        .ok();
}

#[test]
fn tune_h2_for_a_chair_gives_the_chair_preset_and_sweeps() {
    let stdout = cwa().args(["tune", "h2", "--for-chair"]).ok();
    assert!(stdout.contains("P = 2.5000 /m², D = 3.7417 /m"), "{stdout}");
    let dir = temp_dir("sweep");
    let stdout = cwa()
        .args(["tune", "h2", "--sweep", "--out"])
        .arg(&dir)
        .ok();
    assert!(
        stdout.contains("0.00100") && stdout.contains("1000.0005"),
        "{stdout}"
    );
    assert!(dir.join("h2-sweep.png").exists());
    for bad in [
        vec!["--epsilon", "0"],
        vec!["--epsilon", "-1"],
        vec!["--epsilon", "nan"],
        vec!["--for-chair", "--l-ref", "1.0"],
    ] {
        let err = cwa().args(["tune", "h2"]).args(&bad).fails();
        assert!(
            err.contains("epsilon") || err.contains("l_ref"),
            "{bad:?}: {err}"
        );
    }
}

/// `cwa tune h2 --for-chair --l-max nan` wrote a preset with
/// `beta = nan`; now it is refused and nothing is written.
#[test]
fn tune_refuses_non_finite_options() {
    let dir = temp_dir("tune-nan");
    let f = dir.join("p.toml");
    let err = cwa()
        .args(["tune", "h2", "--for-chair", "--l-max", "nan", "--write"])
        .arg(&f)
        .fails();
    assert!(err.contains("l-max") || err.contains("beta"), "{err}");
    assert!(!f.exists());
}
