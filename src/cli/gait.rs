//! `rehabtune simulate gait` and `rehabtune bench gait`.

use std::path::{Path, PathBuf};

use clap::Args;

use super::ConfigArgs;
use crate::config::Origin;
use crate::gait::{self, Condition, GaitRun};
use crate::output::{write_json, Column, Table};
use crate::tune::preset::GaitPreset;
use crate::Config;

/// Arguments of `simulate gait`.
#[derive(Debug, Clone, Args)]
pub struct GaitArgs {
    /// \[G\] §3.2 condition: 1 (waveform), 2 (period) or 3 (both).
    #[arg(long, value_enum)]
    pub condition: GaitPreset,
    /// Add the spasm preset (`gait.spasm.enabled = true`; see `gait.spasm.*`).
    #[arg(long)]
    pub spasm: bool,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Output folder (default `results/runs/gait-c<condition>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Do not draw the figures (`DIR/figures/*.png`, `*.svg`).
    #[arg(long)]
    pub no_plots: bool,
}

/// The configuration of a condition with the file and `--set` layers applied.
pub fn gait_config(
    condition: GaitPreset,
    spasm: bool,
    args: &ConfigArgs,
) -> Result<Config, crate::config::ConfigError> {
    let mut base = Config::default();
    condition.apply(&mut base);
    base.gait.spasm.enabled |= spasm;
    let name = format!(
        "condition {}{}",
        condition.number(),
        if spasm { " + spasm" } else { "" }
    );
    args.build(&base, Origin::Preset(name))
}

/// Run `simulate gait`.
pub fn simulate(args: &GaitArgs) -> anyhow::Result<i32> {
    let cfg = gait_config(args.condition, args.spasm, &args.config)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let spasm = if args.spasm { "-spasm" } else { "" };
        PathBuf::from(format!(
            "results/runs/gait-c{}{spasm}",
            args.condition.number()
        ))
    });
    super::study::check_out(&out)?;
    super::out_kind::check_kind(&out, super::out_kind::OutKind::Run)?;
    crate::core::memory::fits(
        &format!(
            "recording gait.duration = {} s at gait.dt = {} s",
            cfg.gait.duration, cfg.gait.dt
        ),
        gait::recorded_bytes(&cfg.gait),
    )
    .map_err(super::study::UsageError)?;
    // A desired-trajectory CSV is read before the output folder is made.
    crate::gait::desired_trajectories(&cfg.gait.desired)?;
    super::study::create_out(&out)?;
    let run = gait::simulate(&cfg.gait, true)?;
    write_outputs(&out, &run)?;
    if !args.no_plots {
        // The tables are written; a figure that cannot be drawn is a warning, not a failed run.
        if let Err(e) = crate::plot::draw_folder(&out) {
            eprintln!("warning: figures not drawn: {e:#} (retry with `rehabtune plot`)");
        }
    }
    print_summary(&run)?;
    crate::outln!("wrote {}", out.display());
    Ok(if run.metrics.ok() { 0 } else { 1 })
}

/// Write `timeseries.parquet`, `cycles.parquet`, `cycles.csv` and `metrics.json` to `dir`.
pub fn write_outputs(dir: &Path, run: &GaitRun) -> anyhow::Result<()> {
    if let Some(t) = timeseries_table(run) {
        t.write_parquet(&dir.join("timeseries.parquet"))?;
    }
    let cycles = cycles_table(run);
    cycles.write_parquet(&dir.join("cycles.parquet"))?;
    cycles.write_csv(&dir.join("cycles.csv"))?;
    write_json(&dir.join("metrics.json"), &run.metrics_json())?;
    Ok(())
}

/// The recorded time series (`timeseries.parquet`), if the run recorded them.
pub fn timeseries_table(run: &GaitRun) -> Option<Table> {
    let ts = run.timeseries.as_ref()?;
    let mut t = Table::new()
        .f64("t", ts.t.clone())
        .f64("phi", ts.phi.clone())
        .f64("omega", ts.omega.clone())
        .f64("delta_s", ts.delta_s.clone());
    for (name, j) in ["hip", "knee"].iter().zip(&ts.joints) {
        t = t
            .f64(&format!("y_d_{name}"), j.y_d.clone())
            .f64(&format!("y_r_{name}"), j.y_r.clone())
            .f64(&format!("q_{name}"), j.q.clone())
            .f64(&format!("qd_{name}"), j.qd.clone())
            .f64(&format!("tau_r_{name}"), j.tau_r.clone())
            .f64(&format!("tau_h_{name}"), j.tau_h.clone());
    }
    Some(t)
}

/// One row per cycle k: the RRMSE of window k and the period of reference cycle k.
pub fn cycles_table(run: &GaitRun) -> Table {
    let m = &run.metrics;
    let rows = m.rrmse_hip.len().max(m.period.len());
    let opt = |v: &Vec<f64>| (0..rows).map(|k| v.get(k).copied()).collect::<Vec<_>>();
    Table::new()
        .with("cycle", Column::I64((1..=rows as i64).collect()))
        .with(
            "window_start",
            Column::F64((0..rows).map(|k| k as f64 * m.desired_period).collect()),
        )
        .with("rrmse_hip", Column::OptF64(opt(&m.rrmse_hip)))
        .with("rrmse_knee", Column::OptF64(opt(&m.rrmse_knee)))
        .with("ref_cycle_start", Column::OptF64(opt(&m.ref_cycle_start)))
        .with("period", Column::OptF64(opt(&m.period)))
}

/// Print the cycle table and the status line. A figure that is not finite (after a divergence)
/// is printed as `-`, and the table stops at the first cycle without a finite figure: a
/// diverged run is reported by its status line, never as rows of NaN.
fn print_summary(run: &GaitRun) -> anyhow::Result<()> {
    let m = &run.metrics;
    let fmt = |v: Option<f64>, p: usize| {
        v.filter(|x| x.is_finite())
            .map_or("-".into(), |x| format!("{x:.p$}"))
    };
    crate::outln!("cycle  window_start  rrmse_hip  rrmse_knee  period");
    let rows = m.rrmse_hip.len().max(m.period.len());
    let finite = |v: &Vec<f64>, k: usize| v.get(k).is_some_and(|x| x.is_finite());
    for k in 0..rows {
        if !(finite(&m.rrmse_hip, k) || finite(&m.rrmse_knee, k) || finite(&m.period, k)) {
            crate::outln!("  ... cycles {}-{rows}: no finite figure", k + 1);
            break;
        }
        crate::outln!(
            "{:>5}  {:>12.1}  {:>9}  {:>10}  {:>6}",
            k + 1,
            k as f64 * m.desired_period,
            fmt(m.rrmse_hip.get(k).copied(), 4),
            fmt(m.rrmse_knee.get(k).copied(), 4),
            fmt(m.period.get(k).copied(), 3),
        );
    }
    let s = |v: Option<usize>| v.map_or("never".into(), |c| format!("cycle {c}"));
    crate::outln!(
        "status {}{}; settled: hip {}, knee {}; final period {} s",
        m.status,
        m.diverged_at
            .map_or(String::new(), |t| format!(" at {t:.3} s")),
        s(m.settle_cycle_hip),
        s(m.settle_cycle_knee),
        fmt(Some(m.final_period), 3)
    );
    Ok(())
}

/// `bench gait`: condition 3, 40 s at dt = 1 ms, without recording: one run (`--lanes 1`) and a
/// batch of the same configuration at `lanes` (default the CPU's lane width; time per evaluation
/// = batch time / lanes), with the paper's fit; the least-squares and the constrained fit; and one constrained
/// fit (N = 100, K = 200) with an active limit.
pub fn bench(repeats: usize, lanes: Option<usize>) -> anyhow::Result<()> {
    let width = super::study::parse_lanes(lanes)?;
    let time_run = |cfg: &crate::gait::GaitConfig| -> anyhow::Result<Vec<f64>> {
        let model = gait::GaitModel::new(cfg)?;
        let mut times = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let t0 = std::time::Instant::now();
            let run = gait::simulate_model(&model, false)?;
            times.push(t0.elapsed().as_secs_f64());
            std::hint::black_box(run);
        }
        Ok(times)
    };
    let cfg = Condition::Three.config();
    let mut plain = time_run(&cfg)?;
    let plain_median =
        super::report_bench("gait condition 3 (40 s, dt 1 ms)", cfg.duration, &mut plain)?;
    // the same configuration in every lane of one batch
    let batch = vec![&cfg; width];
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let t0 = std::time::Instant::now();
        let runs = gait::simulate_batch(&batch, width);
        times.push(t0.elapsed().as_secs_f64() / width as f64);
        for r in runs {
            std::hint::black_box(r?);
        }
    }
    let batch_median = super::report_bench(
        &format!("gait condition 3, batch of {width} lanes, per evaluation"),
        cfg.duration,
        &mut times,
    )?;
    crate::outln!(
        "  scalar / batch time per evaluation: {:.2}",
        plain_median / batch_median
    );
    mixed_batch(&cfg, width, batch_median / cfg.duration)?;
    let mut ls = cfg.clone();
    ls.fit.method = crate::gait::config::FitMethod::LeastSquares;
    let mut times = time_run(&ls)?;
    let ls_median = super::report_bench(
        "gait condition 3, least-squares fit",
        cfg.duration,
        &mut times,
    )?;
    let mut cons = cfg.clone();
    cons.fit.method = crate::gait::config::FitMethod::Constrained;
    cons.constraints.limits.knee.y_max = 0.9;
    let mut times = time_run(&cons)?;
    let cons_median = super::report_bench(
        "gait condition 3, constrained fit (knee y_max 0.9 rad)",
        cfg.duration,
        &mut times,
    )?;
    crate::outln!(
        "  constrained / least-squares run time: {:.2}; constrained / eq8: {:.2}",
        cons_median / ls_median,
        cons_median / plain_median
    );
    // one constrained fit of the desired knee trajectory with its peak cut
    let model = gait::GaitModel::new(&cons)?;
    let d = &model.desired[1];
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(50) {
        let t0 = std::time::Instant::now();
        let w = model.fit_fourier(1, d, std::f64::consts::PI)?;
        times.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(w);
    }
    times.sort_by(f64::total_cmp);
    crate::outln!(
        "one constrained fit (N = 100, K = 200, 2000 samples, active limit): median {:.3} ms, min {:.3} ms",
        times[times.len() / 2] * 1e3,
        times[0] * 1e3
    );
    Ok(())
}

/// The mixed-length batch of `bench gait`: 64 runs of condition 3 of 2–40 s (and gains) streamed
/// through `width` lanes, against the same runs one by one: time per evaluation, the lane
/// utilisation (lane-steps doing work / lane-steps run) and the batch's time per simulated
/// second against the homogeneous batch's `homogeneous` (s per simulated s).
fn mixed_batch(
    cfg: &crate::gait::GaitConfig,
    width: usize,
    homogeneous: f64,
) -> anyhow::Result<()> {
    let cfgs: Vec<crate::gait::GaitConfig> = (0..64)
        .map(|k| {
            let mut c = cfg.clone();
            // 2–40 s in whole seconds, spread by the golden ratio
            c.duration = 2.0 + (38.0 * ((k as f64 * 0.618_033_988_75) % 1.0)).round();
            c.waveform.gains.hip.k_s = 0.2 + 0.6 * ((k as f64 * 0.414_213_562) % 1.0);
            c
        })
        .collect();
    let simulated: f64 = cfgs.iter().map(|c| c.duration).sum();
    let refs: Vec<&crate::gait::GaitConfig> = cfgs.iter().collect();
    let models: Vec<gait::GaitModel> = cfgs
        .iter()
        .map(gait::GaitModel::new)
        .collect::<anyhow::Result<_>>()?;
    let t0 = std::time::Instant::now();
    for m in &models {
        std::hint::black_box(gait::simulate_model(m, false)?);
    }
    let scalar = t0.elapsed().as_secs_f64() / 64.0;
    let before = crate::core::stream::utilisation();
    let t0 = std::time::Instant::now();
    for r in gait::simulate_batch(&refs, width) {
        std::hint::black_box(r?);
    }
    let batch = t0.elapsed().as_secs_f64() / 64.0;
    let after = crate::core::stream::utilisation();
    let (run, busy) = (after.0 - before.0, after.1 - before.1);
    crate::outln!(
        "gait mixed batch (64 runs of 2-40 s, {simulated:.0} s simulated) at {width} lanes: \
         scalar {:.2} ms, batch {:.2} ms per evaluation; scalar / batch {:.2}; lane utilisation \
         {:.3}; batch time per simulated s / the homogeneous batch's {:.2}",
        scalar * 1e3,
        batch * 1e3,
        scalar / batch,
        busy as f64 / run.max(1) as f64,
        batch * 64.0 / simulated / homogeneous
    );
    Ok(())
}
