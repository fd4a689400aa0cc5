//! The guide path against scipy's B-splines (fixtures/bspline_reference.json).

use cwa_path::{GuidePath, Vec2};
use serde_json::Value;

fn cases() -> Vec<Value> {
    let text = include_str!("../../../../fixtures/bspline_reference.json");
    let v: Value = serde_json::from_str(text).unwrap();
    v["cases"].as_array().unwrap().clone()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn control_points(case: &Value) -> Vec<Vec2> {
    case["control_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| Vec2::new(f(&p[0]), f(&p[1])))
        .collect()
}

#[test]
fn knots_length_position_tangent_curvature_match_scipy() {
    let cases = cases();
    assert!(cases.len() >= 5);
    for (ci, case) in cases.iter().enumerate() {
        let pts = control_points(case);
        let path = GuidePath::new(&pts).unwrap();
        assert_eq!(
            path.spline().degree(),
            case["degree"].as_u64().unwrap() as usize
        );
        let knots: Vec<f64> = case["knots"].as_array().unwrap().iter().map(f).collect();
        for (a, b) in path.spline().knots().iter().zip(&knots) {
            assert!((a - b).abs() < 1e-12, "case {ci} knots");
        }
        let length = f(&case["length_m"]);
        assert!(
            (path.length_m() - length).abs() < 1e-9 * length,
            "case {ci}: length {} vs {length}",
            path.length_m()
        );
        for sample in case["samples"].as_array().unwrap() {
            let s = f(&sample["s_m"]);
            let got = path.sample(s);
            let want = Vec2::new(f(&sample["x_m"]), f(&sample["y_m"]));
            assert!(
                (got.position_in_world - want).norm() < 1e-9,
                "case {ci} s={s}: {:?} vs {want:?}",
                got.position_in_world
            );
            let t = Vec2::new(f(&sample["tangent"][0]), f(&sample["tangent"][1]));
            assert!(
                (got.tangent_in_world - t).norm() < 1e-9,
                "case {ci} s={s} tangent"
            );
            let k = f(&sample["curvature_per_m"]);
            assert!(
                (got.curvature_per_m - k).abs() < 1e-8 * (1.0 + k.abs()),
                "case {ci} s={s}: κ {} vs {k}",
                got.curvature_per_m
            );
        }
    }
}

#[test]
fn curvature_derivative_matches_finite_difference_of_curvature() {
    for case in cases() {
        let pts = control_points(&case);
        let path = GuidePath::new(&pts).unwrap();
        let l = path.length_m();
        for i in 1..20 {
            let s = l * (i as f64 + 0.37) / 21.0;
            let h = 1e-5;
            let fd = (path.curvature(s + h) - path.curvature(s - h)) / (2.0 * h);
            let got = path.sample(s).dcurvature_per_m2;
            assert!(
                (got - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                "s={s}: {got} vs {fd}"
            );
        }
    }
}
