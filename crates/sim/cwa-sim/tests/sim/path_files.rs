//! Path files on disk: atomic save, load, validation, and `[path] file`.

use cwa_path::builder::PathBuilder;
use cwa_scenario::{load_path_file, save_path_file, Scenario};
use cwa_sim::run;

/// A fresh folder for `name` (removed when its guard drops, so a
/// failing test leaks nothing) and the path the test uses.
fn temp_dir(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let d = tempfile::Builder::new()
        .prefix(&format!("cwa-pathfiles-{name}-"))
        .tempdir()
        .unwrap();
    let p = d.path().to_path_buf();
    (d, p)
}

#[test]
fn save_and_load_round_trip_in_toml_and_json() {
    let (_dir_guard, dir) = temp_dir("rt");
    let path = PathBuilder::new()
        .straight(3.0)
        .left_turn(4.0, 1.0)
        .build()
        .unwrap();
    for name in ["p.toml", "p.json"] {
        let f = dir.join(name);
        save_path_file(&f, &path, Some("corridor".into())).unwrap();
        assert_eq!(load_path_file(&f).unwrap(), path);
    }
    let entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(entries.len(), 2, "no temporary files left: {entries:?}");
    assert!(save_path_file(&dir.join("p.txt"), &path, None).is_err());
}

#[test]
fn bad_path_files_name_the_file_and_the_point() {
    let (_dir_guard, dir) = temp_dir("bad");
    let f = dir.join("bad.toml");
    std::fs::write(
        &f,
        "control_points = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 1.0]]\n",
    )
    .unwrap();
    let e = load_path_file(&f).unwrap_err().to_string();
    assert!(
        e.contains("bad.toml") && e.contains("control point 2"),
        "{e}"
    );
    std::fs::write(&f, "control_points = [[0.0, 0.0]]\n").unwrap();
    let e = load_path_file(&f).unwrap_err().to_string();
    assert!(e.contains("at least 2"), "{e}");
    std::fs::write(&f, "control_points = [[0.0, 0.0], [1.0, nan]]\n").unwrap();
    let e = load_path_file(&f).unwrap_err().to_string();
    assert!(
        e.contains("control_points[1][1]") && e.contains("finite"),
        "{e}"
    );
    std::fs::write(&f, "control_points = [[0.0, 0.0], [1.0, 0.0]]\nwidth = 3\n").unwrap();
    assert!(load_path_file(&f)
        .unwrap_err()
        .to_string()
        .contains("width"));
}

#[test]
fn a_scenario_can_name_a_path_file_relative_to_itself() {
    let (_dir_guard, dir) = temp_dir("scn");
    let path = PathBuilder::new()
        .straight(5.0)
        .left_turn(5.0, 0.8)
        .build()
        .unwrap();
    save_path_file(&dir.join("route.json"), &path, None).unwrap();
    let scn = dir.join("s.toml");
    std::fs::write(
        &scn,
        "name = \"from file\"\n[path]\nfile = \"route.json\"\n[start]\nx_m = 0.0\ny_m = 0.4\n[input]\nkeyframes = [{ t_s = 0.0, fx = 10.0, fy = 0.0 }]\n[sim]\nduration_s = 20.0\n",
    )
    .unwrap();
    let sc = Scenario::load(&scn).unwrap();
    assert_eq!(*sc.path(), path);
    let r = run(&sc).unwrap();
    assert!(r.summary.reached_end);
    std::fs::write(
        &scn,
        "name = \"x\"\n[path]\nfile = \"nope.json\"\n[start]\nx_m = 0.0\ny_m = 0.0\n",
    )
    .unwrap();
    let e = Scenario::load(&scn).unwrap_err().to_string();
    assert!(
        e.contains("s.toml") && e.contains("path.file") && e.contains("nope.json"),
        "{e}"
    );
}
