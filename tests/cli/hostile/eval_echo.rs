//! Class 4: `eval` echoes every value that ran: a `--set` of a key the system reads that is not
//! a study parameter is in `given` (as given) and `configuration` (as it ran).

use super::*;

#[test]
fn eval_echoes_a_set_outside_the_study_parameters() {
    let dir = tmp("hostile-eval");
    let study = small_study(&dir);
    let o = expect(
        &[
            "eval",
            "--study",
            s(&study),
            "--set",
            "gait.period.n_win=3",
            "--set",
            "gait.waveform.gains.hip.k_s=0.5",
        ],
        0,
        &[],
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["given"]["gait.period.n_win"], 3, "{v}");
    assert_eq!(v["configuration"]["gait.period.n_win"], 3, "{v}");
    assert_eq!(v["given"]["gait.waveform.gains.hip.k_s"], 0.5, "{v}");
    assert_eq!(v["parameters"]["gait.waveform.gains.hip.k_s"], 0.5, "{v}");
    // The key changed the objective: it ran (the synthetic objective reads n_win).
    let plain = expect(&["eval", "--study", s(&study)], 0, &[]);
    let p: serde_json::Value = serde_json::from_slice(&plain.stdout).unwrap();
    assert!(p["given"].as_object().unwrap().is_empty(), "{p}");
    // Without --study, too.
    let o = expect(
        &[
            "eval",
            "--system",
            "synthetic",
            "--set",
            "gait.period.n_win=5",
        ],
        0,
        &[],
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["configuration"]["gait.period.n_win"], 5, "{v}");
    // And `eval --help` says so.
    let h = run_expect(&["eval", "--help"], 0);
    assert!(String::from_utf8_lossy(&h.stdout).contains("`configuration` as it ran"));
    let _ = std::fs::remove_dir_all(&dir);
}
