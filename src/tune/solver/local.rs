//! argmin's solvers over the evaluator: Nelder–Mead, particle swarm, simulated annealing and the
//! CMA-ES of [`super::cmaes`], each run by argmin's own [`Executor`].
//!
//! [`TuneProblem`] is the argmin problem: its cost is the study's first objective at the point
//! clamped into the unit cube (so no evaluation leaves the bounds) plus `bounds_weight` times the
//! squared distance the solver stepped outside (so solvers are pushed back in). Its
//! `bulk_cost` hands a whole swarm generation to the evaluator, which runs it in parallel with
//! ids in particle order. All random state is seeded from the study's seed (a restart's own
//! seed, [`Restart::seed`]), so a resumed study replays its solver exactly, reading finished
//! evaluations from the log.

use std::sync::Mutex;

use argmin::core::{CostFunction, Error, Executor, SyncAlias};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use argmin::solver::simulatedannealing::{Anneal, SimulatedAnnealing};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::cmaes::CmaEs;
use super::Restart;
use crate::tune::budget::{StopReason, Stopped};
use crate::tune::eval::Evaluator;

/// Annealing's default largest move per coordinate at T0, in the unit cube.
const ANNEALING_STEP: f64 = 0.25;

/// The argmin problem of a study.
pub struct TuneProblem<'a, 's> {
    ev: &'a Evaluator<'s>,
    bounds_weight: f64,
    /// Cost calls that must not be refused for a reached target or time limit (Nelder–Mead
    /// evaluates its initial simplex with `unwrap`).
    grace: Mutex<usize>,
    /// A hard error (a log that cannot be written, a resumed log that disagrees with the study)
    /// met during the grace calls, returned at the first call after them.
    failed: Mutex<Option<Error>>,
    /// Annealing: step in the unit cube at the initial temperature `t0`, and its random state.
    step: f64,
    t0: f64,
    rng: Mutex<Xoshiro256PlusPlus>,
}

impl<'a, 's> TuneProblem<'a, 's> {
    fn new(ev: &'a Evaluator<'s>, grace: usize, seed: u64) -> Self {
        let study = ev.study();
        TuneProblem {
            ev,
            bounds_weight: study.solver.bounds_weight.unwrap_or(1e3),
            grace: Mutex::new(grace),
            failed: Mutex::new(None),
            step: study.solver.initial_step.unwrap_or(ANNEALING_STEP),
            t0: 1.0,
            rng: Mutex::new(Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x00a2_2ea1)),
        }
    }

    fn costs(&self, points: &[&Vec<f64>]) -> Result<Vec<f64>, Error> {
        let force = {
            let mut g = self.grace.lock().unwrap();
            let f = *g > 0;
            *g = g.saturating_sub(points.len());
            f
        };
        if !force {
            if let Some(e) = self.failed.lock().unwrap().take() {
                return Err(e);
            }
        }
        let clamped: Vec<Vec<f64>> = points
            .iter()
            .map(|p| {
                p.iter()
                    .map(|x| if x.is_nan() { 0.5 } else { x.clamp(0.0, 1.0) })
                    .collect()
            })
            .collect();
        let obj = match self.ev.solver_batch(&clamped, force) {
            Ok(obj) => obj,
            // argmin's Nelder–Mead unwraps the costs of its initial simplex: an error there
            // would be a panic. It is kept, the points cost +inf, and the study ends with it
            // at the next call.
            Err(e) if force => {
                self.failed.lock().unwrap().get_or_insert(e);
                vec![f64::INFINITY; points.len()]
            }
            Err(e) => return Err(e),
        };
        Ok(points
            .iter()
            .zip(&clamped)
            .zip(obj)
            .map(|((p, c), o)| {
                let d2: f64 = p.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum();
                o + self.bounds_weight * d2
            })
            .collect())
    }
}

