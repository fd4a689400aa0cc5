//! Controller preset files (written by `cwa tune h2 --write`) and the seeded
//! plant disturbance.

use cwa_scenario::Scenario;
use cwa_scenario::{load_preset_file, preset_file_text, ControllerSection};
use cwa_sim::run;

/// A fresh folder for `name` (removed when its guard drops, so a
/// failing test leaks nothing) and the path the test uses.
fn dir(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let d = tempfile::Builder::new()
        .prefix(&format!("cwa-presetfiles-{name}-"))
        .tempdir()
        .unwrap();
    let p = d.path().to_path_buf();
    (d, p)
}

const SCENARIO: &str = "name = \"p\"\n[path]\ncontrol_points = [[0.0, 0.0], [10.0, 0.0], [20.0, 2.0]]\n[start]\nx_m = 0.0\ny_m = 0.3\n";

#[test]
fn a_written_preset_file_is_accepted_by_a_scenario() {
    let (_d_guard, d) = dir("ok");
    let c = ControllerSection {
        preset: "thesis-h2".into(),
        overrides: toml::from_str("gains = { p = 100.005, d = 14.178 }").unwrap(),
        ..ControllerSection::default()
    };
    std::fs::write(
        d.join("h2.toml"),
        preset_file_text("from a test", &c).unwrap(),
    )
    .unwrap();
    let f = d.join("s.toml");
    std::fs::write(
        &f,
        format!("{SCENARIO}[controller]\npreset = \"h2.toml\"\nelastic = {{ beta = 2.0 }}\n"),
    )
    .unwrap();
    let sc = Scenario::load(&f).unwrap();
    assert_eq!(sc.params().gains.p, 100.005);
    assert_eq!(sc.params().gains.d, 14.178);
    assert_eq!(
        sc.params().elastic.beta,
        2.0,
        "the scenario's own overrides apply on top"
    );
    assert_eq!(
        sc.limits().omega_max_radps,
        5.0,
        "limits of the base preset"
    );
    let (pre, back) = load_preset_file(&d.join("h2.toml")).unwrap();
    assert_eq!(pre.name, "thesis-h2");
    assert_eq!(pre.epc.gains.p, 100.005);
    assert_eq!(back.overrides["gains"]["p"].as_float(), Some(100.005));
}

#[test]
fn bad_preset_files_are_named() {
    let (_d_guard, d) = dir("bad");
    let f = d.join("s.toml");
    std::fs::write(&f, format!("{SCENARIO}[controller]\npreset = \"p.toml\"\n")).unwrap();
    for (body, want) in [
        ("preset = \"chair\"\nmode = \"free\"\n", "mode"),
        ("preset = \"chair\"\nspeed = 1\n", "speed"),
        ("preset = \"other.toml\"\n", "preset"),
        (
            "preset = \"chair\"\ngains = { p = -1.0 }\n",
            "controller.gains.p",
        ),
    ] {
        std::fs::write(d.join("p.toml"), body).unwrap();
        let e = Scenario::load(&f).unwrap_err().to_string();
        assert!(
            e.contains("s.toml") && e.contains("p.toml") && e.contains(want),
            "{body:?}: {e}"
        );
    }
    std::fs::remove_file(d.join("p.toml")).unwrap();
    assert!(Scenario::load(&f)
        .unwrap_err()
        .to_string()
        .contains("p.toml"));
}

#[test]
fn the_disturbance_is_seeded_and_validated() {
    let with = |sigma: f64, seed: u64| {
        let text = format!("{SCENARIO}[input]\nkeyframes = [{{ t_s = 0.0, fx = 10.0, fy = 0.0 }}]\n[sim]\nduration_s = 15.0\n[disturbance]\ncurvature_sigma_per_m = {sigma}\nseed = {seed}\n");
        Scenario::parse(&text, "d.toml", None)
    };
    let a = run(&with(0.2, 7).unwrap()).unwrap().trace.to_csv();
    let b = run(&with(0.2, 7).unwrap()).unwrap().trace.to_csv();
    let c = run(&with(0.2, 8).unwrap()).unwrap().trace.to_csv();
    let none = run(&with(0.0, 7).unwrap()).unwrap().trace.to_csv();
    assert_eq!(a, b, "same seed, same trace");
    assert_ne!(a, c, "another seed, another trace");
    assert_ne!(a, none);
    let e = with(-1.0, 1).unwrap_err().to_string();
    assert!(e.contains("disturbance.curvature_sigma_per_m"), "{e}");
    assert!(with(f64::NAN, 1).is_err());
}
