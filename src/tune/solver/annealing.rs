//! Simulated annealing as the project's own argmin [`Solver`]: argmin's `SimulatedAnnealing`
//! with the settings rehabtune runs it with (temperature T_k = T0/(k + 1) after k moves, no stall
//! or re-annealing limits) and the same path, draw for draw, but with the acceptance draw made
//! before the new point's cost instead of after it. The draw then fixes the acceptance threshold
//! before the point runs, so the point can be capped there and the path stays exactly as it was
//! ([`rejection_cap`]).
//!
//! argmin's rule (its `next_iter`): a new point of cost c is accepted from a current point of
//! cost c₀ at temperature T if c < c₀, or if 1/(1 + e^((c − c₀)/T)) > p for a uniform draw p in
//! [0, 1). For c ≥ c₀ the left side falls as c grows, so once c reaches the level where it is at
//! most p the point is rejected whatever its exact cost: every larger cost is rejected too.

use argmin::core::{CostFunction, Error, IterState, Problem, Solver, TerminationStatus, KV};
use argmin::solver::simulatedannealing::Anneal;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

type St = IterState<Vec<f64>, (), (), (), (), f64>;

/// A cost function whose point can be stopped once its cost is known to be at least `cap`: it
/// then returns that point's lower bound (at least `cap`) in place of its cost.
pub trait CappedCost:
    CostFunction<Param = Vec<f64>, Output = f64>
    + Anneal<Param = Vec<f64>, Output = Vec<f64>, Float = f64>
{
    /// The cost of `p`, or a lower bound of it at least `cap`.
    fn cost_capped(&self, p: &[f64], cap: Option<f64>) -> Result<f64, Error>;
}

/// argmin's acceptance rule: `new < prev`, or 1/(1 + e^((new − prev)/t)) > `p`.
pub fn accepts(new: f64, prev: f64, t: f64, p: f64) -> bool {
    new < prev || 1.0 / (1.0 + ((new - prev) / t).exp()) > p
}

/// The cap of a new point from a current point of cost `prev` at temperature `t` with the draw
/// `p`: a cost at which the point is rejected, and every larger cost with it (`None`: no such
/// finite cost, or nothing to compare with). It is the level where 1/(1 + e^((c − prev)/t))
/// falls to p·(1 − 10⁻⁹), a margin far wider than any rounding of `exp`, so that a cost at or
/// above it cannot be accepted even where `exp` is not exactly monotone; never below `prev`.
pub fn rejection_cap(prev: f64, t: f64, p: f64) -> Option<f64> {
    if !(prev.is_finite() && t > 0.0 && t.is_finite() && p > 0.0) {
        return None;
    }
    let q = p * (1.0 - 1e-9);
    let mut c = (prev + t * (1.0 / q - 1.0).ln()).max(prev);
    for _ in 0..64 {
        if !c.is_finite() {
            return None;
        }
        if 1.0 / (1.0 + ((c - prev) / t).exp()) <= q {
            return Some(c);
        }
        c = c.next_up().max(c + (c - prev).abs() * 1e-12);
    }
    None
}

/// Simulated annealing ([`CappedCost`] problems): starts at the executor's `param` (its cost
/// given, or evaluated once), moves with the problem's [`Anneal`], cools as T0/(k + 1).
#[derive(Debug, Clone)]
pub struct Annealing {
    t0: f64,
    temperature: f64,
    moves: u64,
    rng: Xoshiro256PlusPlus,
    capping: bool,
}

impl Annealing {
    /// Start at temperature `t0` (> 0) with the acceptance draws seeded by `seed` (as argmin's
    /// `SimulatedAnnealing::new_with_rng(t0, Xoshiro256PlusPlus::seed_from_u64(seed))`).
    pub fn new(t0: f64, seed: u64) -> Result<Self, Error> {
        if t0.is_nan() || t0 <= 0.0 {
            return Err(Error::msg("annealing: the initial temperature must be > 0"));
        }
        Ok(Annealing {
            t0,
            temperature: t0,
            moves: 0,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            capping: false,
        })
    }

    /// Cap each new point at its [`rejection_cap`] (the path does not depend on it).
    pub fn with_capping(mut self, capping: bool) -> Self {
        self.capping = capping;
        self
    }
}

impl<O: CappedCost> Solver<O, St> for Annealing {
    fn name(&self) -> &str {
        "Simulated Annealing"
    }

