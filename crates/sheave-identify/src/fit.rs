//! Bin peaks, kernel-density weights and the weighted least-squares fits of the
//! tension-aware paper's Section 4.

use faer::Mat;
use faer::linalg::solvers::SolveLstsq;
use serde::Serialize;

/// Peak errors of fixed-width tension bins.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Bins {
    /// Bin width (N).
    pub width: f64,
    /// Tension of each bin's peak sample (N), increasing.
    pub tau: Vec<f64>,
    /// Peak `|error|` of each bin.
    pub peak: Vec<f64>,
    /// Samples in each bin.
    pub count: Vec<usize>,
}

/// Groups `(tau, err)` samples into bins `[k w, (k + 1) w)` and keeps each bin's
/// largest error, paired with the tension at which it occurred (so the envelope is
/// located to better than a bin width). Samples with a non-finite value are a caller
/// error and are not passed here.
pub fn bin_peaks(tau: &[f64], err: &[f64], width: f64) -> Bins {
    let mut idx: Vec<usize> = (0..tau.len()).collect();
    idx.sort_by(|&a, &b| tau[a].total_cmp(&tau[b]));
    let mut bins = Bins {
        width,
        ..Default::default()
    };
    let mut current = i64::MIN;
    for k in idx {
        let b = (tau[k] / width).floor() as i64;
        if b != current {
            current = b;
            bins.tau.push(tau[k]);
            bins.peak.push(err[k]);
            bins.count.push(1);
        } else {
            let last = bins.peak.len() - 1;
            bins.count[last] += 1;
            if err[k] > bins.peak[last] {
                bins.peak[last] = err[k];
                bins.tau[last] = tau[k];
            }
        }
    }
    bins
}

