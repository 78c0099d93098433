//! argmin's solvers over the evaluator: Nelder–Mead, particle swarm, the simulated annealing of
//! [`super::annealing`] and the CMA-ES of [`super::cmaes`], each run by argmin's own
//! [`Executor`].
//!
//! [`TuneProblem`] is the argmin problem: its cost is the study's first objective at the point
//! clamped into the unit cube (so no evaluation leaves the bounds) plus `bounds_weight` times the
//! squared distance the solver stepped outside (so solvers are pushed back in). Its
//! `bulk_cost` hands a whole swarm generation to the evaluator, which runs it in parallel with
//! ids in particle order. All random state is seeded from the study's seed (a restart's own
//! seed, [`super::Restart::seed`], and a later phase's own, [`PhaseRun::seed`]), so a resumed study replays its solver exactly, reading finished
//! evaluations from the log.

use std::sync::Mutex;

use argmin::core::{CostFunction, Error, Executor, SyncAlias};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use argmin::solver::simulatedannealing::Anneal;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::annealing::{Annealing, CappedCost};
use super::cmaes::CmaEs;
use super::mirror::Mirror;
use super::restart::PhaseRun;
use crate::tune::budget::{StopReason, Stopped};
use crate::tune::eval::Evaluator;
use crate::tune::spec::{
    AnnealingSettings, CmaesSettings, NelderMeadSettings, PsoSettings, SolverSpec,
};

/// Annealing's moves: the largest step per coordinate at the initial temperature `t0`, and the
/// moves' own random state.
struct Moves {
    step: f64,
    t0: f64,
    rng: Mutex<Xoshiro256PlusPlus>,
}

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
    /// Annealing only: how it moves.
    moves: Option<Moves>,
    /// Particle swarm and Nelder–Mead, when capping: the mirror of what the solver's next
    /// decision reads, which gives each point's cap ([`Mirror`]).
    mirror: Option<Mutex<Mirror>>,
}

impl<'a, 's> TuneProblem<'a, 's> {
    fn new(ev: &'a Evaluator<'s>, grace: usize, bounds_weight: f64) -> Self {
        TuneProblem {
            ev,
            bounds_weight,
            grace: Mutex::new(grace),
            failed: Mutex::new(None),
            moves: None,
            mirror: None,
        }
    }

    /// Cap the solver's points by `mirror` when the evaluator caps and no later phase starts
    /// from more than the best point (a capped point may rank anywhere after the cap).
    fn with_mirror(mut self, mirror: Mirror) -> Self {
        if self.caps_points() {
            self.mirror = Some(Mutex::new(mirror));
        }
        self
    }

    /// Does capping apply to this phase's points: the evaluator caps and no later phase starts
    /// from more than the best point (a capped point may rank anywhere after its cap)?
    fn caps_points(&self) -> bool {
        self.ev.capping() && self.ev.keep() <= 1
    }

    /// The caps of `points` (clamped into the unit cube as `clamped`): `given`, else the
    /// mirror's, where the point is inside the cube (its cost is then its objective, with no
    /// bounds term).
    fn caps(
        &self,
        points: &[&Vec<f64>],
        clamped: &[Vec<f64>],
        given: Option<&[Option<f64>]>,
    ) -> Vec<Option<f64>> {
        let caps = match (given, &self.mirror) {
            (Some(g), _) if self.caps_points() => g.to_vec(),
            (None, Some(m)) => m.lock().unwrap().caps(points.len()),
            _ => return Vec::new(),
        };
        caps.into_iter()
            .zip(points.iter().zip(clamped))
            .map(|(cap, (p, c))| cap.filter(|_| **p == *c))
            .collect()
    }

    /// Note the costs handed to the solver.
    fn note_costs(&self, costs: &[f64]) {
        if let Some(m) = &self.mirror {
            m.lock().unwrap().note(costs);
        }
    }

