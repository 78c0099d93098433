//! The solver part of a study file: one `[solver]` table, or a chain of `[[phase]]` tables —
//! never both. Each `[[phase]]` is a `[solver]` table (the same `name` and settings,
//! [`SolverSpec`]) with two keys of its own:
//!
//! - `max_evaluations`: the phase's own budget, an integer in [1, 1 000 000]; needed by
//!   nelder-mead, pso, annealing and cmaes (at least one simplex: parameters + 1); a random or
//!   lhs phase may give `samples` instead, a grid phase defaults to its plan;
//! - `best`: how many of the best points of the earlier phases a later local phase starts from
//!   (default 1; not for the first phase, nor for sampling phases, which plan their points):
//!   nelder-mead — that many vertices of its simplex (at most parameters + 1; the others are
//!   the usual axis steps from the best); pso — that many particles (at most its particles; the
//!   others start at seeded uniform points); cmaes (mean at the best) and annealing (start at the
//!   best) use one point, so `best` must be 1.
//!
//! - `wall_clock`: the phase's own wall-clock limit, s (in (0, 1e9]): it stops starting new
//!   batches after this long and the next phase begins (by nature not reproducible; `rehabtune
//!   race --wall-clock` gives each phase of a chain a share of the run's time). On `--resume`
//!   a phase whose successor is in the log is held to its logged evaluations, so a resumed
//!   chain is the chain that ran.
//!
//! A chain has at most [`MAX_PHASES`] phases.
//!
//! `[budget] max_evaluations` is refused beside phases (each phase has its own; the study's is
//! their sum); `[budget] target` and `wall_clock` apply to the whole chain.

use super::file::StudyFile;
use crate::tune::budget::{MAX_EVALUATIONS, MAX_WALL_CLOCK};
use crate::tune::spec::{PhaseSpec, SolverSpec};

/// The most `[[phase]]` tables a chain may have (a chain is a few global and local phases;
/// a longer one is refused before any is read).
pub const MAX_PHASES: usize = 100;

/// A refused solver or phase table: its table and occurrence (for the line), the key inside it,
/// the full key and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PhaseError {
    /// `solver`, `phase` or empty (top level).
    pub table: &'static str,
    /// Occurrence of the table.
    pub n: usize,
    /// The key inside the table (for its line).
    pub field: String,
    /// The full key, e.g. `phase[1].max_evaluations`.
    pub key: String,
    /// What is wrong, with what is allowed.
    pub message: String,
}

/// Read an integer key of a phase table in [lo, hi].
fn integer(
    table: &toml::Table,
    i: usize,
    key: &str,
    lo: i64,
    hi: i64,
) -> Result<Option<u64>, PhaseError> {
    let refuse = |message: String| PhaseError {
        table: "phase",
        n: i,
        field: key.into(),
        key: format!("phase[{i}].{key}"),
        message,
    };
    match table.get(key) {
        None => Ok(None),
        Some(toml::Value::Integer(v)) if (lo..=hi).contains(v) => Ok(Some(*v as u64)),
        Some(v) => Err(refuse(format!(
            "{key} = {v}; allowed: an integer in [{lo}, {hi}]"
        ))),
    }
}

/// The solver of the study (a chain's first phase's) and its chain (empty for `[solver]`), for
/// a study of `dim` parameters.
pub(super) fn read(
    file: &StudyFile,
    dim: usize,
) -> Result<(SolverSpec, Vec<PhaseSpec>), PhaseError> {
    match (&file.solver, file.phase.is_empty()) {
        (Some(_), false) => Err(PhaseError {
            table: "solver",
            n: 0,
            field: "name".into(),
            key: "solver".into(),
            message: "give either one [solver] or one or more [[phase]] tables, not both".into(),
        }),
        (None, true) => Err(PhaseError {
            table: "",
            n: 0,
            field: String::new(),
            key: "solver".into(),
            message: "no [solver] or [[phase]] given".into(),
        }),
        (Some(t), true) => {
            let spec = SolverSpec::from_table(t).map_err(|e| PhaseError {
                table: "solver",
                n: 0,
                key: format!("solver.{}", e.key),
                field: e.key,
                message: e.message,
            })?;
            Ok((spec, Vec::new()))
        }
        (None, false) if file.phase.len() > MAX_PHASES => Err(PhaseError {
            table: "phase",
            n: MAX_PHASES,
            field: "name".into(),
            key: format!("phase[{MAX_PHASES}]"),
            message: format!(
                "{} [[phase]] tables; allowed: at most {MAX_PHASES} phases in a chain",
                file.phase.len()
            ),
        }),
        (None, false) => {
            let mut chain = Vec::with_capacity(file.phase.len());
            for (i, t) in file.phase.iter().enumerate() {
                chain.push(read_phase(t, i, dim)?);
            }
            Ok((chain[0].solver.clone(), chain))
        }
    }
}

