//! CMA-ES (Hansen's (μ/μ_w, λ) covariance-matrix adaptation evolution strategy) written as an
//! argmin [`Solver`]: argmin has none, and no well-kept crate implements argmin's traits. Each
//! iteration samples λ offspring from N(m, σ² C) with its own seeded generator, evaluates them
//! with one `bulk_cost` (in parallel), and updates mean, evolution paths, covariance and step
//! size with the standard default parameters (Hansen, "The CMA Evolution Strategy: A Tutorial",
//! 2016, Table 1). Works in the unit cube; the problem clamps and penalises excursions.
//!
//! A run has converged when its step σ·√max(diag C) falls below `tol_x` or its generations' best
//! costs over the last 10 + ⌈30 d/λ⌉ generations span less than `tol_fun` relative to the best
//! (Hansen 2016, appendix B, TolX and TolFun). With `ipop = true` a converged run starts again
//! (Auger & Hansen 2005, "A restart CMA evolution strategy with increasing population size"):
//! from a uniform point of the cube, with twice the offspring, until the phase's budget or clock
//! ends it ([`ipop_lambda`]); without it, the phase ends there.

use argmin::core::{
    CostFunction, Error, IterState, Problem, Solver, TerminationReason, TerminationStatus, KV,
};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The offspring of IPOP's restart `r` (0: the first run) from `first`: doubled per restart, at
/// most a tenth of the phase's budget (ten generations) and 1024 times `first`, never below it.
pub fn ipop_lambda(first: usize, r: u32, max_evaluations: Option<u64>) -> usize {
    let grown = first.saturating_mul(1usize << r.min(10));
    let cap = max_evaluations.map_or(usize::MAX, |m| (m / 10) as usize);
    grown.min(cap).max(first)
}

/// The CMA-ES solver.
#[derive(Debug, Clone)]
pub struct CmaEs {
    mean: DVector<f64>,
    sigma: f64,
    lambda: usize,
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
    pc: DVector<f64>,
    ps: DVector<f64>,
    c: DMatrix<f64>,
    generation: u64,
    rng: Xoshiro256PlusPlus,
    spare: Option<f64>,
    tol_x: f64,
    tol_fun: f64,
    /// The best cost of each generation, the last 10 + ⌈30 d/λ⌉ (TolFun's window).
    bests: std::collections::VecDeque<f64>,
}

impl CmaEs {
    /// The default offspring per generation in dimension `n`: 4 + ⌊3 ln n⌋ (Hansen 2016, Table 1).
    pub fn default_lambda(n: usize) -> usize {
        4 + (3.0 * (n as f64).ln()).floor() as usize
    }

    /// Start at `x0` with step size `sigma`; `lambda` offspring (default [`Self::default_lambda`]).
    pub fn new(x0: Vec<f64>, sigma: f64, lambda: Option<usize>, seed: u64) -> Self {
        let n = x0.len();
        let nf = n as f64;
        let lambda = lambda.unwrap_or_else(|| Self::default_lambda(n)).max(2);
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        CmaEs {
            mean: DVector::from_vec(x0),
            sigma,
            lambda,
            weights,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
            pc: DVector::zeros(n),
            ps: DVector::zeros(n),
            c: DMatrix::identity(n, n),
            generation: 0,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x000c_3ae5),
            spare: None,
            tol_x: 1e-12,
            tol_fun: 0.0,
            bests: Default::default(),
        }
    }

    /// Converged at a step below `tol_x`, or at best costs spanning less than `tol_fun`
    /// relative to the best over TolFun's window (0: off).
    pub fn with_tolerances(mut self, tol_x: f64, tol_fun: f64) -> Self {
        self.tol_x = tol_x;
        self.tol_fun = tol_fun;
        self
    }

    /// TolFun's window: 10 + ⌈30 d/λ⌉ generations.
    fn window(&self) -> usize {
        10 + (30 * self.mean.len()).div_ceil(self.lambda)
    }

    /// A standard normal deviate (Box–Muller, both halves used).
    fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let t = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * t.sin());
        r * t.cos()
    }
}

