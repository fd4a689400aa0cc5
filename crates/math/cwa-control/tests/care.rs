//! The Riccati solver against scipy (fixtures/care_reference.json) and on
//! seeded random stabilisable systems, cross-checked by Newton–Kleinman.

use cwa_control::tuning::{solve_care, solve_care_newton, spectral_abscissa};
use nalgebra::DMatrix;

fn matrix(v: &serde_json::Value) -> DMatrix<f64> {
    let rows = v.as_array().unwrap();
    let r = rows.len();
    let c = rows[0].as_array().unwrap().len();
    DMatrix::from_fn(r, c, |i, j| rows[i][j].as_f64().unwrap())
}

#[test]
fn matches_scipy_solve_continuous_are() {
    let text = include_str!("../../../../fixtures/care_reference.json");
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert!(cases.len() >= 5);
    let mut with_cross = 0;
    for (i, c) in cases.iter().enumerate() {
        let (a, b, q, r, s) = (
            matrix(&c["A"]),
            matrix(&c["B"]),
            matrix(&c["Q"]),
            matrix(&c["R"]),
            matrix(&c["S"]),
        );
        with_cross += usize::from(s.norm() > 0.0);
        let sol = solve_care(&a, &b, &q, &r, Some(&s)).unwrap_or_else(|e| panic!("case {i}: {e}"));
        let (x, k) = (matrix(&c["X"]), matrix(&c["K"]));
        assert!(
            (&sol.x - &x).norm() < 1e-8 * x.norm().max(1.0),
            "case {i} (n = {}): X differs by {}",
            a.nrows(),
            (&sol.x - &x).norm()
        );
        assert!(
            (&sol.k - &k).norm() < 1e-8 * k.norm().max(1.0),
            "case {i}: K"
        );
        assert!(sol.residual < 1e-9, "case {i}: residual {}", sol.residual);
        let want = c["closed_loop_max_real_eig"].as_f64().unwrap();
        assert!(
            (sol.closed_loop_abscissa - want).abs() < 1e-6 * want.abs().max(1.0),
            "case {i}"
        );
    }
    assert!(with_cross >= 1, "the fixtures include a cross term");
}

/// SplitMix64: a seeded generator so the random systems are the same every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.next())
    }
}

#[test]
fn random_stabilisable_systems_up_to_n_8() {
    let mut rng = Rng(20261213);
    let mut solved = 0;
    for trial in 0..80 {
        let n = 1 + trial % 8;
        let m = 1 + trial % 3.min(n);
        let a = rng.matrix(n, n) * 1.5;
        let b = rng.matrix(n, m);
        let g = rng.matrix(n, n);
        let q = &g * g.transpose() + DMatrix::identity(n, n) * 0.1;
        let h = rng.matrix(m, m);
        let r = &h * h.transpose() + DMatrix::identity(m, m);
        // A small cross term keeps [Q S; Sᵀ R] positive definite.
        let s = if trial % 2 == 0 {
            Some(rng.matrix(n, m) * 0.1)
        } else {
            None
        };
        let sol = match solve_care(&a, &b, &q, &r, s.as_ref()) {
            Ok(sol) => sol,
            Err(e) => panic!("trial {trial} (n = {n}, m = {m}): {e}"),
        };
        assert!(
            sol.residual < 1e-9,
            "trial {trial}: residual {}",
            sol.residual
        );
        assert!(sol.closed_loop_abscissa < 0.0);
        assert!(
            spectral_abscissa(&(&a - &b * &sol.k)) < 0.0,
            "closed loop Hurwitz"
        );
        assert!((&sol.x - sol.x.transpose()).norm() < 1e-10 * sol.x.norm().max(1.0));
        // Second method: Newton–Kleinman from the gain of another problem (Q = I, R = I).
        let k0 = solve_care(
            &a,
            &b,
            &DMatrix::identity(n, n),
            &DMatrix::identity(m, m),
            None,
        )
        .unwrap()
        .k;
        let nk = solve_care_newton(&a, &b, &q, &r, s.as_ref(), &k0).unwrap();
        assert!(
            (&nk.x - &sol.x).norm() < 1e-7 * sol.x.norm().max(1.0),
            "trial {trial}: methods differ by {}",
            (&nk.x - &sol.x).norm()
        );
        solved += 1;
    }
    assert_eq!(solved, 80);
}

#[test]
fn newton_kleinman_needs_a_stabilising_start() {
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
    let b = DMatrix::identity(2, 2);
    let q = DMatrix::identity(2, 2);
    let r = DMatrix::identity(2, 2);
    assert!(solve_care_newton(&a, &b, &q, &r, None, &DMatrix::zeros(2, 2)).is_err());
    let ok = solve_care_newton(&a, &b, &q, &r, None, &(DMatrix::identity(2, 2) * 3.0)).unwrap();
    // Scalar closed form per axis: x = a + √(a² + q r⁻¹ ·…) = 1 + √2.
    assert!((ok.x[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-10);
}
