//! Kernel-weight fitting, \[G\] eqs. (5)–(8) and `docs/model.md` §1.2: from phase samples of a target
//! forcing f_target(φ_t), find the weights w with f(φ; w) ≈ f_target.
//!
//! - [`fit_eq8`]: \[G\] eq. (8), w_i = f_target(c_i)/r, linearly interpolated at c_i from the
//!   samples, periodically in φ;
//! - [`fit_least_squares`]: minimise Σ_t (f_target(φ_t) − f(φ_t; w))², linear in w, through the
//!   (banded) normal equations.

use std::cell::OnceCell;
use std::f64::consts::TAU;

use nalgebra::{DMatrix, DVector};

use super::oscillator::Kernels;

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer than two samples.
    #[error("fewer than two phase samples")]
    TooFewSamples,
    /// The normal equations are singular (samples do not cover every kernel).
    #[error("the least-squares normal equations are singular")]
    Singular,
    /// No weights meet every limit (range of motion, speed, trust region).
    #[error("the limits cannot all be met (infeasible constrained fit)")]
    Infeasible,
    /// The QP solver failed.
    #[error("constrained fit failed: {0}")]
    Solver(String),
}

/// The phases of a set of samples and their reduction to [0, 2π), computed once when first read:
/// the joints of one cycle are fitted on the same phases.
#[derive(Debug)]
pub struct Phases<'a> {
    phi: &'a [f64],
    reduced: OnceCell<Vec<f64>>,
}

impl<'a> Phases<'a> {
    /// Of the samples' (unwrapped) phases.
    pub fn new(phi: &'a [f64]) -> Self {
        Phases {
            phi,
            reduced: OnceCell::new(),
        }
    }

    /// The phases, rad.
    pub fn phi(&self) -> &'a [f64] {
        self.phi
    }

    /// The phases reduced to [0, 2π).
    pub fn reduced(&self) -> &[f64] {
        self.reduced
            .get_or_init(|| self.phi.iter().map(|p| p.rem_euclid(TAU)).collect())
    }
}

/// \[G\] eq. (8): w_i = f_target(c_i)/r. The phases ascending within one period [φ_0, φ_0 + 2π).
pub fn fit_eq8(k: &Kernels, phases: &Phases, f: &[f64]) -> Result<Vec<f64>, FitError> {
    let m = phases.phi().len();
    if m < 2 {
        return Err(FitError::TooFewSamples);
    }
    // Phases reduced to [0, 2π) are ascending after a rotation; find the wrap point.
    let u = phases.reduced();
    let start = (1..m).find(|&j| u[j] < u[j - 1]).unwrap_or(0);
    let ord: Vec<usize> = (0..m).map(|j| (start + j) % m).collect();
    let mut w = Vec::with_capacity(k.n);
    let mut j = 0usize; // ord[j] ≤ c < ord[j+1]
    for i in 0..k.n {
        let c = k.centre(i);
        while j < m && u[ord[j]] <= c {
            j += 1;
        }
        // bracket (left, right) with periodic wrap
        let (l, r, ul, ur) = if j == 0 {
            let l = ord[m - 1];
            (l, ord[0], u[l] - TAU, u[ord[0]])
        } else if j == m {
            let r = ord[0];
            (ord[m - 1], r, u[ord[m - 1]], u[r] + TAU)
        } else {
            (ord[j - 1], ord[j], u[ord[j - 1]], u[ord[j]])
        };
        let s = if ur > ul { (c - ul) / (ur - ul) } else { 0.0 };
        w.push((f[l] + s * (f[r] - f[l])) / k.amplitude);
    }
    Ok(w)
}

/// Least-squares weights over all samples.
pub fn fit_least_squares(k: &Kernels, phi: &[f64], f: &[f64]) -> Result<Vec<f64>, FitError> {
    if phi.len() < 2 {
        return Err(FitError::TooFewSamples);
    }
    let (ata, atb) = normal_equations(k, phi, f);
    solve_normal(ata, atb)
}

