//! The main job's claims: every claim of docs/model.md §4 passes with the defaults, and the figures
//! equal the committed `results/paper/summary.json`, so a change in the physics cannot land
//! unnoticed.

use rehabtune::reproduce::{evaluate, experiments, run_all, Results};

/// The tolerance on every reproduced figure: the regression policy the golden checks use too
/// (`rehabtune::tune::tolerance`, absolute).
const TOL: f64 = rehabtune::tune::tolerance::REGRESSION;

#[test]
fn every_claim_passes_and_matches_the_committed_summary() {
    let exps = experiments();
    let outcomes = run_all(&exps, false).unwrap();
    let claims = evaluate(&Results::new(&exps, &outcomes));
    for c in &claims {
        assert!(c.pass, "claim {} fails: {}", c.id, c.figure);
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/results/paper/summary.json");
    let committed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("committed summary")).unwrap();
    let stored = committed["claims"].as_array().unwrap();
    assert_eq!(stored.len(), claims.len(), "the set of claims changed");
    for (c, s) in claims.iter().zip(stored) {
        assert_eq!(s["id"], c.id);
        assert_eq!(s["pass"], c.pass, "{}", c.id);
        for (name, &v) in &c.values {
            let sv = s["values"][name].as_f64().unwrap_or(f64::NAN);
            let tol = TOL;
            assert!(
                (v - sv).abs() <= tol || (v.is_nan() && sv.is_nan()),
                "{} {name}: now {v}, committed {sv} (tolerance {tol})",
                c.id
            );
        }
    }
}
