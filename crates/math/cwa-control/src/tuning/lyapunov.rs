//! The continuous Lyapunov equation.

use super::{finite, TuningError};
use nalgebra::DMatrix;

/// Solves `Aᵀ X + X A + C = 0` for `X` (`n × n`, `n ≤ 16`).
///
/// By the Kronecker form `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = −vec C`, solved with
/// LU; `O(n⁶)`, meant for the small systems of controller tuning. With `A`
/// Hurwitz and `C ⪰ 0` the solution is the observability Gramian, `X ⪰ 0`.
/// Errors: shapes, non-finite input, or a singular operator (`A` and `−A`
/// share an eigenvalue).
pub fn solve_lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>, TuningError> {
    let n = a.nrows();
    if a.ncols() != n || n == 0 || n > 16 {
        return Err(TuningError::Shape {
            matrix: "A",
            expected: "square, 1 to 16 rows".into(),
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    if c.shape() != (n, n) {
        return Err(TuningError::Shape {
            matrix: "C",
            expected: format!("{n}×{n}"),
            rows: c.nrows(),
            cols: c.ncols(),
        });
    }
    finite("A", a)?;
    finite("C", c)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    let op = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = -DMatrix::from_column_slice(n * n, 1, c.as_slice());
    let x = op.lu().solve(&rhs).ok_or_else(|| {
        TuningError::NoStabilisingSolution(
            "the Lyapunov operator is singular (A and −A share an eigenvalue)".into(),
        )
    })?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_known_gramian() {
        // A = −I: 2X = C.
        let a = -DMatrix::<f64>::identity(3, 3);
        let c = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 1.0, 4.0, 0.5, 0.0, 0.5, 6.0]);
        let x = solve_lyapunov(&a, &c).unwrap();
        assert!((x * 2.0 - &c).norm() < 1e-12);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
        let c = DMatrix::identity(2, 2);
        let x = solve_lyapunov(&a, &c).unwrap();
        let r = a.transpose() * &x + &x * &a + &c;
        assert!(r.norm() < 1e-12);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(
            solve_lyapunov(&DMatrix::zeros(2, 3), &DMatrix::zeros(2, 2)),
            Err(TuningError::Shape { .. })
        ));
        let mut a = DMatrix::<f64>::identity(2, 2);
        a[(0, 1)] = f64::NAN;
        assert!(matches!(
            solve_lyapunov(&a, &DMatrix::identity(2, 2)),
            Err(TuningError::NonFinite { matrix: "A" })
        ));
        // A = 0: singular operator.
        assert!(solve_lyapunov(&DMatrix::zeros(2, 2), &DMatrix::identity(2, 2)).is_err());
    }
}