/// AᵀA and Aᵀb of the least-squares problem, A[t, i] = r ψ_i(φ_t)/Σψ(φ_t). Each sample touches
/// only the 2·half_band + 1 kernels around it, so AᵀA is accumulated as a periodic band.
pub fn normal_equations(k: &Kernels, phi: &[f64], f: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let n = k.n;
    let width = (2 * k.half_band + 1).min(n);
    // band[i * width + d] = AᵀA[i, (i + d) mod n]
    let mut band = vec![0.0f64; n * width];
    let mut atb = DVector::<f64>::zeros(n);
    let spacing = TAU / n as f64;
    let (sd, cd) = spacing.sin_cos();
    let mut a = vec![0.0f64; width];
    for (&p, &ft) in phi.iter().zip(f) {
        // kernels lo, lo+1, …, lo+width−1 (mod n) around φ
        let nearest = (p.rem_euclid(TAU) / spacing).round() as i64;
        let lo = nearest - (width as i64 - 1) / 2;
        // cos and sin of φ − c_lo, then the angle-subtraction recurrence
        let (mut s, mut c) = (p - lo as f64 * spacing).sin_cos();
        let mut den = 0.0;
        for v in a.iter_mut() {
            *v = (k.width * (c - 1.0)).exp();
            den += *v;
            let (sn, cn) = (s * cd - c * sd, c * cd + s * sd);
            s = sn;
            c = cn;
        }
        let scale = k.amplitude / den;
        for v in a.iter_mut() {
            *v *= scale;
        }
        let base = lo.rem_euclid(n as i64) as usize;
        for (u, &au) in a.iter().enumerate() {
            let i = (base + u) % n;
            atb[i] += au * ft;
            let row = &mut band[i * width..(i + 1) * width];
            for (d, &av) in a[u..].iter().enumerate() {
                row[d] += au * av;
            }
        }
    }
    let mut ata = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for d in 0..width {
            let j = (i + d) % n;
            let v = band[i * width + d];
            ata[(i, j)] += v;
            if d != 0 {
                ata[(j, i)] += v;
            }
        }
    }
    (ata, atb)
}

fn solve_normal(mut ata: DMatrix<f64>, atb: DVector<f64>) -> Result<Vec<f64>, FitError> {
    // A relative ridge far below the data's scale keeps the factorisation defined.
    let scale = (0..ata.nrows()).map(|i| ata[(i, i)]).fold(0.0, f64::max);
    if scale <= 0.0 {
        return Err(FitError::Singular);
    }
    for i in 0..ata.nrows() {
        ata[(i, i)] += 1e-12 * scale;
    }
    let chol = ata.cholesky().ok_or(FitError::Singular)?;
    Ok(chol.solve(&atb).iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::config::OscillatorConfig;

    #[test]
    fn eq8_interpolates_at_centres_and_wraps() {
        let k = Kernels::new(&OscillatorConfig::default());
        // samples offset from the centres, starting mid-period
        let m = 1000;
        let phi: Vec<f64> = (0..m)
            .map(|j| 3.0 + (j as f64 + 0.3) * TAU / m as f64)
            .collect();
        let f: Vec<f64> = phi.iter().map(|p| p.sin()).collect();
        let w = fit_eq8(&k, &Phases::new(&phi), &f).unwrap();
        for (i, wi) in w.iter().enumerate() {
            assert!((wi - k.centre(i).sin()).abs() < 1e-4, "kernel {i}");
        }
    }

    #[test]
    fn least_squares_reproduces_weights() {
        let cfg = OscillatorConfig::default();
        let k = Kernels::new(&cfg);
        let w0: Vec<f64> = (0..cfg.kernels).map(|i| (i as f64 * 0.2).cos()).collect();
        let phi: Vec<f64> = (0..2000).map(|j| j as f64 * TAU / 2000.0).collect();
        let f: Vec<f64> = phi.iter().map(|&p| k.forcing_exact(&w0, p)).collect();
        let w = fit_least_squares(&k, &phi, &f).unwrap();
        let err = w
            .iter()
            .zip(&w0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "max weight error {err}");
    }
}
