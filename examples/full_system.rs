//! The full system through the library: \[G\] condition 3 (the gait's waveform and period both
//! adapt) driving the body-weight support of \[B\], with the default force-loop gains and with the
//! stiffer integral and derivative gains that hold \[B\]'s ±2.5 N while the gait adapts.
//!
//! `cargo run --release --example full_system`

use rehabtune::full;
use rehabtune::gait::Condition;
use rehabtune::Config;

fn main() -> anyhow::Result<()> {
    for (label, k_i, k_d) in [
        ("default gains", 40.0, 0.008),
        ("K_iF = 160, K_dF = 0.015", 160.0, 0.015),
    ] {
        let mut cfg = Config::default();
        Condition::Three.apply(&mut cfg.gait);
        cfg.bws.rope_force.k_i = k_i;
        cfg.bws.rope_force.k_d = k_d;
        let run = full::simulate(&cfg, false)?;
        let b = &run.bws.metrics;
        println!(
            "{label:>26}: {}; max force error {:.2} N, e-stops {}, final hip RRMSE {:.3}, final period {:.3} s",
            run.status(),
            b.force_error_max.unwrap_or(f64::NAN),
            b.estops.len(),
            run.gait.metrics.rrmse_hip.last().copied().unwrap_or(f64::NAN),
            run.gait.metrics.final_period,
        );
    }
    Ok(())
}
