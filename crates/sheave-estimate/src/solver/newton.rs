//! The Newton step: the `L D L^T` factorisation of the packed normal matrix and the
//! two triangular solves, optionally with a Levenberg-Marquardt damping.

use super::{PACKED, packed};

/// The step `-H^-1 g` by the factorisation `H = L D L^T` (`L` unit lower triangular)
/// of the packed symmetric `h`; `None` when a pivot `D_jj` is not positive (`h` is not
/// positive definite, or not finite): the criterion of nalgebra's `Cholesky::new`,
/// whose squared diagonal these pivots are. Unlike Cholesky it takes no square root,
/// and the only division of each column is the one its successors wait for: the
/// factorisation lies on the solve's critical path (docs/estimation.md, "Performance").
#[inline]
pub(crate) fn newton_step(h: &[f64; PACKED], g: &[f64; 6]) -> Option<[f64; 6]> {
    damped_newton_step::<false>(h, &[0.0; 6], g)
}

/// The step of [`newton_step`] for `H + diag(damping)` when `DAMPED` (Levenberg-
/// Marquardt), without copying `H`: each pivot adds its damping as it is read.
#[allow(clippy::needless_range_loop)]
#[inline]
pub(crate) fn damped_newton_step<const DAMPED: bool>(
    h: &[f64; PACKED],
    damping: &[f64; 6],
    g: &[f64; 6],
) -> Option<[f64; 6]> {
    // l[i][k] = L_ik and ld[i][k] = L_ik D_kk, k < i; inv[j] = 1 / D_jj.
    let mut l = [[0.0_f64; 6]; 6];
    let mut ld = [[0.0_f64; 6]; 6];
    let mut inv = [0.0_f64; 6];
    let mut pivots_positive = true;
    unroll6!(jc => {
        let mut d = if DAMPED {
            h[packed(jc, jc)] + damping[jc]
        } else {
            h[packed(jc, jc)]
        };
        // L_jk (L_jk D_kk), not (L_jk D_kk)^2 / D_kk: that square would be ready
        // before the division it waits for (one product fewer on the chain, about 1 %
        // of a solve), but it overflows or underflows for entries of H beyond about
        // 1e+-154, where this form holds as nalgebra's Cholesky does (tested).
        for k in 0..jc {
            d -= l[jc][k] * ld[jc][k];
        }
        pivots_positive &= d > 0.0;
        inv[jc] = 1.0 / d;
        for i in jc + 1..6 {
            let mut v = h[packed(jc, i)];
            for k in 0..jc {
                v -= l[i][k] * ld[jc][k];
            }
            ld[i][jc] = v;
            l[i][jc] = v * inv[jc];
        }
    });
    // One test at the end: a non-positive pivot makes every later value meaningless,
    // and the step is discarded.
    if !pivots_positive {
        return None;
    }
    // L y = g, then D L^T z = y; the step is -z.
    let mut y = [0.0_f64; 6];
    unroll6!(i => {
        let mut v = g[i];
        for k in 0..i {
            v -= l[i][k] * y[k];
        }
        y[i] = v;
    });
    unroll6!(ir => {
        let i = 5 - ir;
        // The latest value, y[i + 1], last: one product and one difference after it.
        let mut v = y[i] * inv[i];
        for k in (i + 1..6).rev() {
            v -= l[k][i] * y[k];
        }
        y[i] = v;
    });
    Some(y.map(|v| -v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, Vector6};

    fn packed_of(m: &Matrix6<f64>) -> [f64; PACKED] {
        let mut h = [0.0; PACKED];
        for a in 0..6 {
            for b in a..6 {
                h[packed(a, b)] = m[(a, b)];
            }
        }
        h
    }

    /// A badly scaled positive definite `H = J^T J`, as `J^T W J` is (m and rad
    /// columns), and a gradient `g`, varied by `seed`. The sine of a non-linear index
    /// gives full rank (the sine of a linear one has rank 2).
    fn system(seed: u32) -> (Matrix6<f64>, Vector6<f64>) {
        let f = |a: usize, b: usize| {
            ((seed as f64 + 1.3) * (a * a * 13 + b * b * b * 7 + a * b * 5 + 1) as f64).sin()
        };
        let j = nalgebra::SMatrix::<f64, 11, 6>::from_fn(|r, c| {
            f(r, c) * [1e3, 1e3, 1e3, 1.0, 1.0, 1e-2][c]
        });
        (j.transpose() * j, Vector6::from_fn(|a, _| f(a, 9)))
    }

    fn lanes(g: &Vector6<f64>) -> [f64; 6] {
        [g[0], g[1], g[2], g[3], g[4], g[5]]
    }

    /// Every entry of `got` within `1e-9 |want|_max` of `want`.
    fn assert_step(got: &[f64; 6], want: &Vector6<f64>, what: &str) {
        for k in 0..6 {
            assert!(
                (got[k] - want[k]).abs() <= 1e-9 * want.amax(),
                "{what}: {got:?} vs {want}"
            );
        }
    }

    #[test]
    fn newton_step_agrees_with_nalgebra_cholesky() {
        for seed in 0..50_u32 {
            let (m, g) = system(seed);
            let want = -m.cholesky().expect("positive definite").solve(&g);
            let got = newton_step(&packed_of(&m), &lanes(&g)).expect("positive definite");
            assert_step(&got, &want, &format!("seed {seed}"));
        }
    }

    #[test]
    fn the_damped_step_agrees_with_nalgebra_cholesky_of_the_damped_matrix() {
        // Levenberg-Marquardt's system H + diag(damping).
        for seed in 0..50_u32 {
            let (m, g) = system(seed);
            for lambda in [1e-6, 1e-2, 1.0, 1e4] {
                let damping: [f64; 6] = std::array::from_fn(|k| lambda * m[(k, k)]);
                let damped = m + Matrix6::from_diagonal(&Vector6::from(damping));
                let want = -damped.cholesky().expect("positive definite").solve(&g);
                let got = damped_newton_step::<true>(&packed_of(&m), &damping, &lanes(&g))
                    .expect("positive definite");
                assert_step(&got, &want, &format!("seed {seed}, lambda {lambda}"));
            }
        }
    }

    #[test]
    fn the_step_of_a_scaled_system_is_the_same_step() {
        // (s H) dx = -(s g) has the step of H dx = -g for any s > 0 whose products stay
        // finite and normal: nalgebra's Cholesky gives it for s = 1e-170 to 1e160 (H's
        // entries up to about 1e6 here, so s H from about 1e-170 to 1e166); weights
        // 1 / e^2 of an error model's e from 1e-80 to 1e80 scale H so.
        let (m, g) = system(1);
        let want = -m.cholesky().expect("positive definite").solve(&g);
        for s in [1e-170, 1e-160, 1e-150, 1e150, 1e160] {
            let (ms, gs) = (m * s, g * s);
            let reference = -ms
                .cholesky()
                .expect("nalgebra: positive definite")
                .solve(&gs);
            assert_step(&lanes(&reference), &want, &format!("nalgebra at {s:e}"));
            let got = newton_step(&packed_of(&ms), &lanes(&gs))
                .unwrap_or_else(|| panic!("scale {s:e}: refused as not positive definite"));
            assert_step(&got, &want, &format!("scale {s:e}"));
        }
    }

    #[test]
    fn newton_step_refuses_what_cholesky_refuses() {
        let mut m = Matrix6::<f64>::identity();
        m[(4, 4)] = 0.0;
        assert!(newton_step(&packed_of(&m), &[1.0; 6]).is_none());
        m[(4, 4)] = -1.0;
        assert!(newton_step(&packed_of(&m), &[1.0; 6]).is_none());
        m[(4, 4)] = f64::NAN;
        assert!(newton_step(&packed_of(&m), &[1.0; 6]).is_none());
        // Rank 5: the last pivot cancels to zero, for nalgebra too.
        let mut r5 = Matrix6::<f64>::identity();
        r5[(4, 5)] = 1.0;
        r5[(5, 4)] = 1.0;
        assert!(r5.cholesky().is_none());
        assert!(newton_step(&packed_of(&r5), &[1.0; 6]).is_none());
    }
}
