//! Speculative patients: where a solver evaluates one point at a time and the evaluator has
//! a thread per patient (`--threads 2` or more), an item's patients run side by side and are
//! settled in their order afterwards (a patient after a capped one is the capped marker). The
//! log must be the one patient-by-patient evaluation (`--threads 1`) gives, record for record
//! but for wall times, with some items decided by their first patient, so that the marker
//! and the stop of a speculative run are both exercised.

use crate::tune_common;

use std::path::Path;

use serde_json::Value;
use tune_common::*;

/// The log's records without their wall times, by (phase, id) (the log's own order is the
/// order in which records finished, which threads may change).
fn records(dir: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(dir.join("evaluations.jsonl")).unwrap();
    let mut v: Vec<Value> = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_time");
            v
        })
        .collect();
    v.sort_by_key(|r| (r["phase"].as_u64().unwrap_or(0), r["id"].as_u64().unwrap()));
    v
}

/// The records of the study `file` run at `threads` into `dir/name-t<threads>`.
fn log_at(dir: &Path, name: &str, file: &Path, threads: &str) -> Vec<Value> {
    let out = dir.join(format!("{name}-t{threads}"));
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let quiet = ["--quiet", "--no-plots", "--no-sensitivity"];
    let mut args = vec!["study", f, "--out", o, "--threads", threads];
    args.extend(quiet);
    run_expect(&args, 0);
    records(&out)
}

/// Run `text` at one and at two threads; assert the same log and return the records and how
/// many were capped.
fn same_at_one_and_two_threads(dir: &Path, name: &str, text: &str) -> (Vec<Value>, usize) {
    let file = write(dir, &format!("{name}.toml"), text);
    let one = log_at(dir, name, &file, "1");
    let two = log_at(dir, name, &file, "2");
    assert_eq!(one.len(), two.len(), "{name}: evaluations");
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(a, b, "{name}: a record differs at two threads");
    }
    let capped = one.iter().filter(|r| r["status"] == "capped").count();
    (one, capped)
}

#[test]
fn nelder_mead_on_the_bws_population_logs_the_same_at_one_and_two_threads() {
    let dir = tmp("speculation-bws");
    // The shipped rope-force study (walk and squat, worst, no e-stop) on short runs, with a
    // solver that evaluates one point at a time after its first simplex.
    let text = short_bws_force(8).replace(
        "[solver]\nname = \"lhs\"\nsamples = 8\nbatch = 16\n",
        "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 60\n",
    );
    assert!(text.contains("\"nelder-mead\""));
    let (log, capped) = same_at_one_and_two_threads(&dir, "bws-nm", &text);
    assert_eq!(log.len(), 60);
    assert!(capped > 0, "nothing capped of {}", log.len());
}

#[test]
fn nelder_mead_on_a_three_patient_population_logs_the_same_at_one_and_two_threads() {
    let dir = tmp("speculation-synthetic");
    // Three patients: a later one is decided by either earlier one. Two threads hold at most
    // two runs, so the first simplex runs patient by patient and the steps after it do not
    // speculate; four threads (the rayon pool of the test's machine may have fewer cores,
    // which changes nothing) hold all three.
    let text = format!(
        "system = \"synthetic\"\nseed = 5\n{XY}\n[[objective]]\nname = \"err\"\n\
         [[objective.term]]\nmetric = \"err\"\nreduce = \"mean\"\nfrom = 1\nto = 5\n\
         [population]\naggregate = \"worst\"\n[[population.case]]\ngait.period.n_win = 2\n\
         [[population.case]]\ngait.period.n_win = 7\n[[population.case]]\n\
         gait.period.n_win = 4\n[solver]\nname = \"nelder-mead\"\n[budget]\n\
         max_evaluations = 80\n"
    );
    let (log, capped) = same_at_one_and_two_threads(&dir, "syn-nm", &text);
    assert!(log.len() > 30, "{} evaluations", log.len());
    assert!(capped > 0, "nothing capped of {}", log.len());
    let four = log_at(&dir, "syn-nm", &dir.join("syn-nm.toml"), "4");
    assert_eq!(four, log, "a record differs at four threads");
}