impl CostFunction for TuneProblem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> Result<f64, Error> {
        Ok(self.costs(&[p])?[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + SyncAlias,
        f64: argmin::core::SendAlias,
        Self: SyncAlias,
    {
        let refs: Vec<&Vec<f64>> = params.iter().map(|p| p.borrow()).collect();
        self.costs(&refs)
    }
}

impl Anneal for TuneProblem<'_, '_> {
    type Param = Vec<f64>;
    type Output = Vec<f64>;
    type Float = f64;

    /// Move every coordinate uniformly by up to `step · √(T/T0)` at temperature `T` (`extent`),
    /// staying in the unit cube: the full step at the start, shrinking as thermal fluctuations
    /// do (∝ √T) while the schedule T0/k cools.
    fn anneal(&self, p: &Vec<f64>, extent: f64) -> Result<Vec<f64>, Error> {
        let reach = self.step * (extent / self.t0).max(0.0).sqrt();
        let mut rng = self.rng.lock().unwrap();
        Ok(p.iter()
            .map(|x| (x + reach * (2.0 * rng.random::<f64>() - 1.0)).clamp(0.0, 1.0))
            .collect())
    }
}

/// Turn the executor's result into a stop reason: a budget refusal is a normal end.
fn ended<T>(ev: &Evaluator, r: Result<T, Error>) -> anyhow::Result<StopReason> {
    match r {
        Ok(_) => Ok(ev.stop_reason().unwrap_or(StopReason::Completed)),
        Err(e) => match e.downcast_ref::<Stopped>() {
            Some(Stopped(r)) => Ok(*r),
            None => Err(e),
        },
    }
}

/// Run an argmin solver study: restart `restart` ([`Restart::FIRST`] unsharded).
pub fn run(ev: &Evaluator, restart: Restart) -> anyhow::Result<StopReason> {
    let study = ev.study();
    let d = study.space.dim();
    let x0 = restart.start(study);
    let max_iters = study.solver.max_iters.map_or(u64::MAX, |m| m as u64);
    let seed = restart.seed(study.seed);
    match study.solver.name.as_str() {
        "nelder-mead" => {
            let step = study.solver.initial_step.unwrap_or(0.1);
            let mut simplex = vec![x0.clone()];
            for i in 0..d {
                let mut v = x0.clone();
                v[i] = if v[i] + step <= 1.0 {
                    v[i] + step
                } else {
                    v[i] - step
                };
                simplex.push(v);
            }
            let solver = NelderMead::new(simplex)
                .with_sd_tolerance(study.solver.sd_tolerance.unwrap_or(1e-10))?;
            let problem = TuneProblem::new(ev, d + 1, seed);
            let r = Executor::new(problem, solver)
                .configure(|s| s.max_iters(max_iters))
                .run();
            ended(ev, r)
        }
        "pso" => {
            let n = study.solver.particles.map_or(10 + 2 * d, |p| p as usize);
            let solver = ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), n)
                .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(seed));
            let problem = TuneProblem::new(ev, 0, seed);
            let r = Executor::new(problem, solver)
                .configure(|s| s.max_iters(max_iters))
                .run();
            ended(ev, r)
        }
        "annealing" => {
            let mut problem = TuneProblem::new(ev, 0, seed);
            // Default T0: the objective at the start point, so that acceptance does not depend
            // on the objective's units (argmin accepts an uphill Δ with 1/(1 + e^(Δ/T))). That
            // first evaluation is handed to argmin as the start's cost, not repeated.
            let (t0, c0) = match study.solver.temperature {
                Some(t) => (t, None),
                None => match problem.cost(&x0) {
                    Ok(c) if c.is_finite() && c != 0.0 => (c.abs(), Some(c)),
                    Ok(c) => (1.0, Some(c)),
                    Err(e) => return ended::<()>(ev, Err(e)),
                },
            };
            problem.t0 = t0;
            let solver =
                SimulatedAnnealing::new_with_rng(t0, Xoshiro256PlusPlus::seed_from_u64(seed))?;
            let r = Executor::new(problem, solver)
                .configure(|s| {
                    let s = s.param(x0).max_iters(max_iters);
                    match c0 {
                        Some(c) => s.cost(c),
                        None => s,
                    }
                })
                .run();
            ended(ev, r)
        }
        "cmaes" => {
            let base = study
                .solver
                .lambda
                .map_or_else(|| CmaEs::default_lambda(d), |l| l as usize);
            let max_evaluations = study.budget.max_evaluations.map(|m| m.max(0) as u64);
            let solver = CmaEs::new(
                x0,
                study.solver.sigma.unwrap_or(0.2),
                Some(restart.cmaes_lambda(base, max_evaluations)),
                seed,
            );
            let problem = TuneProblem::new(ev, 0, seed);
            let r = Executor::new(problem, solver)
                .configure(|s| s.max_iters(max_iters))
                .run();
            ended(ev, r)
        }
        other => anyhow::bail!("`{other}` is not an argmin solver"),
    }
}
