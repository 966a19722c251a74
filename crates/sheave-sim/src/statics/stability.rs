//! Stability of an equilibrium: the energy Hessian reduced to the motions the taut
//! inextensible cables allow must be positive definite.

use super::Machine;
use super::mixed::Assembled;
use crate::bounded;
use crate::error::StaticsError;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// Stability: the energy Hessian, reduced to the motions the taut inextensible cables
/// allow, must be positive definite.
pub(super) fn check_stability(
    m: &Machine,
    l0: &[f64],
    asm: &Assembled,
    tau: &[f64],
    active: &[bool],
) -> Result<(), StaticsError> {
    let n = m.cable_count();
    let mut s = Matrix6::zeros();
    for r in 0..6 {
        for c in 0..6 {
            s[(r, c)] = asm.k[(r, c)];
        }
    }
    let mut rigid_rows: Vec<Vector6<f64>> = Vec::new();
    for i in 0..n {
        if m.sag_weights[i] > 0.0 || !active[i] {
            continue;
        }
        let g = asm.evals[i].gradient;
        let comp = l0[i] * m.laws[i].compliance(tau[i]);
        if comp > 0.0 {
            s += g * g.transpose() / comp;
        } else {
            rigid_rows.push(g);
        }
    }
    let reduced = if rigid_rows.is_empty() {
        DMatrix::from_iterator(6, 6, s.iter().copied())
    } else {
        let jt = DMatrix::from_fn(6, rigid_rows.len(), |r, c| rigid_rows[c][r]);
        let svd = bounded::svd(
            jt.clone(),
            true,
            false,
            "the stability check's cable Jacobian",
        )?;
        let Some(u) = svd.u else {
            return Err(StaticsError::NonFinite {
                what: "the stability check's cable Jacobian".into(),
            });
        };
        let smax = svd.singular_values.max();
        let rank = svd
            .singular_values
            .iter()
            .filter(|&&v| v > 1e-10 * smax)
            .count();
        if rank >= 6 {
            return Ok(());
        }
        // Columns of U beyond the rank span the null space of J (motions keeping the
        // inextensible cables' lengths). nalgebra's thin SVD gives min(6, r) columns,
        // so complete the basis explicitly.
        let full = complete_basis(&u.columns(0, rank).into_owned());
        let nb = full.columns(rank, 6 - rank).into_owned();
        let sd = DMatrix::from_iterator(6, 6, s.iter().copied());
        nb.transpose() * sd * nb
    };
    let sym = (&reduced + reduced.transpose()) * 0.5;
    if sym.clone().cholesky().is_none() {
        let min = bounded::min_symmetric_eigenvalue_dyn(sym);
        return Err(StaticsError::Unstable { pivot: min });
    }
    Ok(())
}

/// Completes `q` (6 x r, orthonormal columns) to an orthonormal basis of R^6.
fn complete_basis(q: &DMatrix<f64>) -> DMatrix<f64> {
    let r = q.ncols();
    let mut cols: Vec<DVector<f64>> = (0..r).map(|c| q.column(c).into_owned()).collect();
    for e in 0..6 {
        if cols.len() == 6 {
            break;
        }
        let mut v = DVector::zeros(6);
        v[e] = 1.0;
        for c in &cols {
            let p = c.dot(&v);
            v -= c * p;
        }
        let nv = v.norm();
        if nv > 1e-6 {
            cols.push(v / nv);
        }
    }
    DMatrix::from_columns(&cols)
}
