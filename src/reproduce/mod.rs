//! The main job: every experiment of both papers with the defaults — \[G\] conditions 1–3
//! (conditions 2 and 3 with n_win = 2 and with the paper's 32) and \[B\] step, squat and walking
//! with and without position control — and the claims of `docs/model.md` §4 checked on them.

pub mod claims;

use rayon::prelude::*;

use crate::bws::{self, BwsConfig, BwsRun, ScenarioKind};
use crate::gait::{self, Condition, GaitConfig, GaitRun};

pub use claims::{evaluate, Claim};

/// One experiment's configuration.
#[derive(Debug, Clone)]
pub enum Setup {
    /// A gait run.
    Gait(GaitConfig),
    /// A BWS run.
    Bws(BwsConfig),
}

/// One experiment: a name (its output folder) and its configuration.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Folder name, e.g. `gait-c2-nwin32`.
    pub name: String,
    /// What to run.
    pub setup: Setup,
}

/// An experiment's result.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// Gait.
    Gait(GaitRun),
    /// BWS.
    Bws(BwsRun),
}

/// The experiments of both papers, defaults only.
pub fn experiments() -> Vec<Experiment> {
    let mut out = Vec::new();
    let gait = |name: &str, c: Condition, n_win: usize| {
        let mut cfg = c.config();
        cfg.period.n_win = n_win;
        Experiment {
            name: name.to_string(),
            setup: Setup::Gait(cfg),
        }
    };
    out.push(gait("gait-c1", Condition::One, 2));
    out.push(gait("gait-c2", Condition::Two, 2));
    out.push(gait("gait-c2-nwin32", Condition::Two, 32));
    out.push(gait("gait-c3", Condition::Three, 2));
    out.push(gait("gait-c3-nwin32", Condition::Three, 32));
    for kind in [ScenarioKind::Step, ScenarioKind::Squat, ScenarioKind::Walk] {
        for pc in [true, false] {
            let mut cfg = BwsConfig::default();
            cfg.apply_scenario(kind);
            cfg.position_control.enabled = pc;
            out.push(Experiment {
                name: format!("bws-{}{}", kind.name(), if pc { "" } else { "-nopc" }),
                setup: Setup::Bws(cfg),
            });
        }
    }
    out
}

/// Run experiments in parallel (rayon); results in the order given.
pub fn run_all(experiments: &[Experiment], record: bool) -> anyhow::Result<Vec<Outcome>> {
    Ok(run_all_timed(experiments, record)?
        .into_iter()
        .map(|(o, _)| o)
        .collect())
}

/// [`run_all`], with each experiment's wall time (s).
pub fn run_all_timed(
    experiments: &[Experiment],
    record: bool,
) -> anyhow::Result<Vec<(Outcome, f64)>> {
    experiments
        .par_iter()
        .map(|e| {
            let t0 = std::time::Instant::now();
            let o = match &e.setup {
                Setup::Gait(c) => Outcome::Gait(gait::simulate(c, record)?),
                Setup::Bws(c) => Outcome::Bws(bws::simulate(c, record)?),
            };
            Ok((o, t0.elapsed().as_secs_f64()))
        })
        .collect()
}

/// The named results, for the claims.
pub struct Results<'a> {
    experiments: &'a [Experiment],
    outcomes: &'a [Outcome],
}

impl<'a> Results<'a> {
    /// Pair experiments with their outcomes.
    pub fn new(experiments: &'a [Experiment], outcomes: &'a [Outcome]) -> Self {
        Results {
            experiments,
            outcomes,
        }
    }

    fn get(&self, name: &str) -> &'a Outcome {
        let i = self
            .experiments
            .iter()
            .position(|e| e.name == name)
            .unwrap_or_else(|| panic!("experiment {name} is part of the set"));
        &self.outcomes[i]
    }

    /// A gait result by experiment name.
    pub fn gait(&self, name: &str) -> &'a gait::GaitMetrics {
        match self.get(name) {
            Outcome::Gait(r) => &r.metrics,
            Outcome::Bws(_) => panic!("{name} is a BWS experiment"),
        }
    }

    /// A BWS result by experiment name.
    pub fn bws(&self, name: &str) -> &'a bws::BwsMetrics {
        match self.get(name) {
            Outcome::Bws(r) => &r.metrics,
            Outcome::Gait(_) => panic!("{name} is a gait experiment"),
        }
    }
}
