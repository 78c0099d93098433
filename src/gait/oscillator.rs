//! The Gaussian-kernel nonlinear oscillator of \[G\] eqs. (1)–(4) (`docs/model.md` §1.1):
//!
//! ```text
//! ż = Ω( α(β(g − y) − z) + f(φ) ),   ẏ = Ω z,   φ̇ = Ω
//! f(φ) = r Σ_i ψ_i w_i / Σ_i ψ_i,    ψ_i = exp( h (cos(φ − c_i) − 1) ),  c_i = 2π i/N
//! ```
//!
//! The weights change only between gait cycles and only the kernels within about ±0.5 rad of φ
//! contribute, so [`ForcingTable`] samples f on a fine periodic phase grid once per weight update
//! (the kernel values on that grid are shift-invariant, so a rebuild is a banded convolution) and
//! evaluates it by 4-point Lagrange interpolation. [`Kernels::forcing_exact`] is the plain N-kernel
//! sum, kept for checking.

use std::f64::consts::TAU;

use super::config::OscillatorConfig;
use crate::core::{Mask, Real};

/// Relative kernel value below which a kernel is taken as zero.
const KERNEL_CUTOFF: f64 = 1e-17;
/// Minimum number of points of the forcing table.
const TABLE_MIN_POINTS: usize = 4096;

/// The kernel set: centres c_i and width h.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernels {
    /// N.
    pub n: usize,
    /// h.
    pub width: f64,
    /// r.
    pub amplitude: f64,
    /// Kernels on each side of φ that contribute above `KERNEL_CUTOFF`.
    pub half_band: usize,
}

impl Kernels {
    /// From the oscillator configuration.
    pub fn new(cfg: &OscillatorConfig) -> Self {
        let n = cfg.kernels;
        let spacing = TAU / n as f64;
        // ψ(d) < cutoff  ⇔  cos d < 1 + ln(cutoff)/h
        let c = 1.0 + KERNEL_CUTOFF.ln() / cfg.width;
        let half_band = if c <= -1.0 {
            n / 2
        } else {
            ((c.acos() / spacing).ceil() as usize + 1).min(n / 2)
        };
        Kernels {
            n,
            width: cfg.width,
            amplitude: cfg.amplitude,
            half_band,
        }
    }

    /// Centre c_i = 2π i/N.
    #[inline]
    pub fn centre(&self, i: usize) -> f64 {
        TAU * i as f64 / self.n as f64
    }

    /// ψ at phase distance d. \[G\] eq. (4).
    #[inline(always)]
    pub fn psi(&self, d: f64) -> f64 {
        (self.width * (d.cos() - 1.0)).exp()
    }

    /// f(φ) by the exact N-kernel sum. \[G\] eq. (3).
    #[inline(always)]
    pub fn forcing_exact(&self, w: &[f64], phi: f64) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for (i, &wi) in w.iter().enumerate() {
            let p = self.psi(phi - self.centre(i));
            num += p * wi;
            den += p;
        }
        self.amplitude * num / den
    }

    /// The normalised basis a_i(φ) = r ψ_i/Σψ of the kernels that contribute at φ, as
    /// (index, value) pairs: f(φ) = Σ a_i w_i.
    pub fn basis(&self, phi: f64, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let n = self.n as i64;
        let nearest = (phi.rem_euclid(TAU) / TAU * self.n as f64).round() as i64;
        let hb = self.half_band as i64;
        let lo = nearest - hb;
        let hi = if 2 * hb + 1 > n {
            lo + n - 1
        } else {
            nearest + hb
        };
        let mut den = 0.0;
        for j in lo..=hi {
            let i = j.rem_euclid(n) as usize;
            let p = self.psi(phi - self.centre(i));
            den += p;
            out.push((i, p));
        }
        for (_, v) in out.iter_mut() {
            *v *= self.amplitude / den;
        }
    }
}

