use crate::*;
use cwa_control::{BiasForm, DesiredPoint};

const GOOD: &str = r#"
name = "t"
[path]
control_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0]]
[start]
x_m = 0.0
y_m = 0.5
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(text, "s.toml", None)
}

#[test]
fn defaults_and_overrides() {
    let s = parse(GOOD).unwrap();
    assert_eq!(s.preset, "chair");
    assert_eq!(s.mode, Mode::Elastic);
    assert_eq!(s.sim.dt_s, 0.01);
    let t = format!("{GOOD}[controller]\npreset = \"thesis-ch3\"\ngains = {{ p = 9.0 }}\nbounds = {{ approach_limit_deg = 40.0 }}\n[chair]\nv_max_mps = 0.7\n");
    let s = parse(&t).unwrap();
    assert_eq!(s.params.gains.p, 9.0);
    assert!((s.params.bounds.approach_limit_rad.unwrap() - 40f64.to_radians()).abs() < 1e-15);
    assert_eq!(s.limits.v_max_mps, 0.7);
    let off = format!("{GOOD}[controller]\nbounds = {{ approach_limit_deg = 0.0 }}\n");
    assert_eq!(parse(&off).unwrap().params.bounds.approach_limit_rad, None);
    let g = format!("{GOOD}[controller.singular]\nguard = false\n");
    assert!(!parse(&g).unwrap().params.singular.guard);
}

#[test]
fn the_bias_follows_the_desired_point_and_a_mismatch_warns() {
    let s = parse(GOOD).unwrap();
    assert!(s.warnings().is_empty());
    let t = format!("{GOOD}[controller]\ndesired_point = {{ source = \"integrated\" }}\n");
    let s = parse(&t).unwrap();
    assert_eq!(s.params.desired_point.bias, BiasForm::Thesis);
    assert!(s.warnings().is_empty());
    let t = format!(
        "{GOOD}[controller]\npreset = \"thesis-ch3\"\ndesired_point = {{ source = \"projection\" }}\n"
    );
    let s = parse(&t).unwrap();
    assert_eq!(s.params.desired_point.bias, BiasForm::Projection);
    assert!(s.warnings().is_empty());
    // Asked for explicitly: reachable, with a warning naming both keys.
    let t = format!("{GOOD}[controller]\npreset = \"thesis-ch3\"\ndesired_point = {{ source = \"projection\", bias = \"thesis\" }}\n");
    let s = parse(&t).unwrap();
    assert_eq!(
        (s.params.desired_point.source, s.params.desired_point.bias),
        (DesiredPoint::Projection, BiasForm::Thesis)
    );
    let w = s.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("controller.desired_point.bias")
            && w[0].contains("controller.desired_point.source")
            && w[0].contains("anti-stiffness"),
        "{w:?}"
    );
}

fn error_of(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn errors_name_the_file_the_key_and_the_problem() {
    let e = error_of(&format!("{GOOD}[controller]\ngains = {{ p = -1.0 }}\n"));
    assert!(e.starts_with("s.toml: controller.gains.p: "), "{e}");
    let e = error_of(&format!("{GOOD}[controller]\ncolour = 3\n"));
    assert!(
        e.contains("s.toml") && e.contains("controller.colour") && e.contains("unknown field"),
        "{e}"
    );
    let e = error_of(&GOOD.replace("[8.0, 2.0]", "[4.0, 0.0]"));
    assert!(
        e.contains("path.control_points") && e.contains("control point 2"),
        "{e}"
    );
    let e = error_of(&format!("{GOOD}[input]\nkeyframes = [{{ t_s = 1.0, fx = 1.0, fy = 0.0 }}, {{ t_s = 0.5, fx = 1.0, fy = 0.0 }}]\n"));
    assert!(e.contains("input.keyframes[1].t_s"), "{e}");
    let e = error_of(&format!("{GOOD}[sim]\ndt_s = 0.0\n"));
    assert!(e.contains("sim.dt_s"), "{e}");
    let e = error_of(&format!("{GOOD}[controller]\nmode = \"turbo\"\n"));
    assert!(e.contains("controller.mode"), "{e}");
    let e = error_of(&format!("{GOOD}[controller]\npreset = \"fast\"\n"));
    assert!(e.contains("controller.preset"), "{e}");
    let e = error_of(&format!("{GOOD}[chair]\nomega_max_radps = nan\n"));
    assert!(e.contains("chair.omega_max_radps"), "{e}");
    let e = error_of(&GOOD.replace("y_m = 0.5", "y_m = inf"));
    assert!(e.contains("start.y_m"), "{e}");
    let e = error_of(&GOOD.replace("control_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0]]", ""));
    assert!(e.contains("path"), "{e}");
}

#[test]
fn a_part_refused_by_its_own_crate_keeps_that_refusal_as_the_cause() {
    let text = GOOD.replace("[8.0, 2.0]", "[4.0, 0.0]");
    let e = Scenario::parse(&text, "s.toml", None).unwrap_err();
    let ScenarioError::Part { file, key, .. } = &e else {
        panic!("not a part's refusal: {e:?}");
    };
    assert_eq!(
        (file.as_str(), key.as_str()),
        ("s.toml", "path.control_points")
    );
    let cause = std::error::Error::source(&e).expect("the cause is kept");
    assert!(
        cause.downcast_ref::<cwa_path::PathError>().is_some(),
        "the cause is the path's own error: {cause:?}"
    );
}
