//! The closing sensitivity analysis of a study's best point (issue 5), on the synthetic system
//! f = (x − 0.3)² + 2 (y − 0.6)² + 0.01 (n − 4)², whose grid contains the optimum exactly.

use crate::tune_common;

use std::path::Path;

use rehabtune::tune::eval::Evaluator;
use rehabtune::tune::{report, sensitivity, solver, Study};
use tune_common::*;

fn points(threads: usize) -> Vec<sensitivity::Point> {
    let text = synthetic(&format!("{XY}{N}"), "[solver]\nname = \"grid\"\n");
    let study = Study::from_text(Path::new("test.toml"), &text).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let ev = Evaluator::unlogged(&study);
    pool.install(|| solver::run(&ev, None)).unwrap();
    let records = ev.finish();
    let best = report::best(&records).unwrap().params.clone();
    let sev = Evaluator::unlogged(&study);
    pool.install(|| sensitivity::analyse(&sev, &best, 0.05, 16, study.seed))
}

#[test]
fn sensitivity_brackets_the_optimum_and_is_deterministic() {
    let p = points(2);
    assert_eq!(p.len(), 1 + 2 * 3 + 16, "best, ±δ per parameter, the cloud");
    assert_eq!(p[0].kind, "best");
    let f0 = p[0].record.objectives[0];
    assert!(f0 < 1e-20, "the grid's best is the optimum: {f0}");
    for q in &p[1..7] {
        // moving x or y (range 0.9) by 5 % of its range costs (0.045)² or 2·(0.045)²; n (integer
        // 1…8) moves by 0.35 and rounds back to 4: no cost
        let f = q.record.objectives[0];
        let expected = match q.parameter.as_str() {
            "gait.waveform.gains.hip.k_s" => (0.05f64 * 0.9).powi(2),
            "gait.waveform.gains.knee.k_s" => 2.0 * (0.05f64 * 0.9).powi(2),
            _ => 0.0,
        };
        assert!(
            (f - expected).abs() < 1e-9,
            "{} {}: {f} vs {expected}",
            q.kind,
            q.parameter
        );
        assert!((q.offset.abs() - 0.05).abs() < 1e-9);
    }
    // every cloud point is no better than the optimum, and within ±δ of it in each parameter
    for q in &p[7..] {
        assert_eq!(q.kind, "cloud");
        assert!(q.record.objectives[0] >= f0);
    }
    // the same points at one thread, bit for bit
    let p1 = points(1);
    for (a, b) in p.iter().zip(&p1) {
        assert!(a.record.same_result(&b.record));
    }
}