/// f(φ) of both joints on a periodic grid, interpolated between grid points.
#[derive(Debug, Clone)]
pub struct ForcingTable {
    kernels: Kernels,
    /// Grid points per kernel spacing.
    per_kernel: usize,
    /// Grid points over 2π.
    points: usize,
    /// Grid offsets summed on each side of a point.
    band: usize,
    /// ψ at grid offsets −band..=band.
    psi_band: Vec<f64>,
    /// r/Σψ at every grid point.
    norm: Vec<f64>,
    /// Padded table: value at grid j is `values[j + 1]`, for j = −1 ..= points + 1; one pair per
    /// point ([hip, knee]).
    values: Vec<[f64; 2]>,
    inv_step: f64,
}

impl ForcingTable {
    /// Precompute the kernel values on the grid; the table itself is set by [`Self::set_weights`].
    pub fn new(kernels: Kernels) -> Self {
        let per_kernel = TABLE_MIN_POINTS.div_ceil(kernels.n);
        let points = per_kernel * kernels.n;
        let step = TAU / points as f64;
        let band = band_points(&kernels, per_kernel, points);
        // offsets −band ..= band, without counting the antipode twice when all kernels are summed
        let len = (2 * band + 1).min(points);
        let psi_band: Vec<f64> = (0..len)
            .map(|k| kernels.psi((k as f64 - band as f64) * step))
            .collect();
        let mut table = ForcingTable {
            kernels,
            per_kernel,
            points,
            band,
            psi_band,
            norm: Vec::new(),
            values: vec![[0.0; 2]; points + 3],
            inv_step: points as f64 / TAU,
        };
        // r/Σψ from the same banded sum with unit weights.
        let ones = vec![1.0; table.kernels.n];
        table.norm = table
            .convolve(&ones)
            .iter()
            .map(|s| table.kernels.amplitude / s)
            .collect();
        table
    }

    /// The kernel set.
    pub fn kernels(&self) -> &Kernels {
        &self.kernels
    }

