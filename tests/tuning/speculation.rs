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

/// The log's records without their wall times, in log order.
fn records(dir: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(dir.join("evaluations.jsonl")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_time");
            v
        })
        .collect()
}

/// Run `text` at one and at two threads (one lane, so that each patient's run is its own);
/// assert the same log and return the records and how many were capped.
fn same_at_one_and_two_threads(dir: &Path, name: &str, text: &str) -> (Vec<Value>, usize) {
    let file = write(dir, &format!("{name}.toml"), text);
    let f = file.to_str().unwrap();
    let logs: Vec<Vec<Value>> = ["1", "2"]
        .iter()
        .map(|threads| {
            let out = dir.join(format!("{name}-t{threads}"));
            run_expect(
                &[
                    "study",
                    f,
                    "--out",
                    out.to_str().unwrap(),
                    "--threads",
                    threads,
                    "--quiet",
                    "--no-plots",
                    "--no-sensitivity",
                ],
                0,
            );
            records(&out)
        })
        .collect();
    assert_eq!(logs[0].len(), logs[1].len(), "{name}: evaluations");
    for (a, b) in logs[0].iter().zip(&logs[1]) {
        assert_eq!(a, b, "{name}: a record differs at two threads");
    }
    let capped = logs[0].iter().filter(|r| r["status"] == "capped").count();
    (logs.into_iter().next().unwrap(), capped)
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
    let file = dir.join("syn-nm.toml");
    let out = dir.join("syn-nm-t4");
    run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "4",
            "--quiet",
            "--no-plots",
            "--no-sensitivity",
        ],
        0,
    );
    assert_eq!(records(&out), log, "a record differs at four threads");
}
