//! The walking force error of the body-weight support \[B\] against the plate-2 friction level,
//! through the library API. docs/model.md §2.3: the walking error depends on this friction almost alone
//! (≈ 2 N at the default 2.5 N Coulomb level, ≈ 3.5 N at 5 N), since it acts between the measured
//! spring and the rope, where no loop sees it.
//!
//! `cargo run --release --example bws_friction_sweep`

use rehabtune::bws::{simulate, BwsConfig, ScenarioKind};

fn main() -> anyhow::Result<()> {
    println!("plate-2 Coulomb friction [N]   max force error [N]   rms [N]");
    for coulomb in [0.0, 1.25, 2.5, 5.0, 7.5] {
        let mut cfg = BwsConfig::default();
        cfg.apply_scenario(ScenarioKind::Walk);
        let f = &mut cfg.elastic.plate2_friction;
        // keep the stiction level at 1.2 × Coulomb, as in the defaults (2.5 → 3)
        f.coulomb = coulomb;
        f.stiction = 1.2 * coulomb;
        let m = simulate(&cfg, false)?.metrics;
        println!(
            "{coulomb:>28.2}   {:>19.3}   {:>7.3}",
            m.force_error_max.unwrap_or(f64::NAN),
            m.force_error_rms.unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