    /// Σ_i ψ(φ_j − c_i) w_i at every grid point j: each kernel's band of ψ values is added,
    /// weighted, into the table (a periodic banded convolution). In AVX2 registers where the CPU
    /// has them: the same products and sums in the same order.
    fn convolve(&self, w: &[f64]) -> Vec<f64> {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.convolve_avx2(w) };
        }
        self.convolve_in(w)
    }

    /// [`Self::convolve`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn convolve_avx2(&self, w: &[f64]) -> Vec<f64> {
        self.convolve_in(w)
    }

    /// [`Self::convolve`] in the instruction set of its caller.
    #[inline(always)]
    fn convolve_in(&self, w: &[f64]) -> Vec<f64> {
        let points = self.points;
        let mut acc = vec![0.0f64; points];
        for (i, &wi) in w.iter().enumerate() {
            // grid index of offset d from centre i: (i·pk + d) mod points, d ∈ [−band, band]
            let start = (i * self.per_kernel + points - self.band) % points;
            let mut k = 0;
            while k < self.psi_band.len() {
                let j0 = (start + k) % points;
                let run = (points - j0).min(self.psi_band.len() - k);
                for (a, &p) in acc[j0..j0 + run].iter_mut().zip(&self.psi_band[k..k + run]) {
                    *a += p * wi;
                }
                k += run;
            }
        }
        acc
    }

    /// Rebuild the table for new weights of both joints.
    pub fn set_weights(&mut self, w: [&[f64]; 2]) {
        let (hip, knee) = (self.convolve(w[0]), self.convolve(w[1]));
        for (j, ((a, b), s)) in hip.iter().zip(&knee).zip(&self.norm).enumerate() {
            self.values[j + 1] = [a * s, b * s];
        }
        let p = self.points;
        self.values[0] = self.values[p];
        self.values[p + 1] = self.values[1];
        self.values[p + 2] = self.values[2];
    }

    /// f(φ) of [hip, knee], 4-point Lagrange interpolation on the table.
    #[inline(always)]
    pub fn eval(&self, phi: f64) -> [f64; 2] {
        Self::eval_lanes(|_| self, phi)
    }

    /// Do the two tables sample the same grid (so that [`Self::eval_lanes`] can take both)?
    pub fn same_grid(&self, other: &ForcingTable) -> bool {
        self.points == other.points
    }

    /// [`Self::eval`] per lane, lane `l` on `table(l)`; every table on the same grid
    /// ([`Self::same_grid`]). The grid position and the interpolation weights are lane
    /// arithmetic, only the table look-up is per lane.
    #[inline(always)]
    pub fn eval_lanes<'a, F: Real>(table: impl Fn(usize) -> &'a ForcingTable, phi: F) -> [F; 2] {
        let grid = table(0);
        let mut u = phi * grid.inv_step;
        let p = grid.points as f64;
        let inside = u.ge(F::splat(0.0)) & u.lt(F::splat(p));
        if !inside.all() {
            u = F::select(inside, u, u - (u / p).floor() * p);
        }
        let zero = F::splat(0.0);
        let (mut at, mut v) = (zero, [[zero; 2]; 4]);
        for l in 0..F::LANES {
            let j = (u.lane(l) as usize).min(grid.points - 1);
            at.set_lane(l, j as f64);
            for (vk, row) in v.iter_mut().zip(&table(l).values[j..j + 4]) {
                vk[0].set_lane(l, row[0]);
                vk[1].set_lane(l, row[1]);
            }
        }
        let s = u - at;
        // weights of points j−1, j, j+1, j+2
        let c0 = -s * (s - 1.0) * (s - 2.0) / 6.0;
        let c1 = (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0;
        let c2 = -(s + 1.0) * s * (s - 2.0) / 2.0;
        let c3 = (s + 1.0) * s * (s - 1.0) / 6.0;
        [
            c0 * v[0][0] + c1 * v[1][0] + c2 * v[2][0] + c3 * v[3][0],
            c0 * v[0][1] + c1 * v[1][1] + c2 * v[2][1] + c3 * v[3][1],
        ]
    }
}

/// Grid offsets on each side of a point within which kernels are summed.
fn band_points(k: &Kernels, per_kernel: usize, points: usize) -> usize {
    if 2 * k.half_band + 1 >= k.n {
        points / 2
    } else {
        k.half_band * per_kernel
    }
}

/// The oscillator's right-hand side for one joint: (ẏ, ż) given (y, z), Ω and f. \[G\] eqs. (1)–(2).
#[inline]
pub fn oscillator_rhs(cfg: &OscillatorConfig, omega: f64, y: f64, z: f64, f: f64) -> (f64, f64) {
    OscillatorConstants::of(cfg).rhs(omega, y, z, f)
}

/// The oscillator's constants α, β, g per lane.
#[derive(Debug, Clone, Copy)]
pub struct OscillatorConstants<F: Real> {
    /// α.
    pub alpha: F,
    /// β.
    pub beta: F,
    /// g.
    pub goal: F,
}

impl OscillatorConstants<f64> {
    /// Of one configuration.
    #[inline(always)]
    pub fn of(cfg: &OscillatorConfig) -> Self {
        OscillatorConstants {
            alpha: cfg.alpha,
            beta: cfg.beta,
            goal: cfg.goal,
        }
    }
}

impl<F: Real> OscillatorConstants<F> {
    /// Lane `i` from `cfg(i)`.
    pub fn from_lanes<'a>(cfg: impl Fn(usize) -> &'a OscillatorConfig) -> Self {
        OscillatorConstants {
            alpha: F::from_fn(|i| cfg(i).alpha),
            beta: F::from_fn(|i| cfg(i).beta),
            goal: F::from_fn(|i| cfg(i).goal),
        }
    }

    /// (ẏ, ż) given (y, z), Ω and f, per lane. \[G\] eqs. (1)–(2).
    #[inline(always)]
    pub fn rhs(&self, omega: F, y: F, z: F, f: F) -> (F, F) {
        let zdot = omega * (self.alpha * (self.beta * (self.goal - y) - z) + f);
        (omega * z, zdot)
    }
}

