//! The continuous algebraic Riccati equation with cross term (eq. 4.4):
//! `AᵀX + XA − (XB + S) R⁻¹ (BᵀX + Sᵀ) + Q = 0`, `K = R⁻¹(BᵀX + Sᵀ)`.

use super::{finite, solve_lyapunov, spectral_abscissa, TuningError};
use nalgebra::{Complex, DMatrix};

/// A solved Riccati equation.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// The stabilising solution `X = Xᵀ ⪰ 0`.
    pub x: DMatrix<f64>,
    /// The optimal gain `K = R⁻¹(BᵀX + Sᵀ)`; the feedback is `u = −K x`.
    pub k: DMatrix<f64>,
    /// Relative residual `‖Res‖_F / (‖AᵀX‖_F + ‖XA‖_F + ‖(XB+S)R⁻¹(BᵀX+Sᵀ)‖_F + ‖Q‖_F)`.
    pub residual: f64,
    /// Largest real part of the eigenvalues of `A − BK` (< 0: Hurwitz).
    pub closed_loop_abscissa: f64,
    /// Iterations used (sign function, or Newton–Kleinman).
    pub iterations: usize,
}

struct Problem {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    s: DMatrix<f64>,
    r_inv: DMatrix<f64>,
}

fn check(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<Problem, TuningError> {
    let n = a.nrows();
    let shape = |matrix, expected: String, m: &DMatrix<f64>| TuningError::Shape {
        matrix,
        expected,
        rows: m.nrows(),
        cols: m.ncols(),
    };
    if n == 0 || a.ncols() != n || n > 16 {
        return Err(shape("A", "square, 1 to 16 rows".into(), a));
    }
    let m = b.ncols();
    if b.nrows() != n || m == 0 {
        return Err(shape("B", format!("{n}×m with m ≥ 1"), b));
    }
    if q.shape() != (n, n) {
        return Err(shape("Q", format!("{n}×{n}"), q));
    }
    if r.shape() != (m, m) {
        return Err(shape("R", format!("{m}×{m}"), r));
    }
    let s = match s {
        Some(s) if s.shape() != (n, m) => return Err(shape("S", format!("{n}×{m}"), s)),
        Some(s) => s.clone(),
        None => DMatrix::zeros(n, m),
    };
    finite("A", a)?;
    finite("B", b)?;
    finite("Q", q)?;
    finite("R", r)?;
    finite("S", &s)?;
    let r = (r + r.transpose()) * 0.5;
    let r_inv = r
        .clone()
        .cholesky()
        .ok_or(TuningError::SingularR)?
        .inverse();
    let q = (q + q.transpose()) * 0.5;
    Ok(Problem {
        a: a.clone(),
        b: b.clone(),
        q,
        r,
        s,
        r_inv,
    })
}

/// The PBH test: every eigenvalue `λ` of `A` with `Re λ ≥ 0` must have
/// `rank [A − λI, B] = n`.
fn check_stabilisable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), TuningError> {
    let n = a.nrows();
    let m = b.ncols();
    let scale = a.norm().max(b.norm()).max(1.0);
    for lambda in a.complex_eigenvalues().iter() {
        if lambda.re < -1e-9 * lambda.norm().max(1.0) {
            continue;
        }
        let mut pbh = DMatrix::<Complex<f64>>::zeros(n, n + m);
        for i in 0..n {
            for j in 0..n {
                pbh[(i, j)] = Complex::new(a[(i, j)], 0.0)
                    - if i == j {
                        *lambda
                    } else {
                        Complex::new(0.0, 0.0)
                    };
            }
            for j in 0..m {
                pbh[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        let smallest = pbh
            .singular_values()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        if smallest < 1e-9 * scale {
            return Err(TuningError::NotStabilisable {
                re: lambda.re,
                im: lambda.im,
            });
        }
    }
    Ok(())
}

fn gain(p: &Problem, x: &DMatrix<f64>) -> DMatrix<f64> {
    &p.r_inv * (p.b.transpose() * x + p.s.transpose())
}

fn finish(p: &Problem, x: DMatrix<f64>, iterations: usize) -> Result<CareSolution, TuningError> {
    let x = (&x + x.transpose()) * 0.5;
    let k = gain(p, &x);
    let atx = p.a.transpose() * &x;
    let quad = (&x * &p.b + &p.s) * &k;
    let res = &atx + atx.transpose() - &quad + &p.q;
    let denom = 2.0 * atx.norm() + quad.norm() + p.q.norm();
    let residual = if denom > 0.0 {
        res.norm() / denom
    } else {
        res.norm()
    };
    let closed_loop_abscissa = spectral_abscissa(&(&p.a - &p.b * &k));
    if !hurwitz(closed_loop_abscissa) || !x.iter().all(|v| v.is_finite()) {
        return Err(TuningError::NoStabilisingSolution(format!(
            "the closed loop A − BK is not Hurwitz (largest real part {closed_loop_abscissa:.3e}); is (Q, A) detectable?"
        )));
    }
    Ok(CareSolution {
        x,
        k,
        residual,
        closed_loop_abscissa,
        iterations,
    })
}

/// One Newton–Kleinman step from gain `k`: solve
/// `(A − BK)ᵀX + X(A − BK) + Q − SK − KᵀSᵀ + KᵀRK = 0`.
fn kleinman_step(p: &Problem, k: &DMatrix<f64>) -> Result<DMatrix<f64>, TuningError> {
    let acl = &p.a - &p.b * k;
    let sk = &p.s * k;
    let c = &p.q - &sk - sk.transpose() + k.transpose() * &p.r * k;
    solve_lyapunov(&acl, &c)
}

/// Solves the CARE with cross term `S` (`None` = 0) for its stabilising
/// solution, for small dense systems (`n ≤ 16`).
///
/// Method: the cross term is removed (`Ā = A − BR⁻¹Sᵀ`, `Q̄ = Q − SR⁻¹Sᵀ`),
/// the matrix sign function of the Hamiltonian `H = [Ā, −BR⁻¹Bᵀ; −Q̄, −Āᵀ]`
/// is found by Newton's iteration with determinant scaling, `X` solves
/// `[W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁]` in least squares, and two
/// Newton–Kleinman steps polish it. The relative residual is returned.
///
/// Errors: wrong shapes, non-finite entries, `R` not positive definite,
/// `(A, B)` not stabilisable (PBH test), or no stabilising solution.
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<CareSolution, TuningError> {
    let p = check(a, b, q, r, s)?;
    check_stabilisable(&p.a, &p.b)?;
    let n = p.a.nrows();
    let abar = &p.a - &p.b * &p.r_inv * p.s.transpose();
    let qbar = &p.q - &p.s * &p.r_inv * p.s.transpose();
    let g = &p.b * &p.r_inv * p.b.transpose();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&abar);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-&qbar));
    h.view_mut((n, n), (n, n)).copy_from(&(-abar.transpose()));
    let mut z = h;
    let mut iterations = 0;
    let mut converged = false;
    for it in 1..=100 {
        iterations = it;
        let det = z.clone().lu().determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / (2 * n) as f64)
        } else {
            1.0
        };
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let zc = &z * c;
        let inv = zc.clone().try_inverse().ok_or_else(|| {
            TuningError::NoStabilisingSolution(
                "the Hamiltonian has eigenvalues on the imaginary axis".into(),
            )
        })?;
        let next = (zc + inv) * 0.5;
        let change = (&next - &z).norm();
        z = next;
        if change <= 1e-12 * z.norm() {
            converged = true;
            break;
        }
    }
    if !converged || !z.iter().all(|v| v.is_finite()) {
        return Err(TuningError::NoStabilisingSolution(
            "the sign iteration did not converge".into(),
        ));
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let mut x = lhs.svd(true, true).solve(&rhs, 1e-14).map_err(|e| {
        TuningError::NoStabilisingSolution(format!("the stable subspace is not a graph: {e}"))
    })?;
    // Polish with Newton–Kleinman where it keeps the loop stable.
    for _ in 0..2 {
        let k = gain(&p, &((&x + x.transpose()) * 0.5));
        if !hurwitz(spectral_abscissa(&(&p.a - &p.b * &k))) {
            break;
        }
        match kleinman_step(&p, &k) {
            Ok(next) => x = next,
            Err(_) => break,
        }
    }
    finish(&p, x, iterations)
}