type St = IterState<Vec<f64>, (), (), (), (), f64>;

impl<O> Solver<O, St> for CmaEs
where
    O: CostFunction<Param = Vec<f64>, Output = f64> + argmin::core::SyncAlias,
{
    fn name(&self) -> &str {
        "CMA-ES"
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: St,
    ) -> Result<(St, Option<KV>), Error> {
        let n = self.mean.len();
        // C = B diag(D²) Bᵀ
        let sym = (&self.c + self.c.transpose()) * 0.5;
        let eig = sym.symmetric_eigen();
        let b = eig.eigenvectors;
        let d: DVector<f64> = eig.eigenvalues.map(|v| v.max(1e-20).sqrt());
        let mut xs = Vec::with_capacity(self.lambda);
        let mut ys = Vec::with_capacity(self.lambda);
        for _ in 0..self.lambda {
            let z = DVector::from_fn(n, |_, _| self.normal());
            let y = &b * z.component_mul(&d);
            let x = &self.mean + &y * self.sigma;
            xs.push(x.iter().copied().collect::<Vec<f64>>());
            ys.push(y);
        }
        let costs = problem.bulk_cost(&xs)?;
        let mut order: Vec<usize> = (0..self.lambda).collect();
        order.sort_by(|&i, &j| costs[i].total_cmp(&costs[j]).then(i.cmp(&j)));
        let mut yw = DVector::zeros(n);
        for (w, &i) in self.weights.iter().zip(&order) {
            yw += &ys[i] * *w;
        }
        self.mean += &yw * self.sigma;
        let inv_sqrt = &b * DMatrix::from_diagonal(&d.map(|v| 1.0 / v)) * b.transpose();
        self.ps = &self.ps * (1.0 - self.cs)
            + (&inv_sqrt * &yw) * (self.cs * (2.0 - self.cs) * self.mueff).sqrt();
        self.generation += 1;
        let ps_norm = self.ps.norm();
        let hsig =
            ps_norm / (1.0 - (1.0 - self.cs).powi(2 * self.generation as i32)).sqrt() / self.chi_n
                < 1.4 + 2.0 / (n as f64 + 1.0);
        let h = if hsig { 1.0 } else { 0.0 };
        self.pc = &self.pc * (1.0 - self.cc)
            + &yw * (h * (self.cc * (2.0 - self.cc) * self.mueff).sqrt());
        let mut rank_mu = DMatrix::zeros(n, n);
        for (w, &i) in self.weights.iter().zip(&order) {
            rank_mu += &ys[i] * ys[i].transpose() * *w;
        }
        self.c = &self.c * (1.0 - self.c1 - self.cmu)
            + (&self.pc * self.pc.transpose() + &self.c * ((1.0 - h) * self.cc * (2.0 - self.cc)))
                * self.c1
            + rank_mu * self.cmu;
        self.sigma *= ((self.cs / self.damps) * (ps_norm / self.chi_n - 1.0)).exp();
        let best = order[0];
        self.bests.push_back(costs[best]);
        if self.bests.len() > self.window() {
            self.bests.pop_front();
        }
        Ok((state.param(xs[best].clone()).cost(costs[best]), None))
    }

    fn terminate(&mut self, _state: &St) -> TerminationStatus {
        let max_c = self.c.diagonal().iter().copied().fold(0.0, f64::max);
        let (lo, hi) = self
            .bests
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &c| {
                (l.min(c), h.max(c))
            });
        let flat = self.tol_fun > 0.0
            && self.bests.len() >= self.window()
            && hi - lo <= self.tol_fun * lo.abs().max(f64::MIN_POSITIVE);
        if self.sigma * max_c.sqrt() < self.tol_x || !self.sigma.is_finite() || flat {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}