/// Target forcing of a phase-domain sample (y, y′, y″): f = y″ − α(β(g − y) − y′).
/// \[G\] eq. (5)–(6) in phase form (`docs/model.md` §1.2).
#[inline]
pub fn target_forcing(cfg: &OscillatorConfig, y: f64, yp: f64, ypp: f64) -> f64 {
    ypp - cfg.alpha * (cfg.beta * (cfg.goal - y) - yp)
}

/// One joint's oscillator alone at constant Ω, integrated by RK4 from (y0, z0) at φ = 0 with the
/// exact forcing; returns (φ, y) at every step. For checking the oscillator's own behaviour.
pub fn free_run(
    cfg: &OscillatorConfig,
    kernels: &Kernels,
    w: &[f64],
    omega: f64,
    start: (f64, f64),
    dt: f64,
    steps: usize,
) -> Vec<(f64, f64)> {
    use crate::core::{rk4_step, State};
    let f = |_t: f64, x: &State<3>| {
        let (yd, zd) = oscillator_rhs(cfg, omega, x[1], x[2], kernels.forcing_exact(w, x[0]));
        State::<3>::new(omega, yd, zd)
    };
    let mut x = State::<3>::new(0.0, start.0, start.1);
    let mut out = Vec::with_capacity(steps + 1);
    out.push((x[0], x[1]));
    for i in 0..steps {
        x = rk4_step(f, i as f64 * dt, &x, dt);
        out.push((x[0], x[1]));
    }
    out
}

crate::lane_splice!(OscillatorConstants { alpha, beta, goal });

#[cfg(test)]
mod tests {
    use super::*;

    fn weights(n: usize, seed: f64) -> Vec<f64> {
        (0..n)
            .map(|i| (i as f64 * 0.37 + seed).sin() * 3.0 + (i as f64 * 1.7).cos())
            .collect()
    }

    #[test]
    fn table_agrees_with_exact_sum() {
        for &(n, width) in &[(100usize, 250.0), (30, 75.0), (7, 2.0)] {
            let cfg = OscillatorConfig {
                kernels: n,
                width,
                ..Default::default()
            };
            let k = Kernels::new(&cfg);
            let (w0, w1) = (weights(n, 0.1), weights(n, 2.0));
            let mut t = ForcingTable::new(k.clone());
            t.set_weights([&w0, &w1]);
            let (mut lo, mut hi, mut err) = (f64::MAX, f64::MIN, 0.0f64);
            for i in 0..20_000 {
                let phi = i as f64 * 0.001_234_5 - 3.0;
                let e = k.forcing_exact(&w0, phi);
                lo = lo.min(e);
                hi = hi.max(e);
                err = err.max((t.eval(phi)[0] - e).abs());
                err = err.max((t.eval(phi)[1] - k.forcing_exact(&w1, phi)).abs());
            }
            assert!(
                err <= 1e-6 * (hi - lo),
                "N={n}: err {err} range {}",
                hi - lo
            );
        }
    }

    #[test]
    fn basis_sums_to_amplitude_and_matches_exact() {
        let cfg = OscillatorConfig::default();
        let k = Kernels::new(&cfg);
        let w = weights(cfg.kernels, 0.5);
        let mut b = Vec::new();
        for &phi in &[0.0, 0.01, 3.1, 6.27] {
            k.basis(phi, &mut b);
            let s: f64 = b.iter().map(|(_, v)| v).sum();
            assert!((s - cfg.amplitude).abs() < 1e-12);
            let f: f64 = b.iter().map(|&(i, v)| v * w[i]).sum();
            assert!((f - k.forcing_exact(&w, phi)).abs() < 1e-12);
        }
    }
}