    fn costs(
        &self,
        points: &[&Vec<f64>],
        given: Option<&[Option<f64>]>,
    ) -> Result<Vec<f64>, Error> {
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
        let caps = self.caps(points, &clamped, given);
        let obj = match self.ev.solver_batch_capped(&clamped, &caps, force) {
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
        let costs: Vec<f64> = points
            .iter()
            .zip(&clamped)
            .zip(obj)
            .map(|((p, c), o)| {
                let d2: f64 = p.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum();
                o + self.bounds_weight * d2
            })
            .collect();
        self.note_costs(&costs);
        Ok(costs)
    }
}

impl CostFunction for TuneProblem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> Result<f64, Error> {
        Ok(self.costs(&[p], None)?[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + SyncAlias,
        f64: argmin::core::SendAlias,
        Self: SyncAlias,
    {
        let refs: Vec<&Vec<f64>> = params.iter().map(|p| p.borrow()).collect();
        self.costs(&refs, None)
    }
}

impl CappedCost for TuneProblem<'_, '_> {
    fn cost_capped(&self, p: &[f64], cap: Option<f64>) -> Result<f64, Error> {
        Ok(self.costs(&[&p.to_vec()], Some(&[cap]))?[0])
    }
}

impl Anneal for TuneProblem<'_, '_> {
    type Param = Vec<f64>;
    type Output = Vec<f64>;
    type Float = f64;

    /// Move every coordinate uniformly by up to `step · √(T/T0)` at temperature `T` (`extent`),
    /// staying in the unit cube: the full step at the start, shrinking as thermal fluctuations
    /// do (∝ √T) while the schedule T0/(k + 1) cools.
    fn anneal(&self, p: &Vec<f64>, extent: f64) -> Result<Vec<f64>, Error> {
        let m = self
            .moves
            .as_ref()
            .ok_or_else(|| Error::msg("not an annealing problem"))?;
        let reach = m.step * (extent / m.t0).max(0.0).sqrt();
        let mut rng = m.rng.lock().unwrap();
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

/// Run an argmin solver phase: its solver from the phase's start points with its seed.
pub fn run(ev: &Evaluator, solver: &SolverSpec, phase: &PhaseRun) -> anyhow::Result<StopReason> {
    match solver {
        SolverSpec::NelderMead(s) => nelder_mead(ev, s, phase),
        SolverSpec::Pso(s) => pso(ev, s, phase),
        SolverSpec::Annealing(s) => annealing(ev, s, phase),
        SolverSpec::Cmaes(s) => cmaes(ev, s, phase),
        other => anyhow::bail!("`{}` is not an argmin solver", other.name()),
    }
}

fn iterations(max_iters: Option<u64>) -> u64 {
    max_iters.unwrap_or(u64::MAX)
}

/// The initial simplex: the phase's start points (the best first), then axis steps of
/// `initial_step` from the best along the first axes until there are d + 1 vertices.
fn nelder_mead(
    ev: &Evaluator,
    s: &NelderMeadSettings,
    phase: &PhaseRun,
) -> anyhow::Result<StopReason> {
    let d = ev.study().space.dim();
    let x0 = phase.starts[0].clone();
    let step = s.initial_step;
    let mut simplex: Vec<Vec<f64>> = phase.starts.iter().take(d + 1).cloned().collect();
    for i in 0..(d + 1 - simplex.len()) {
        let mut v = x0.clone();
        v[i] = if v[i] + step <= 1.0 {
            v[i] + step
        } else {
            v[i] - step
        };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(s.sd_tolerance)?;
    let problem = TuneProblem::new(ev, d + 1, s.bounds_weight).with_mirror(Mirror::simplex(d + 1));
    let r = Executor::new(problem, solver)
        .configure(|c| c.max_iters(iterations(s.max_iters)))
        .run();
    ended(ev, r)
}

/// The swarm: argmin's seeded uniform particles in the first phase; in a later one, the
/// phase's start points as the first particles and seeded uniform points (and velocities in
/// [−1, 1] per coordinate, as argmin draws them) for the others.
fn pso(ev: &Evaluator, s: &PsoSettings, phase: &PhaseRun) -> anyhow::Result<StopReason> {
    let d = ev.study().space.dim();
    let n = s.particles.map_or(10 + 2 * d, |p| p as usize);
    let solver = ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), n)
        .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(phase.seed));
    let problem = TuneProblem::new(ev, 0, s.bounds_weight).with_mirror(Mirror::swarm());
    let population = if phase.index == 0 {
        None
    } else {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(phase.seed ^ 0x0009_5a27);
        let mut positions: Vec<Vec<f64>> = phase.starts.iter().take(n).cloned().collect();
        while positions.len() < n {
            positions.push((0..d).map(|_| rng.random::<f64>()).collect());
        }
        let velocities: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..d).map(|_| 2.0 * rng.random::<f64>() - 1.0).collect())
            .collect();
        let costs = match problem.bulk_cost(&positions) {
            Ok(c) => c,
            Err(e) => return ended::<()>(ev, Err(e)),
        };
        Some(
            positions
                .into_iter()
                .zip(velocities)
                .zip(costs)
                .map(|((p, v), c)| Particle::new(p, c, v))
                .collect::<Vec<_>>(),
        )
    };
    let r = Executor::new(problem, solver)
        .configure(|c| {
            let c = c.max_iters(iterations(s.max_iters));
            match population {
                Some(p) => c.population(p),
                None => c,
            }
        })
        .run();
    ended(ev, r)
}

fn annealing(
    ev: &Evaluator,
    s: &AnnealingSettings,
    phase: &PhaseRun,
) -> anyhow::Result<StopReason> {
    let x0 = phase.starts[0].clone();
    let seed = phase.seed;
    let mut problem = TuneProblem::new(ev, 0, s.bounds_weight);
    // Default T0: the objective at the start point, so that acceptance does not depend on the
    // objective's units (argmin accepts an uphill Δ with 1/(1 + e^(Δ/T))). That first
    // evaluation is handed to argmin as the start's cost, not repeated.
    let (t0, c0) = match s.temperature {
        Some(t) => (t, None),
        None => match problem.cost(&x0) {
            Ok(c) if c.is_finite() && c != 0.0 => (c.abs(), Some(c)),
            Ok(c) => (1.0, Some(c)),
            Err(e) => return ended::<()>(ev, Err(e)),
        },
    };
    problem.moves = Some(Moves {
        step: s.initial_step,
        t0,
        rng: Mutex::new(Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x00a2_2ea1)),
    });
    let solver = Annealing::new(t0, seed)?.with_capping(problem.caps_points());
    let r = Executor::new(problem, solver)
        .configure(|c| {
            let c = c.param(x0).max_iters(iterations(s.max_iters));
            match c0 {
                Some(cost) => c.cost(cost),
                None => c,
            }
        })
        .run();
    ended(ev, r)
}