    fn init(&mut self, problem: &mut Problem<O>, mut state: St) -> Result<(St, Option<KV>), Error> {
        let param = state
            .take_param()
            .ok_or_else(|| Error::msg("annealing needs a start point"))?;
        let cost = state.get_cost();
        let cost = if cost.is_infinite() {
            problem.cost(&param)?
        } else {
            cost
        };
        Ok((state.param(param).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: St,
    ) -> Result<(St, Option<KV>), Error> {
        let prev = state
            .take_param()
            .ok_or_else(|| Error::msg("annealing: no current point"))?;
        let prev_cost = state.get_cost();
        let new = problem.anneal(&prev, self.temperature)?;
        // The draw argmin makes after the cost, made first: it fixes the threshold.
        let p: f64 = self.rng.random();
        let cap = if self.capping {
            rejection_cap(prev_cost, self.temperature, p)
        } else {
            None
        };
        let cost = problem.problem("cost_count", |o| o.cost_capped(&new, cap))?;
        let accepted = accepts(cost, prev_cost, self.temperature, p);
        self.moves += 1;
        self.temperature = self.t0 / (self.moves + 1) as f64;
        Ok((
            if accepted {
                state.param(new).cost(cost)
            } else {
                state.param(prev).cost(prev_cost)
            },
            None,
        ))
    }

    fn terminate(&mut self, _state: &St) -> TerminationStatus {
        TerminationStatus::NotTerminated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quadratic bowl whose moves are seeded, recording every point it is asked to cost.
    struct Bowl {
        seen: std::sync::Mutex<Vec<Vec<f64>>>,
        rng: std::sync::Mutex<Xoshiro256PlusPlus>,
    }

    impl CostFunction for Bowl {
        type Param = Vec<f64>;
        type Output = f64;
        fn cost(&self, p: &Vec<f64>) -> Result<f64, Error> {
            self.seen.lock().unwrap().push(p.clone());
            Ok((p[0] - 0.3).powi(2) + 2.0 * (p[1] - 0.7).powi(2) + 0.1 * (9.0 * p[0]).sin())
        }
    }

    impl Anneal for Bowl {
        type Param = Vec<f64>;
        type Output = Vec<f64>;
        type Float = f64;
        fn anneal(&self, p: &Vec<f64>, t: f64) -> Result<Vec<f64>, Error> {
            let mut r = self.rng.lock().unwrap();
            Ok(p.iter()
                .map(|x| x + 0.3 * t.sqrt() * (2.0 * r.random::<f64>() - 1.0))
                .collect())
        }
    }

    impl CappedCost for Bowl {
        fn cost_capped(&self, p: &[f64], _cap: Option<f64>) -> Result<f64, Error> {
            self.cost(&p.to_vec())
        }
    }

    fn bowl() -> Bowl {
        Bowl {
            seen: Default::default(),
            rng: std::sync::Mutex::new(Xoshiro256PlusPlus::seed_from_u64(9)),
        }
    }

    /// The solver is argmin's `SimulatedAnnealing` as rehabtune ran it (the same seed, T0/(k + 1),
    /// no stall or re-annealing): the same points asked for, one for one, and the same best.
    #[test]
    fn the_path_is_argmins_simulated_annealing() {
        use argmin::core::{Executor, State};
        use argmin::solver::simulatedannealing::SimulatedAnnealing;
        let theirs =
            SimulatedAnnealing::new_with_rng(0.5, Xoshiro256PlusPlus::seed_from_u64(4)).unwrap();
        let a = Executor::new(bowl(), theirs)
            .configure(|c| c.param(vec![0.9, 0.1]).max_iters(400))
            .run()
            .unwrap();
        let mine = Annealing::new(0.5, 4).unwrap().with_capping(true);
        let b = Executor::new(bowl(), mine)
            .configure(|c| c.param(vec![0.9, 0.1]).max_iters(400))
            .run()
            .unwrap();
        let seen = |p: &Option<Bowl>| p.as_ref().unwrap().seen.lock().unwrap().clone();
        let (sa, sb) = (seen(&a.problem.problem), seen(&b.problem.problem));
        assert_eq!(sa.len(), 401);
        assert_eq!(sa, sb);
        assert_eq!(a.state.get_best_cost(), b.state.get_best_cost());
        assert_eq!(a.state.get_best_param(), b.state.get_best_param());
    }

    /// Every cost at or above the cap is rejected, on a spread of currents, temperatures and
    /// draws; just below it some costs are still accepted where p < ½ (the cap is tight).
    #[test]
    fn costs_at_or_above_the_cap_are_rejected() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut tight = 0;
        for _ in 0..20_000 {
            let prev = 10.0 * (rng.random::<f64>() - 0.3);
            let t = 10f64.powf(4.0 * rng.random::<f64>() - 2.0);
            let p: f64 = rng.random();
            let Some(c) = rejection_cap(prev, t, p) else {
                continue;
            };
            assert!(c >= prev);
            for k in [0.0, 1e-15, 1e-9, 1e-6, 1e-3, 1.0, 1e3, 1e300] {
                let above = c + k * (1.0 + c.abs());
                assert!(
                    !accepts(above, prev, t, p),
                    "{prev} {t} {p}: {above} accepted"
                );
            }
            let below = c - 1e-6 * t;
            if p < 0.49 && accepts(below, prev, t, p) {
                tight += 1;
            }
        }
        assert!(tight > 5_000, "{tight}");
        assert_eq!(rejection_cap(f64::INFINITY, 1.0, 0.5), None);
        assert_eq!(rejection_cap(1.0, 1.0, 0.0), None);
    }
}
