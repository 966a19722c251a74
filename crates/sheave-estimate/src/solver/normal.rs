//! The normal equations `J^T W J`, `J^T W r` and the cost, formed from a buffer of
//! the evaluation's rows into fixed-size arrays.

use super::pair::Pair;
use super::{DIAGONAL, PACKED, PoseProblem, Residual, packed};
use crate::channel::EvalError;
use nalgebra::Matrix6;
use sheave_model::PoseVector;

/// The normal equations at one pose: `H = J^T W J` (its upper triangle packed row by
/// row in whole column pairs, [`PACKED`] entries), `g = J^T W r`, `f = r^T W r / 2`.
/// Plain arrays filled in place: a solve keeps one (Gauss-Newton) or two
/// (Levenberg-Marquardt) on its stack.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Normal {
    pub h: [f64; PACKED],
    pub g: [f64; 6],
    pub cost: f64,
    pub within_tolerance: bool,
    pub finite: bool,
}

/// Rows buffered between the evaluation and the accumulation. Of 6, 8, 12 and 16,
/// 8 was the fastest for IRMA4U's 11 rows (about 1.5 % on the GN median against 12 or
/// 16; 6 was slower): its first 8 rows are summed while the last are still evaluated.
/// IPAnema 3's 8 rows fill it once either way (docs/estimation.md, "Real-time design").
pub(crate) const ROWS: usize = 8;

/// One buffered residual: its Jacobian row, value and weight.
#[derive(Clone, Copy, Debug)]
struct Row {
    j: [f64; 6],
    value: f64,
    weight: f64,
}

/// A solve's scratch for [`Normal::accumulate`]: up to [`ROWS`] residual rows. Set
/// once per solve; a pass reads only what it wrote.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rows([Row; ROWS]);

impl Rows {
    pub(crate) const ZERO: Rows = Rows(
        [Row {
            j: [0.0; 6],
            value: 0.0,
            weight: 0.0,
        }; ROWS],
    );
}

/// The running sums of one accumulation: `H` as its 12 column pairs ([`PACKED`]),
/// `g` as 3 pairs, and the unhalved cost.
struct Sums {
    h: [Pair; PACKED / 2],
    g: [Pair; 3],
    cost: f64,
}

impl Sums {
    const ZERO: Sums = Sums {
        h: [Pair::ZERO; PACKED / 2],
        g: [Pair::ZERO; 3],
        cost: 0.0,
    };

    /// Adds `rows` in order: every entry is the same sum, in the same order, as a
    /// row-by-row accumulation of that entry alone.
    ///
    /// Two passes over the rows, so each pass's sums fit the 16 vector registers
    /// beside the row: the first forms `H`'s rows 0 to 3 (pairs 0 to 9), the second
    /// rows 4 and 5, `g` and the cost. A pair is the row entry `w j_a` times the
    /// columns `(b, b + 1)`: two products and two sums per instruction, no shuffles.
    #[inline(never)]
    fn add_rows(&mut self, rows: &[Row]) {
        let pairs = |j: &[f64; 6]| {
            [
                Pair::new(j[0], j[1]),
                Pair::new(j[2], j[3]),
                Pair::new(j[4], j[5]),
            ]
        };
        let mut h: [Pair; 10] = std::array::from_fn(|p| self.h[p]);
        for r in rows {
            let jp = pairs(&r.j);
            let w = Pair::splat(r.weight);
            let (w01, w23) = (w.mul(jp[0]), w.mul(jp[1]));
            // Row `a` of `H` holds the pairs from column `a & !1` on.
            let (w0, w1) = (w01.splat_lo(), w01.splat_hi());
            h[0] = h[0].add_mul(w0, jp[0]);
            h[1] = h[1].add_mul(w0, jp[1]);
            h[2] = h[2].add_mul(w0, jp[2]);
            h[3] = h[3].add_mul(w1, jp[0]);
            h[4] = h[4].add_mul(w1, jp[1]);
            h[5] = h[5].add_mul(w1, jp[2]);
            let (w2, w3) = (w23.splat_lo(), w23.splat_hi());
            h[6] = h[6].add_mul(w2, jp[1]);
            h[7] = h[7].add_mul(w2, jp[2]);
            h[8] = h[8].add_mul(w3, jp[1]);
            h[9] = h[9].add_mul(w3, jp[2]);
        }
        self.h[..10].copy_from_slice(&h);
        let [mut h10, mut h11] = [self.h[10], self.h[11]];
        let mut g = self.g;
        let mut cost = self.cost;
        for r in rows {
            let jp = pairs(&r.j);
            let wj = jp.map(|p| Pair::splat(r.weight).mul(p));
            h10 = h10.add_mul(wj[2].splat_lo(), jp[2]);
            h11 = h11.add_mul(wj[2].splat_hi(), jp[2]);
            let v = Pair::splat(r.value);
            for c in 0..3 {
                g[c] = g[c].add_mul(wj[c], v);
            }
            cost += r.weight * r.value * r.value;
        }
        [self.h[10], self.h[11]] = [h10, h11];
        self.g = g;
        self.cost = cost;
    }
}

