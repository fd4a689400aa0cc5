//! H2-optimal gains (section 4.2): a Riccati solver, Lyapunov equations, and
//! the EPC's H2 problem. Pure linear algebra on `nalgebra`'s dense matrices.

mod care;
mod error;
mod h2;
mod lyapunov;

pub use care::{solve_care, solve_care_newton, CareSolution};
pub use error::TuningError;
pub use h2::{chair_epsilon, epc_h2, EpcH2};
pub use lyapunov::solve_lyapunov;

use nalgebra::DMatrix;

/// Checks that `m` is finite, naming it.
pub(crate) fn finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), TuningError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(TuningError::NonFinite { matrix: name })
    }
}

/// The largest real part of the eigenvalues of a finite square matrix.
pub fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}
