//! Exact capping: every solver's study gives the same points in the same order, the same best
//! and a byte-identical `best.toml` with capping (the default) and with `--no-cap`; every
//! evaluation that was not capped is identical, and every capped one's bound is at most its
//! `--no-cap` objective. On the synthetic system (which reveals its `err` cycle by cycle), on a
//! robust population of it, and on short runs of the shipped BWS rope-force study.

use crate::tune_common;

use std::path::Path;

use serde_json::Value;
use tune_common::*;

/// The synthetic objective capping can bound: the mean of `err` over its five cycles.
const ERR: &str = r#"
[[objective]]
name = "err"
[[objective.term]]
metric = "err"
reduce = "mean"
from = 1
to = 5
"#;

/// The evaluation records of a study folder's log, by (phase, id).
fn records(dir: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(dir.join("evaluations.jsonl")).unwrap();
    let mut v: Vec<Value> = text
        .lines()
        .skip(1)
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    v.sort_by_key(|r| (r["phase"].as_u64().unwrap_or(0), r["id"].as_u64().unwrap()));
    v
}

/// Run `text` with and without `--no-cap`; compare; return (capped count, evaluations).
fn same_with_and_without_capping(dir: &Path, name: &str, text: &str) -> (usize, usize) {
    let file = write(dir, &format!("{name}.toml"), text);
    let f = file.to_str().unwrap();
    let capped = dir.join(format!("{name}-cap"));
    let full = dir.join(format!("{name}-nocap"));
    let common = ["--quiet", "--no-plots", "--no-sensitivity"];
    let mut a = vec!["study", f, "--out", capped.to_str().unwrap()];
    a.extend(common);
    run_expect(&a, 0);
    let mut b = vec!["study", f, "--out", full.to_str().unwrap(), "--no-cap"];
    b.extend(common);
    run_expect(&b, 0);
    let (rc, rf) = (records(&capped), records(&full));
    assert_eq!(rc.len(), rf.len(), "{name}: evaluations");
    let mut n = 0;
    for (c, u) in rc.iter().zip(&rf) {
        assert_eq!(c["id"], u["id"], "{name}");
        assert_eq!(c["phase"], u["phase"], "{name}");
        assert_eq!(
            c["params"], u["params"],
            "{name}: points differ at id {}",
            c["id"]
        );
        assert!(
            u.get("cap").is_none(),
            "{name}: --no-cap capped id {}",
            u["id"]
        );
        if c["status"] == "capped" {
            n += 1;
            let bound = c["cap"]["bound"].as_f64().unwrap();
            let value = u["objectives"][0].as_f64().unwrap();
            assert!(
                bound <= value,
                "{name}: id {}: bound {bound} > {value}",
                c["id"]
            );
            assert_eq!(c["objectives"][0].as_f64().unwrap(), bound, "{name}");
            let (at, of) = (
                c["cap"]["at"].as_f64().unwrap(),
                c["cap"]["of"].as_f64().unwrap(),
            );
            assert!(at <= of && of > 0.0, "{name}: {at} of {of}");
        } else {
            let mut c = c.clone();
            let mut u = u.clone();
            c.as_object_mut().unwrap().remove("wall_time");
            u.as_object_mut().unwrap().remove("wall_time");
            assert_eq!(c, u, "{name}: an uncapped evaluation differs");
        }
    }
    let best = |d: &Path| std::fs::read(d.join("best.toml")).ok();
    assert_eq!(best(&capped), best(&full), "{name}: best.toml differs");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(capped.join("summary.json")).unwrap())
            .unwrap();
    if n > 0 {
        let saved = summary["capping"]["simulated_s_saved"].as_f64().unwrap();
        assert!(saved > 0.0, "{name}: {}", summary["capping"]);
        assert_eq!(summary["status_counts"]["capped"].as_u64(), Some(n as u64));
    }
    (n, rc.len())
}