impl Normal {
    /// All bytes zero (the flags `false` too), so it is set by a few vector stores
    /// rather than copied from a constant; [`Normal::accumulate`] sets every field.
    pub(crate) const ZERO: Normal = Normal {
        h: [0.0; PACKED],
        g: [0.0; 6],
        cost: 0.0,
        within_tolerance: false,
        finite: false,
    };

    /// Accumulates the problem at `x` into `self`; `Err` on an undefined geometry.
    ///
    /// The evaluation hands its rows to a buffer (`rows`, the solve's scratch), and the
    /// sums are formed from the buffer after the evaluation, [`ROWS`] rows at a time.
    /// The evaluation calls out of line (the pulleys, `atan`) and every vector register
    /// is lost at a call, so sums carried through it would be stored and reloaded at
    /// every row; the tight loop of `Sums::add_rows` keeps them in registers
    /// (docs/estimation.md, "Real-time design").
    #[inline]
    pub(crate) fn accumulate<P: PoseProblem>(
        &mut self,
        problem: &mut P,
        x: &PoseVector,
        rows: &mut Rows,
    ) -> Result<(), EvalError> {
        let mut sums = Sums::ZERO;
        let mut len = 0;
        let mut within_tolerance = true;
        problem.evaluate(x, |r: Residual| {
            if len == ROWS {
                sums.add_rows(&rows.0);
                len = 0;
            }
            rows.0[len] = Row {
                j: r.row,
                value: r.value,
                weight: r.weight,
            };
            len += 1;
            within_tolerance &= r.value.abs() <= r.tolerance;
        })?;
        sums.add_rows(&rows.0[..len]);
        for (k, p) in sums.h.iter().enumerate() {
            [self.h[2 * k], self.h[2 * k + 1]] = p.lanes();
        }
        for (k, p) in sums.g.iter().enumerate() {
            [self.g[2 * k], self.g[2 * k + 1]] = p.lanes();
        }
        let cost = sums.cost;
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

    struct Listed(Vec<Residual>);

    impl PoseProblem for Listed {
        fn evaluate<F: FnMut(Residual)>(
            &mut self,
            _x: &PoseVector,
            mut sink: F,
        ) -> Result<(), EvalError> {
            self.0.iter().for_each(|r| sink(*r));
            Ok(())
        }
    }

    fn accumulated(rows: &[Residual]) -> Normal {
        let (mut n, mut scratch) = (Normal::ZERO, Rows::ZERO);
        n.accumulate(
            &mut Listed(rows.to_vec()),
            &PoseVector::zeros(),
            &mut scratch,
        )
        .unwrap();
        n
    }

    #[test]
    fn the_normal_equations_are_the_row_by_row_sums() {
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
        let n = accumulated(&rows);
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
        assert!(!accumulated(&bad).finite);
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn every_sum_is_bit_for_bit_the_sequential_one_past_a_full_buffer() {
        // More rows than the buffer holds (two flushes and a part), badly scaled as
        // J^T W J is, some orientation-only: each entry must be exactly the sum of
        // `(w j_a) j_b` in row order, the arithmetic of a plain row-by-row loop.
        let f = |i: usize, k: usize| ((i * 7 + k * 13 + 1) as f64 * 0.37).sin();
        let rows: Vec<Residual> = (0..2 * ROWS + 5)
            .map(|i| {
                let mut row: [f64; 6] =
                    std::array::from_fn(|k| f(i, k) * [1e3, 1e3, 1e3, 1.0, 1.0, 1e-2][k]);
                if i % 4 == 1 {
                    row[..3].fill(0.0);
                }
                Residual {
                    value: f(i, 9) * 1e-3,
                    weight: 1e6 * (1.0 + f(i, 11).abs()),
                    tolerance: 1.0,
                    row,
                }
            })
            .collect();
        let n = accumulated(&rows);
        let (mut h, mut g, mut cost) = ([[0.0_f64; 6]; 6], [0.0_f64; 6], 0.0_f64);
        for r in &rows {
            for a in 0..6 {
                let wj = r.weight * r.row[a];
                for b in a..6 {
                    h[a][b] += wj * r.row[b];
                }
                g[a] += wj * r.value;
            }
            cost += r.weight * r.value * r.value;
        }
        for a in 0..6 {
            for b in a..6 {
                assert_eq!(
                    n.h[packed(a, b)].to_bits(),
                    h[a][b].to_bits(),
                    "H[{a}][{b}]"
                );
            }
            assert_eq!(n.g[a].to_bits(), g[a].to_bits(), "g[{a}]");
        }
        assert_eq!(n.cost.to_bits(), (0.5 * cost).to_bits());
        assert!(n.finite && n.within_tolerance);
    }
}
