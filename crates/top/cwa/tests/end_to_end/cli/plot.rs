//! `cwa plot obstacle-force`: the curves drawn and sampled.

use super::temp_dir;
use crate::support::{cwa, Run};

#[test]
fn plot_obstacle_force_draws_and_samples_the_curves() {
    let dir = temp_dir("force");
    let png = dir.join("f.png");
    let csv = dir.join("f.csv");
    let stdout = cwa()
        .args(["plot", "obstacle-force", "--r-s", "1.6", "--out"])
        .arg(&png)
        .arg("--csv")
        .arg(&csv)
        .ok();
    assert!(
        stdout.contains("a = ") && stdout.contains("F0 = ") && stdout.contains("Hmin = "),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("d_m,linear,hyperbola,hybrid"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 1000);
    assert!(rows.last().unwrap()[0] > 1.6, "beyond r_s");
    assert!(rows
        .iter()
        .filter(|r| r[0] >= 1.6)
        .all(|r| r[1] == 0.0 && r[2] == 0.0 && r[3] == 0.0));
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
    let err = cwa()
        .args(["plot", "obstacle-force", "--hmax", "0.5", "--out"])
        .arg(dir.join("g.png"))
        .fails();
    assert!(err.contains("h_max_m"), "{err}");
}