#[test]
fn every_solver_takes_the_same_path_with_and_without_capping() {
    let dir = tmp("capping-solvers");
    let study = |tail: &str, extra: &str| {
        format!("system = \"synthetic\"\nseed = 11\n{XY}{N}{ERR}{extra}{tail}")
    };
    // err's largest value (its first cycle, 2f) above 0.6 is infeasible from the first cycle.
    let constraint = "[[constraint]]\nmetric = \"err\"\nreduce = \"max\"\nmax = 0.6\n";
    for (name, tail, by_value) in [
        ("grid", "[solver]\nname = \"grid\"\nbatch = 16\n", true),
        (
            "random",
            "[solver]\nname = \"random\"\nsamples = 200\nbatch = 16\n",
            true,
        ),
        (
            "lhs",
            "[solver]\nname = \"lhs\"\nsamples = 200\nbatch = 16\n",
            true,
        ),
        (
            "pso",
            "[solver]\nname = \"pso\"\nparticles = 12\n[budget]\nmax_evaluations = 240\n",
            true,
        ),
        (
            "nm",
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 150\n",
            true,
        ),
        (
            "annealing",
            "[solver]\nname = \"annealing\"\n[budget]\nmax_evaluations = 150\n",
            true,
        ),
        (
            "cmaes",
            "[solver]\nname = \"cmaes\"\n[budget]\nmax_evaluations = 200\n",
            false,
        ),
        (
            "chain",
            "[[phase]]\nname = \"lhs\"\nsamples = 64\nbatch = 16\n[[phase]]\nname = \"pso\"\n\
             particles = 8\nmax_evaluations = 80\n[[phase]]\nname = \"nelder-mead\"\n\
             max_evaluations = 40\n",
            true,
        ),
    ] {
        let (n, total) = same_with_and_without_capping(&dir, name, &study(tail, ""));
        if by_value {
            assert!(n > 0, "{name}: nothing capped of {total}");
        } else {
            assert_eq!(n, 0, "{name}: capped by value");
        }
        // With the constraint, every solver stops the runs infeasible for sure.
        let (n, total) =
            same_with_and_without_capping(&dir, &format!("{name}-c"), &study(tail, constraint));
        assert!(n > 0, "{name} with a constraint: nothing capped of {total}");
    }
}

#[test]
fn a_robust_population_study_takes_the_same_path_with_and_without_capping() {
    let dir = tmp("capping-population");
    for (i, (aggregate, solver)) in [
        (
            "worst",
            "[solver]\nname = \"pso\"\nparticles = 10\n[budget]\nmax_evaluations = 120\n",
        ),
        (
            "worst",
            "[solver]\nname = \"lhs\"\nsamples = 96\nbatch = 16\n",
        ),
        (
            "cvar",
            "[solver]\nname = \"lhs\"\nsamples = 96\nbatch = 16\n",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let text = format!(
            "system = \"synthetic\"\nseed = 5\n{XY}{ERR}[population]\naggregate = \"{aggregate}\"\n\
             [[population.case]]\ngait.period.n_win = 2\n[[population.case]]\n\
             gait.period.n_win = 7\n[[population.case]]\ngait.period.n_win = 4\n{solver}"
        );
        let (n, total) =
            same_with_and_without_capping(&dir, &format!("pop-{i}-{aggregate}"), &text);
        if aggregate == "worst" {
            assert!(n > 0, "{aggregate}: nothing capped of {total}");
        }
        // A `worst` population notes the deciding patient of each evaluation (the evaluator
        // runs the most decisive patient first); another aggregate notes none.
        let log = records(&dir.join(format!("pop-{i}-{aggregate}-cap")));
        let noted = log.iter().filter(|r| r.get("decided_by").is_some()).count();
        let ok = log.iter().filter(|r| r["status"] == "ok").count();
        if aggregate == "worst" {
            assert!(
                noted >= ok && ok > 0,
                "{aggregate}: {noted} noted of {ok} ok"
            );
            for r in &log {
                if let Some(p) = r.get("decided_by") {
                    assert!(p.as_u64().unwrap() < 3, "{r}");
                }
            }
        } else {
            assert_eq!(noted, 0, "{aggregate}");
        }
    }
}

#[test]
fn a_bws_study_takes_the_same_path_with_and_without_capping() {
    let dir = tmp("capping-bws");
    // The shipped rope-force study (walk and squat, worst, no e-stop) as short runs.
    let (n, total) = same_with_and_without_capping(&dir, "bws-lhs", &short_bws_force(96));
    assert!(n > 0, "bws lhs: nothing capped of {total}");
    let pso = short_bws_force(8).replace(
        "[solver]\nname = \"lhs\"\nsamples = 8\nbatch = 16\n",
        "[solver]\nname = \"pso\"\nparticles = 8\n[budget]\nmax_evaluations = 48\n",
    );
    assert!(pso.contains("\"pso\""));
    same_with_and_without_capping(&dir, "bws-pso", &pso);
}

#[test]
fn a_full_system_study_takes_the_same_path_with_and_without_capping() {
    let dir = tmp("capping-full");
    // The shipped joint study (gait, coupling, BWS; no e-stop) on a short gait: capped while
    // the BWS runs, its gait terms exact (final) and its force error a running maximum.
    let (n, total) = same_with_and_without_capping(&dir, "full-lhs", &short_full_joint(64));
    assert!(n > 0, "full lhs: nothing capped of {total}");
    let pso = short_full_joint(8).replace(
        "[solver]\nname = \"lhs\"\nsamples = 8\nbatch = 16\n",
        "[solver]\nname = \"pso\"\nparticles = 8\n[budget]\nmax_evaluations = 40\n",
    );
    assert!(pso.contains("\"pso\""));
    same_with_and_without_capping(&dir, "full-pso", &pso);
}