/// One `[[phase]]` table, the `i`-th.
fn read_phase(t: &toml::Table, i: usize, dim: usize) -> Result<PhaseSpec, PhaseError> {
    let refuse = |field: &str, message: String| PhaseError {
        table: "phase",
        n: i,
        field: field.into(),
        key: format!("phase[{i}].{field}"),
        message,
    };
    let max = integer(t, i, "max_evaluations", 1, MAX_EVALUATIONS as i64)?;
    let best = integer(t, i, "best", 0, MAX_EVALUATIONS as i64)?;
    let wall_clock = match t.get("wall_clock") {
        None => None,
        Some(v) => match v.as_float().or(v.as_integer().map(|k| k as f64)) {
            Some(w) if w > 0.0 && w <= MAX_WALL_CLOCK => Some(w),
            _ => {
                return Err(refuse(
                    "wall_clock",
                    format!(
                        "wall_clock = {v}; allowed: a number of seconds in (0, {MAX_WALL_CLOCK:e}]"
                    ),
                ))
            }
        },
    };
    let mut settings = t.clone();
    settings.remove("max_evaluations");
    settings.remove("best");
    settings.remove("wall_clock");
    let solver = SolverSpec::from_table(&settings).map_err(|e| PhaseError {
        table: "phase",
        n: i,
        key: format!("phase[{i}].{}", e.key),
        field: e.key,
        message: format!(
            "{} (or `max_evaluations`, `best`, `wall_clock` of the phase)",
            e.message
        ),
    })?;
    let name = solver.name();
    if !solver.is_sampling() {
        let need = dim as u64 + 1;
        match max {
            None => {
                return Err(refuse(
                    "name",
                    format!(
                        "a `{name}` phase needs its own max_evaluations (an integer in \
                         [{need}, {MAX_EVALUATIONS}])"
                    ),
                ))
            }
            Some(m) if m < need => {
                return Err(refuse(
                    "max_evaluations",
                    format!(
                        "max_evaluations = {m}; `{name}` needs at least {need} (one simplex or \
                         generation)"
                    ),
                ))
            }
            _ => {}
        }
    }
    if let SolverSpec::Random(s) | SolverSpec::Lhs(s) = &solver {
        if s.samples.is_none() && max.is_none() {
            return Err(refuse(
                "name",
                format!("a `{name}` phase needs `samples` or max_evaluations"),
            ));
        }
    }
    if let Some(k) = best {
        let limit = match &solver {
            _ if i == 0 => Err(
                "the first phase starts from the study's start point; `best` \
                                applies to later phases"
                    .to_string(),
            ),
            s if s.is_sampling() => Err(format!(
                "a `{name}` phase plans its own points; `best` applies to local phases"
            )),
            SolverSpec::NelderMead(_) => Ok(dim as u64 + 1),
            SolverSpec::Pso(p) => Ok(p.particles.unwrap_or(10 + 2 * dim as u64)),
            _ => Ok(1),
        };
        match limit {
            Err(m) => return Err(refuse("best", m)),
            Ok(l) if k > l => {
                return Err(refuse(
                    "best",
                    format!(
                        "best = {k}; allowed for `{name}`: an integer in [0, {l}] (the points \
                         it can start from; 0: a fresh start, as a first phase)"
                    ),
                ))
            }
            _ => {}
        }
    }
    Ok(PhaseSpec {
        solver,
        max_evaluations: max,
        best: best.unwrap_or(1) as usize,
        wall_clock,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(text: &str) -> Result<(SolverSpec, Vec<PhaseSpec>), PhaseError> {
        let file: StudyFile = toml::from_str(&format!("system = \"synthetic\"\n{text}")).unwrap();
        read(&file, 2)
    }

    #[test]
    fn a_chain_reads_each_phase_with_its_budget_and_best() {
        let (first, c) = chain(
            "[[phase]]\nname = \"lhs\"\nsamples = 8\n[[phase]]\nname = \"nelder-mead\"\n\
             initial_step = 0.05\nmax_evaluations = 30\nbest = 3\n[[phase]]\nname = \"cmaes\"\n\
             max_evaluations = 40\n",
        )
        .unwrap();
        assert_eq!(first.name(), "lhs");
        let names: Vec<&str> = c.iter().map(|p| p.solver.name()).collect();
        assert_eq!(names, ["lhs", "nelder-mead", "cmaes"]);
        assert_eq!(
            c.iter()
                .map(|p| (p.max_evaluations, p.best))
                .collect::<Vec<_>>(),
            [(None, 1), (Some(30), 3), (Some(40), 1)]
        );
        let SolverSpec::NelderMead(nm) = &c[1].solver else {
            panic!("not nelder-mead");
        };
        assert_eq!(nm.initial_step, 0.05);
        // A single [solver] has no chain.
        let (s, c) = chain("[solver]\nname = \"pso\"\n").unwrap();
        assert_eq!((s.name(), c.len()), ("pso", 0));
    }

    #[test]
    fn refused_phases_name_their_key() {
        let e = chain("[[phase]]\nname = \"lhs\"\nsamples = 8\n[[phase]]\nname = \"pso\"\nmax_evaluations = 20\nbest = 15\n")
            .unwrap_err();
        assert_eq!((e.key.as_str(), e.n), ("phase[1].best", 1));
        assert!(e.message.contains("[0, 14]"), "{}", e.message);
        let e = chain("[[phase]]\nname = \"random\"\n").unwrap_err();
        assert_eq!(e.key, "phase[0].name");
        assert!(e.message.contains("`samples` or max_evaluations"));
        let e = chain("[[phase]]\nname = \"grid\"\nbest = 2\n").unwrap_err();
        assert_eq!(e.key, "phase[0].best");
        // `best = 0` (a fresh start) is a later local phase's; below 0 is refused.
        let two_swarms = "[[phase]]\nname = \"pso\"\nmax_evaluations = 20\n[[phase]]\nname = \
                          \"pso\"\nmax_evaluations = 20\nbest = ";
        let (_, c) = chain(&format!("{two_swarms}0\n")).unwrap();
        assert_eq!(c[1].best, 0);
        let e = chain(&format!("{two_swarms}-1\n")).unwrap_err();
        assert_eq!(e.key, "phase[1].best");
        assert!(e.message.contains("[0, 1000000]"), "{}", e.message);
        let e = chain("[[phase]]\nname = \"lhs\"\nsamples = 8\nmax_evaluations = \"many\"\n")
            .unwrap_err();
        assert!(e.message.contains("allowed: an integer in [1, 1000000]"));
        for bad in ["0", "-1.5", "\"long\"", "2e9"] {
            let e = chain(&format!(
                "[[phase]]\nname = \"lhs\"\nsamples = 8\nwall_clock = {bad}\n"
            ))
            .unwrap_err();
            assert_eq!(e.key, "phase[0].wall_clock", "{bad}");
            assert!(e.message.contains("(0, 1e9]"), "{}", e.message);
        }
        let (_, c) = chain("[[phase]]\nname = \"lhs\"\nsamples = 8\nwall_clock = 3\n").unwrap();
        assert_eq!(c[0].wall_clock, Some(3.0));
    }
}