/// Silverman's rule-of-thumb bandwidth `0.9 min(sd, IQR / 1.34) n^(-1/5)` (N).
pub fn silverman_bandwidth(samples: &[f64]) -> f64 {
    if samples.len() < 2 {
        // No spread to measure: a 1 N kernel (assumed), so weights stay defined.
        return 1.0;
    }
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let sd = (samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    let mut s = samples.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| s[((p * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)];
    let iqr = q(0.75) - q(0.25);
    let spread = if iqr > 0.0 { sd.min(iqr / 1.34) } else { sd };
    (0.9 * spread * n.powf(-0.2)).max(1e-9)
}

/// Density-aware weights: a Gaussian kernel density estimate of the tension samples
/// (Silverman bandwidth) evaluated at each bin's tension, normalised to a maximum of 1.
///
/// A bin's peak is the largest of its samples, so it estimates the true envelope
/// better the more samples the bin holds; the weight follows the sample density so
/// that sparsely visited tensions, whose peaks are low and noisy, pull the fit less.
/// (The density is evaluated through a 0.1 N histogram of the samples, exact to well
/// within the bandwidth.)
pub fn kde_weights(samples: &[f64], at: &[f64]) -> (Vec<f64>, f64) {
    let h = silverman_bandwidth(samples);
    let lo = samples.iter().cloned().fold(f64::INFINITY, f64::min);
    let step = 0.1_f64.min(h / 4.0);
    let mut hist: Vec<f64> = Vec::new();
    for &x in samples {
        let k = ((x - lo) / step) as usize;
        if hist.len() <= k {
            hist.resize(k + 1, 0.0);
        }
        hist[k] += 1.0;
    }
    let dens: Vec<f64> = at
        .iter()
        .map(|&t| {
            hist.iter()
                .enumerate()
                .filter(|(_, c)| **c > 0.0)
                .map(|(k, c)| {
                    let u = (t - (lo + (k as f64 + 0.5) * step)) / h;
                    c * (-0.5 * u * u).exp()
                })
                .sum::<f64>()
        })
        .collect();
    let max = dens
        .iter()
        .cloned()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    (dens.into_iter().map(|d| d / max).collect(), h)
}

/// A fitted envelope `e(tau) = sum_k theta_k phi_k(tau)` with its quality on the peaks.
#[derive(Clone, Debug, Serialize)]
pub struct Fit {
    /// Coefficients in the order of the model's parameters (linear: a, b; inverse:
    /// c, d; polynomial: constant term first).
    pub coefficients: Vec<f64>,
    /// Root-mean-square error of the fit on the bin peaks.
    pub rmse: f64,
    /// Coefficient of determination on the bin peaks.
    pub r2: f64,
    /// What the fit had to do that the data did not say (a constraint became active).
    pub note: Option<String>,
}

/// Weighted linear least squares `min sum w (y - Phi theta)^2` by QR (faer).
fn lstsq(phi: &[Vec<f64>], y: &[f64], w: &[f64]) -> Option<Vec<f64>> {
    let n = y.len();
    let p = phi.len();
    if n < p {
        return None;
    }
    let a = Mat::from_fn(n, p, |i, j| w[i].sqrt() * phi[j][i]);
    let b = Mat::from_fn(n, 1, |i, _| w[i].sqrt() * y[i]);
    let x = a.qr().solve_lstsq(&b);
    let theta: Vec<f64> = (0..p).map(|j| x[(j, 0)]).collect();
    theta.iter().all(|v| v.is_finite()).then_some(theta)
}

fn quality(y: &[f64], pred: &[f64]) -> (f64, f64) {
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let ss_res: f64 = y.iter().zip(pred).map(|(a, b)| (a - b).powi(2)).sum();
    let ss_tot: f64 = y.iter().map(|a| (a - mean).powi(2)).sum();
    (
        (ss_res / n).sqrt(),
        if ss_tot > 0.0 {
            1.0 - ss_res / ss_tot
        } else {
            0.0
        },
    )
}

fn weighted_mean(y: &[f64], w: &[f64]) -> f64 {
    y.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / w.iter().sum::<f64>().max(f64::MIN_POSITIVE)
}

/// `e = a + b tau` with `b <= 0` enforced: when the unconstrained slope is not
/// negative, `b` is fixed at 0 and `a` is the weighted mean, and the note says so.
pub fn fit_linear(bins: &Bins, w: &[f64]) -> Option<Fit> {
    let ones = vec![1.0; bins.tau.len()];
    let mut theta = lstsq(&[ones, bins.tau.clone()], &bins.peak, w)?;
    let mut note = None;
    if theta[1] >= 0.0 {
        note = Some(format!(
            "the data show no fall of the error with tension (unconstrained slope b = {:.3e} >= 0); b fixed at 0",
            theta[1]
        ));
        theta = vec![weighted_mean(&bins.peak, w), 0.0];
    }
    let pred: Vec<f64> = bins.tau.iter().map(|t| theta[0] + theta[1] * t).collect();
    let (rmse, r2) = quality(&bins.peak, &pred);
    Some(Fit {
        coefficients: theta,
        rmse,
        r2,
        note,
    })
}

/// `e = c / tau + d` with `c >= 0` enforced likewise. Bins at `tau <= 0` are left out
/// of this fit (the model is undefined there), and the note counts them.
pub fn fit_inverse(bins: &Bins, w: &[f64]) -> Option<Fit> {
    let keep: Vec<usize> = (0..bins.tau.len()).filter(|&k| bins.tau[k] > 0.0).collect();
    let inv: Vec<f64> = keep.iter().map(|&k| 1.0 / bins.tau[k]).collect();
    let y: Vec<f64> = keep.iter().map(|&k| bins.peak[k]).collect();
    let ww: Vec<f64> = keep.iter().map(|&k| w[k]).collect();
    let mut theta = lstsq(&[inv.clone(), vec![1.0; keep.len()]], &y, &ww)?;
    let mut notes = Vec::new();
    if keep.len() < bins.tau.len() {
        notes.push(format!(
            "{} bins at tau <= 0 left out",
            bins.tau.len() - keep.len()
        ));
    }
    if theta[0] < 0.0 {
        notes.push(format!("the data show no growth of the error as tension falls (unconstrained c = {:.3e} < 0); c fixed at 0", theta[0]));
        theta = vec![0.0, weighted_mean(&y, &ww)];
    }
    let pred: Vec<f64> = inv.iter().map(|i| theta[0] * i + theta[1]).collect();
    let (rmse, r2) = quality(&y, &pred);
    Some(Fit {
        coefficients: theta,
        rmse,
        r2,
        note: (!notes.is_empty()).then(|| notes.join("; ")),
    })
}

/// `e = sum_k p_k tau^k`, `k = 0..=degree`, fitted in a scaled variable for
/// conditioning and returned in tension units.
pub fn fit_polynomial(bins: &Bins, w: &[f64], degree: usize) -> Option<Fit> {
    let scale = bins
        .tau
        .iter()
        .cloned()
        .fold(0.0_f64, |a, t| a.max(t.abs()))
        .max(1.0);
    let phi: Vec<Vec<f64>> = (0..=degree)
        .map(|k| {
            bins.tau
                .iter()
                .map(|t| (t / scale).powi(k as i32))
                .collect()
        })
        .collect();
    let theta_s = lstsq(&phi, &bins.peak, w)?;
    let theta: Vec<f64> = theta_s
        .iter()
        .enumerate()
        .map(|(k, c)| c / scale.powi(k as i32))
        .collect();
    let pred: Vec<f64> = bins
        .tau
        .iter()
        .map(|t| theta.iter().rev().fold(0.0, |acc, c| acc * t + c))
        .collect();
    let (rmse, r2) = quality(&bins.peak, &pred);
    Some(Fit {
        coefficients: theta,
        rmse,
        r2,
        note: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_and_exact_fits() {
        let tau: Vec<f64> = (0..2000).map(|k| 20.0 + k as f64 * 0.09).collect();
        let e_lin: Vec<f64> = tau.iter().map(|t| 0.01 - 3e-5 * t).collect();
        let bins = bin_peaks(&tau, &e_lin, 1.0);
        assert_eq!(bins.tau.len(), 180);
        assert!(bins.count.iter().all(|&c| (11..=12).contains(&c)));
        let (w, h) = kde_weights(&tau, &bins.tau);
        assert!(h > 0.0 && w.iter().all(|&x| x > 0.0 && x <= 1.0));
        let f = fit_linear(&bins, &w).unwrap();
        assert!(
            (f.coefficients[0] - 0.01).abs() < 1e-12 && (f.coefficients[1] + 3e-5).abs() < 1e-14
        );
        assert!(f.r2 > 0.999999 && f.note.is_none());
        let e_inv: Vec<f64> = tau.iter().map(|t| 0.2 / t + 0.003).collect();
        let f = fit_inverse(&bin_peaks(&tau, &e_inv, 1.0), &w).unwrap();
        assert!(
            (f.coefficients[0] - 0.2).abs() < 1e-10 && (f.coefficients[1] - 0.003).abs() < 1e-12
        );
        let e_pol: Vec<f64> = tau.iter().map(|t| 0.02 - 2e-4 * t + 6e-7 * t * t).collect();
        let f = fit_polynomial(&bin_peaks(&tau, &e_pol, 1.0), &w, 2).unwrap();
        assert!(
            (f.coefficients[2] - 6e-7).abs() < 1e-13,
            "{:?}",
            f.coefficients
        );
    }

    #[test]
    fn positive_slope_is_reported_and_clamped() {
        let tau: Vec<f64> = (0..500).map(|k| 20.0 + k as f64 * 0.2).collect();
        let e: Vec<f64> = tau.iter().map(|t| 0.001 + 1e-5 * t).collect();
        let bins = bin_peaks(&tau, &e, 1.0);
        let (w, _) = kde_weights(&tau, &bins.tau);
        let f = fit_linear(&bins, &w).unwrap();
        assert_eq!(f.coefficients[1], 0.0);
        assert!(f.note.unwrap().contains("no fall"));
    }
}
