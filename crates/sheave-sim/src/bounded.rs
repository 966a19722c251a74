//! Bounded linear algebra for the statics solvers: every decomposition has an
//! iteration cap and refuses non-finite input, so no input (a pulley radius of 1e308,
//! a home coordinate beyond double precision) can keep a solver turning forever.
//! The results on finite input are those of nalgebra's unbounded calls (same tolerance).

use crate::error::StaticsError;
use nalgebra::{DMatrix, Dyn, SVD, SymmetricEigen};

/// The most implicit-shift sweeps an SVD or symmetric eigen-decomposition may take.
/// Assumed: the 6 x n matrices of the statics converge in a few tens of sweeps; 10,000
/// is far above that and still a fraction of a second.
pub const MAX_DECOMPOSITION_ITERATIONS: usize = 10_000;

/// The SVD of `m`, or an error naming `what` when `m` is not finite or the
/// decomposition does not converge within [`MAX_DECOMPOSITION_ITERATIONS`].
pub fn svd(
    m: DMatrix<f64>,
    compute_u: bool,
    compute_v: bool,
    what: &str,
) -> Result<SVD<f64, Dyn, Dyn>, StaticsError> {
    if !m.iter().all(|v| v.is_finite()) {
        return Err(StaticsError::NonFinite {
            what: what.to_string(),
        });
    }
    m.try_svd(
        compute_u,
        compute_v,
        f64::EPSILON * 5.0,
        MAX_DECOMPOSITION_ITERATIONS,
    )
    .ok_or_else(|| StaticsError::NotConverged {
        what: what.to_string(),
        iterations: MAX_DECOMPOSITION_ITERATIONS,
    })
}

/// The smallest eigenvalue of the symmetric matrix `m` (NaN when `m` is not finite
/// or the decomposition does not converge: it only labels an error).
pub fn min_symmetric_eigenvalue(m: nalgebra::Matrix6<f64>) -> f64 {
    if !m.iter().all(|v| v.is_finite()) {
        return f64::NAN;
    }
    SymmetricEigen::try_new(m, f64::EPSILON, MAX_DECOMPOSITION_ITERATIONS)
        .map_or(f64::NAN, |e| e.eigenvalues.min())
}

/// As [`min_symmetric_eigenvalue`], for a dynamically sized matrix.
pub fn min_symmetric_eigenvalue_dyn(m: DMatrix<f64>) -> f64 {
    if !m.iter().all(|v| v.is_finite()) {
        return f64::NAN;
    }
    SymmetricEigen::try_new(m, f64::EPSILON, MAX_DECOMPOSITION_ITERATIONS)
        .map_or(f64::NAN, |e| e.eigenvalues.min())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_matrices_are_refused_not_decomposed() {
        let mut m = DMatrix::<f64>::identity(6, 4);
        assert!(svd(m.clone(), true, true, "m").is_ok());
        m[(0, 0)] = f64::INFINITY;
        assert!(matches!(
            svd(m.clone(), true, true, "m"),
            Err(StaticsError::NonFinite { .. })
        ));
        m[(0, 0)] = f64::NAN;
        assert!(svd(m, true, true, "m").is_err());
        let mut h = nalgebra::Matrix6::<f64>::identity();
        assert_eq!(min_symmetric_eigenvalue(h), 1.0);
        h[(2, 3)] = f64::NAN;
        assert!(min_symmetric_eigenvalue(h).is_nan());
    }
}