/// Solves the same CARE by Newton–Kleinman from a stabilising gain `k0`
/// (`A − B k0` Hurwitz): each step solves a Lyapunov equation; it converges
/// quadratically to the stabilising solution. A second, independent method.
pub fn solve_care_newton(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    k0: &DMatrix<f64>,
) -> Result<CareSolution, TuningError> {
    let p = check(a, b, q, r, s)?;
    if k0.shape() != (p.b.ncols(), p.a.nrows()) {
        return Err(TuningError::Shape {
            matrix: "K0",
            expected: format!("{}×{}", p.b.ncols(), p.a.nrows()),
            rows: k0.nrows(),
            cols: k0.ncols(),
        });
    }
    finite("K0", k0)?;
    if !hurwitz(spectral_abscissa(&(&p.a - &p.b * k0))) {
        return Err(TuningError::Parameter {
            name: "K0",
            message: "A − B·K0 must be Hurwitz".into(),
        });
    }
    let mut k = k0.clone();
    let mut x = DMatrix::zeros(p.a.nrows(), p.a.nrows());
    let mut iterations = 0;
    for it in 1..=60 {
        iterations = it;
        x = kleinman_step(&p, &k)?;
        let next = gain(&p, &x);
        let change = (&next - &k).norm();
        k = next;
        if change <= 1e-14 * (1.0 + k.norm()) {
            break;
        }
    }
    finish(&p, x, iterations)
}