/// CMA-ES from the phase's best start; with `ipop`, a converged run starts again from a
/// seeded uniform point with twice the offspring ([`super::cmaes::ipop_lambda`]) until the
/// budget or the clock ends the phase. Restart `r`'s seed mixes the phase's seed and `r`, so
/// the runs depend on the seed only.
fn cmaes(ev: &Evaluator, s: &CmaesSettings, phase: &PhaseRun) -> anyhow::Result<StopReason> {
    let study = ev.study();
    let base = s
        .lambda
        .map_or_else(|| CmaEs::default_lambda(study.space.dim()), |l| l as usize);
    let first = phase.restart.cmaes_lambda(base, phase.max_evaluations);
    let mut start = phase.starts[0].clone();
    for r in 0u32.. {
        let seed = if r == 0 {
            phase.seed
        } else {
            super::restart::splitmix64(
                phase.seed ^ super::restart::splitmix64(0x1909_0000 | u64::from(r)),
            )
        };
        let lambda = super::cmaes::ipop_lambda(first, r, phase.max_evaluations);
        let solver = CmaEs::new(start.clone(), s.sigma, Some(lambda), seed)
            .with_tolerances(s.tol_x(), s.tol_fun());
        let problem = TuneProblem::new(ev, 0, s.bounds_weight);
        let result = Executor::new(problem, solver)
            .configure(|c| c.max_iters(iterations(s.max_iters)))
            .run();
        let stop = ended(ev, result)?;
        if !s.ipop || stop != StopReason::Completed {
            return Ok(stop);
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x0019_0905);
        start = (0..study.space.dim())
            .map(|_| rng.random::<f64>())
            .collect();
    }
    unreachable!("the restarts end when the budget does")
}
