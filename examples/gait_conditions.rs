//! Run the three conditions of \[G\] §3.2 through the library API and print how fast the
//! waveform and the period converge.
//!
//! `cargo run --release --example gait_conditions`

use rehabtune::gait::{simulate, Condition};

fn main() -> anyhow::Result<()> {
    for c in [Condition::One, Condition::Two, Condition::Three] {
        let mut cfg = c.config();
        // any parameter is a plain field: here the paper's hip gains, all three equal
        cfg.waveform.gains.hip.k_s = 0.65;
        let run = simulate(&cfg, false)?;
        let m = &run.metrics;
        println!(
            "condition {}: hip RRMSE {:.3} → {:.3} (settled at cycle {:?}), knee {:.3} → {:.3}, final period {:.3} s",
            c.number(),
            m.rrmse_hip[0],
            m.rrmse_hip.last().unwrap(),
            m.settle_cycle_hip,
            m.rrmse_knee[0],
            m.rrmse_knee.last().unwrap(),
            m.final_period,
        );
    }
    Ok(())
}
