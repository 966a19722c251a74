//! The normal equations `J^T W J`, `J^T W r` and the cost, accumulated residual by
//! residual into fixed-size arrays.

use super::{DIAGONAL, PoseProblem, Residual, packed};
use crate::channel::EvalError;
use nalgebra::Matrix6;
use sheave_model::PoseVector;

/// The normal equations at one pose: `H = J^T W J` (its upper triangle packed row by
/// row, 21 entries), `g = J^T W r`, `f = r^T W r / 2`. Plain arrays filled in place:
/// a solve keeps one (Gauss-Newton) or two (Levenberg-Marquardt) on its stack.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Normal {
    pub h: [f64; 21],
    pub g: [f64; 6],
    pub cost: f64,
    pub within_tolerance: bool,
    pub finite: bool,
}

impl Normal {
    /// All bytes zero (the flags `false` too), so it is set by a few vector stores
    /// rather than copied from a constant; [`Normal::accumulate`] sets every field.
    pub(crate) const ZERO: Normal = Normal {
        h: [0.0; 21],
        g: [0.0; 6],
        cost: 0.0,
        within_tolerance: false,
        finite: false,
    };

    /// Accumulates the problem at `x` into `self`; `Err` on an undefined geometry.
    // Index loops on purpose: with `unroll6!` every index is a constant.
    #[allow(clippy::needless_range_loop)]
    #[inline]
    pub(crate) fn accumulate<P: PoseProblem>(
        &mut self,
        problem: &mut P,
        x: &PoseVector,
    ) -> Result<(), EvalError> {
        // The sums live in locals, written to `self` once at the end: with `self` as
        // the accumulator, the optimiser kept a copy of each sum on the stack and also
        // stored it to `self` after every row (two stores per entry and row;
        // docs/estimation.md, "Performance").
        let mut h = [0.0; 21];
        let mut g = [0.0; 6];
        let mut cost = 0.0;
        let mut within_tolerance = true;
        problem.evaluate(x, |r: Residual| {
            let j = &r.row;
            let wj: [f64; 6] = std::array::from_fn(|a| r.weight * j[a]);
            if j[0] == 0.0 && j[1] == 0.0 && j[2] == 0.0 {
                // An orientation-only row (an AHRS angle) adds to the orientation
                // block alone: 9 entries instead of 27.
                for a in 3..6 {
                    for b in a..6 {
                        h[packed(a, b)] += wj[a] * j[b];
                    }
                    g[a] += wj[a] * r.value;
                }
            } else {
                unroll6!(a => {
                    for b in a..6 {
                        h[packed(a, b)] += wj[a] * j[b];
                    }
                    g[a] += wj[a] * r.value;
                });
            }
            // The 1/2 is applied once at the end: halving is exact, so the sum is the
            // same bit for bit.
            cost += r.weight * r.value * r.value;
            within_tolerance &= r.value.abs() <= r.tolerance;
        })?;
        self.h = h;
        self.g = g;
        self.cost = cost * 0.5;
        self.within_tolerance = within_tolerance;
        // `v * 0` is 0 for a finite `v` and NaN otherwise, so one sum tests the 13 values
        // below. The diagonal of `H` stands for all of it: an entry, weight or Jacobian
        // entry that is infinite or NaN makes a diagonal entry infinite or NaN (a zero
        // times an infinity included), and with finite inputs `|H_ab|` is at most
        // `sqrt(H_aa H_bb)` (Cauchy-Schwarz), so the off-diagonal stays finite when the
        // diagonal does (up to rounding within an ulp of overflow).
        let zero = DIAGONAL
            .iter()
            .map(|&d| &self.h[d])
            .chain(&self.g)
            .fold(self.cost * 0.0, |acc, v| acc + v * 0.0);
        self.finite = zero == 0.0;
        Ok(())
    }

    /// `H` as a full matrix.
    pub(crate) fn matrix(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|a, b| self.h[packed(a.min(b), a.max(b))])
    }

    pub(crate) fn gradient_norms(&self) -> (f64, f64) {
        let g = &self.g;
        (
            (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt(),
            (g[3] * g[3] + g[4] * g[4] + g[5] * g[5]).sqrt(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;

    #[test]
    fn orientation_only_rows_accumulate_like_full_rows() {
        struct Rows(Vec<Residual>);
        impl PoseProblem for Rows {
            fn evaluate<F: FnMut(Residual)>(
                &mut self,
                _x: &PoseVector,
                mut sink: F,
            ) -> Result<(), EvalError> {
                self.0.iter().for_each(|r| sink(*r));
                Ok(())
            }
        }
        let rows = vec![
            Residual {
                value: 0.3,
                weight: 2.0,
                tolerance: 1.0,
                row: [1.0, -2.0, 0.5, 0.1, 0.2, -0.3],
            },
            Residual {
                value: -0.1,
                weight: 5.0,
                tolerance: 1.0,
                row: [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            },
            Residual {
                value: 0.2,
                weight: 3.0,
                tolerance: 0.1,
                row: [0.0, 0.0, 0.0, 0.0, 0.4, 1.0],
            },
        ];
        let mut n = Normal::ZERO;
        n.accumulate(&mut Rows(rows.clone()), &PoseVector::zeros())
            .unwrap();
        let (mut h, mut g, mut cost) = (Matrix6::zeros(), Vector6::zeros(), 0.0);
        for r in &rows {
            let j = Vector6::from_row_slice(&r.row);
            h += r.weight * j * j.transpose();
            g += r.weight * r.value * j;
            cost += 0.5 * r.weight * r.value * r.value;
        }
        assert!((n.matrix() - h).amax() < 1e-15);
        assert!((Vector6::from(n.g) - g).amax() < 1e-15);
        assert!((n.cost - cost).abs() < 1e-15);
        assert!(n.finite && !n.within_tolerance);
        // A non-finite entry anywhere is caught.
        let mut bad = rows;
        bad[1].row[5] = f64::INFINITY;
        n.accumulate(&mut Rows(bad), &PoseVector::zeros()).unwrap();
        assert!(!n.finite);
    }
}