/// Whether a spectral abscissa means Hurwitz (`< 0`; NaN is not).
fn hurwitz(abscissa: f64) -> bool {
    abscissa < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Double integrator `x'' = u`: `k₁ = √(q₁/r)`, `k₂ = √(q₂/r + 2k₁)`.
    #[test]
    fn double_integrator_closed_form() {
        for &(q1, q2, r) in &[
            (1.0, 1.0, 1.0),
            (4.0, 0.5, 0.1),
            (1.0001, 1e-4, 1e-4),
            (10.0, 3.0, 2.0),
        ] {
            let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
            let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
            let q = DMatrix::from_row_slice(2, 2, &[q1, 0.0, 0.0, q2]);
            let rr = DMatrix::from_element(1, 1, r);
            let sol = solve_care(&a, &b, &q, &rr, None).unwrap();
            let k1 = (q1 / r).sqrt();
            let k2 = (q2 / r + 2.0 * k1).sqrt();
            assert!(
                (sol.k[(0, 0)] - k1).abs() < 1e-9 * k1,
                "{} vs {k1}",
                sol.k[(0, 0)]
            );
            assert!((sol.k[(0, 1)] - k2).abs() < 1e-9 * k2);
            assert!(sol.residual < 1e-12, "{}", sol.residual);
        }
    }

    #[test]
    fn bad_problems_are_errors_not_panics() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b_bad = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]); // cannot reach the unstable mode
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        assert!(matches!(
            solve_care(&a, &b_bad, &q, &r, None),
            Err(TuningError::NotStabilisable { .. })
        ));
        assert!(matches!(
            solve_care(&DMatrix::zeros(2, 3), &b_bad, &q, &r, None),
            Err(TuningError::Shape { matrix: "A", .. })
        ));
        assert!(matches!(
            solve_care(&a, &b_bad, &q, &DMatrix::zeros(1, 1), None),
            Err(TuningError::SingularR)
        ));
        let mut qn = q.clone();
        qn[(1, 1)] = f64::NAN;
        assert!(matches!(
            solve_care(&a, &b_bad, &qn, &r, None),
            Err(TuningError::NonFinite { matrix: "Q" })
        ));
        assert!(matches!(
            solve_care(&a, &b_bad, &q, &r, Some(&DMatrix::zeros(3, 1))),
            Err(TuningError::Shape { matrix: "S", .. })
        ));
        // Undetectable imaginary-axis mode: A = 0, Q = 0 — no stabilising solution.
        let b = DMatrix::identity(2, 2);
        let e = solve_care(
            &DMatrix::zeros(2, 2),
            &b,
            &DMatrix::zeros(2, 2),
            &DMatrix::identity(2, 2),
            None,
        );
        assert!(
            matches!(e, Err(TuningError::NoStabilisingSolution(_))),
            "{e:?}"
        );
    }
}
