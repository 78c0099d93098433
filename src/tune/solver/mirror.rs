//! The caps of argmin's solvers ([`super::local`]), from a mirror of the state their next
//! decision reads. argmin keeps that state to itself, but it is a function of the costs it was
//! handed, so the problem rebuilds it from them: each cap is the value below which a point's
//! cost would change the solver's path, so a point stopped once its bound reaches the cap
//! (its bound handed to argmin in place of its cost) leaves the path exactly as it was.
//!
//! - Particle swarm (argmin's `ParticleSwarm`): the particles are sorted by their first costs
//!   once, then a particle's best moves only to a strictly lower cost (`cost < best_cost`), and
//!   the swarm's best is the best of the particles' bests: the cap of a particle's next point is
//!   its best so far.
//! - Nelder–Mead (argmin's `NelderMead`): with the simplex's costs sorted (best … second worst,
//!   worst), the reflected point's cost is read only below the worst (reflection, expansion,
//!   outside contraction; at or above it an inside contraction follows and it is dropped): cap
//!   the worst. The expanded point is kept only below the reflected point's cost: cap that.
//!   The outside contraction is kept at or below the reflected cost: cap the next float above
//!   it. The inside contraction is kept below the worst: cap the worst. The initial simplex and
//!   a shrink enter the simplex: not capped.

/// What a solver's next decision reads.
#[derive(Debug, Clone, PartialEq)]
pub enum Mirror {
    /// Each particle's best cost (empty before the swarm's first generation).
    Swarm(Vec<f64>),
    /// The simplex's costs, sorted as argmin sorts them, and the step the next cost is for.
    Simplex {
        /// Vertices (d + 1).
        n: usize,
        /// Costs, best first (as argmin's stable sort leaves them).
        costs: Vec<f64>,
        /// The point the next cost call evaluates.
        step: Step,
    },
}

/// The Nelder–Mead point the next cost call evaluates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// The initial simplex (costs so far are in `costs`).
    Init,
    /// The reflected point.
    Reflect,
    /// The expanded point, after a reflected point of this cost.
    Expand(f64),
    /// The outside contraction, after a reflected point of this cost.
    Outside(f64),
    /// The inside contraction.
    Inside,
    /// The shrink's k-th vertex (1-based in the sorted simplex).
    Shrink(usize),
}

/// argmin's sort of the simplex: by cost, stable, incomparable as equal.
fn sort(costs: &mut [f64]) {
    costs.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
}

impl Mirror {
    /// The mirror of a particle swarm.
    pub fn swarm() -> Self {
        Mirror::Swarm(Vec::new())
    }

    /// The mirror of a Nelder–Mead simplex of `n` vertices.
    pub fn simplex(n: usize) -> Self {
        Mirror::Simplex {
            n,
            costs: Vec::with_capacity(n),
            step: Step::Init,
        }
    }

    /// The caps of the next call's `m` points (empty: none).
    pub fn caps(&self, m: usize) -> Vec<Option<f64>> {
        match self {
            Mirror::Swarm(best) if best.len() == m => best.iter().map(|&b| Some(b)).collect(),
            Mirror::Swarm(_) => Vec::new(),
            Mirror::Simplex { n, costs, step } => {
                let worst = costs.get(n - 1).copied();
                let cap = match *step {
                    Step::Reflect | Step::Inside => worst,
                    Step::Expand(xr) => Some(xr),
                    Step::Outside(xr) => Some(xr.next_up()),
                    Step::Init | Step::Shrink(_) => None,
                };
                if m == 1 {
                    vec![cap]
                } else {
                    Vec::new()
                }
            }
        }
    }

    /// Note the costs handed to argmin for the call's points.
    pub fn note(&mut self, got: &[f64]) {
        match self {
            Mirror::Swarm(best) => {
                if best.len() != got.len() {
                    // The first generation: argmin sorts the particles by cost (stably) once.
                    *best = got.to_vec();
                    sort(best);
                } else {
                    for (b, &c) in best.iter_mut().zip(got) {
                        if c < *b {
                            *b = c;
                        }
                    }
                }
            }
            Mirror::Simplex { n, costs, step } => {
                for &c in got {
                    *step = simplex_step(*n, costs, *step, c);
                }
            }
        }
    }
}

/// argmin's Nelder–Mead iteration on the costs: the simplex after cost `c` of the point of
/// `step`, and the next step.
fn simplex_step(n: usize, costs: &mut Vec<f64>, step: Step, c: f64) -> Step {
    let replace_worst = |costs: &mut Vec<f64>, c: f64| {
        costs[n - 1] = c;
        sort(costs);
        Step::Reflect
    };
    match step {
        Step::Init => {
            costs.push(c);
            if costs.len() == n {
                sort(costs);
                Step::Reflect
            } else {
                Step::Init
            }
        }
        Step::Reflect => {
            let (best, second, worst) = (costs[0], costs[n - 2], costs[n - 1]);
            if c < second && c >= best {
                replace_worst(costs, c)
            } else if c < best {
                Step::Expand(c)
            } else if c >= second {
                if c < worst {
                    Step::Outside(c)
                } else {
                    Step::Inside
                }
            } else {
                // argmin stops here (a NaN cost): nothing more is capped.
                Step::Shrink(usize::MAX)
            }
        }
        Step::Expand(xr) => replace_worst(costs, if c < xr { c } else { xr }),
        Step::Outside(xr) if c <= xr => replace_worst(costs, c),
        Step::Inside if c < costs[n - 1] => replace_worst(costs, c),
        // Rejected: the shrink's n − 1 vertices follow.
        Step::Outside(_) | Step::Inside => Step::Shrink(1),
        Step::Shrink(usize::MAX) => step,
        Step::Shrink(k) => shrunk(n, costs, k, c),
    }
}

/// The shrink: vertex `k` (1-based, the best stays) gets cost `c`; after the last, the simplex
/// is sorted.
fn shrunk(n: usize, costs: &mut [f64], k: usize, c: f64) -> Step {
    costs[k] = c;
    if k + 1 == n {
        sort(costs);
        Step::Reflect
    } else {
        Step::Shrink(k + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mirror follows argmin's Nelder–Mead on a quadratic: the simplex argmin reports after
    /// a run is the mirror's, cost for cost.
    #[test]
    fn the_simplex_mirror_follows_argmin() {
        use argmin::core::{CostFunction, Error, Executor};
        use argmin::solver::neldermead::NelderMead;
        use std::sync::Mutex;
        struct Q(Mutex<Vec<f64>>);
        impl CostFunction for Q {
            type Param = Vec<f64>;
            type Output = f64;
            fn cost(&self, p: &Vec<f64>) -> Result<f64, Error> {
                let c = (p[0] - 0.3).powi(2) + 3.0 * (p[1] + 0.2).powi(2) + p[0] * p[1];
                self.0.lock().unwrap().push(c);
                Ok(c)
            }
        }
        let simplex = vec![vec![1.0, 1.0], vec![1.2, 1.0], vec![1.0, 0.7]];
        let q = Q(Mutex::new(Vec::new()));
        let r = Executor::new(
            q,
            NelderMead::new(simplex).with_sd_tolerance(1e-12).unwrap(),
        )
        .configure(|c| c.max_iters(60))
        .run()
        .unwrap();
        let seen = r.problem.problem.unwrap().0.into_inner().unwrap();
        let mut m = Mirror::simplex(3);
        m.note(&seen);
        let Mirror::Simplex { costs, .. } = &m else {
            panic!()
        };
        assert_eq!(costs[0], r.state.best_cost, "{costs:?}");
        assert!(seen.len() > 60);
    }
}
