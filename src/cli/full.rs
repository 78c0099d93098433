//! `rehabtune simulate full` and `rehabtune bench full`: the full system (issue 7), the adapted
//! gait of \[G\] driving the body-weight support of \[B\], from the command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use super::ConfigArgs;
use crate::config::{ConfigError, Origin};
use crate::full::{self, FullRun, FullSeries};
use crate::gait;
use crate::output::{write_json, Column, Table};
use crate::tune::preset::GaitPreset;
use crate::Config;

/// Arguments of `rehabtune simulate full`.
#[derive(Debug, Clone, Args)]
pub struct FullArgs {
    /// \[G\] §3.2 condition of the gait: 1 (waveform), 2 (period) or 3 (both).
    #[arg(long, value_enum)]
    pub condition: GaitPreset,
    /// Brake the BWS winch (plate-2 position control off).
    #[arg(long)]
    pub no_position_control: bool,
    /// Configuration file and `--set` overrides (`gait.*`, `bws.*`, `full.*`).
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Output folder (default `results/runs/full-c<condition>[-nopc]`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Skip the figures.
    #[arg(long)]
    pub no_plots: bool,
}

/// Arguments of `rehabtune bench full`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Repetitions.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Lane width of the batch figure, 1, 2, 4 or 8 (default: the CPU's, 8 with AVX-512,
    /// 4 with AVX2).
    #[arg(long, value_name = "N")]
    pub lanes: Option<usize>,
    /// Configuration file and `--set` overrides (over condition 3).
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// Build the configuration: defaults → condition (and `--no-position-control`) → `--config` →
/// `--set`.
pub fn full_config(
    condition: GaitPreset,
    no_pc: bool,
    args: &ConfigArgs,
) -> Result<Config, ConfigError> {
    let mut base = Config::default();
    condition.apply(&mut base);
    let mut name = format!("condition {}", condition.number());
    if no_pc {
        base.bws.position_control.enabled = false;
        name += " --no-position-control";
    }
    args.build(&base, Origin::Preset(name))
}

/// The coupled series as a table (`full_timeseries.parquet`): what the stacked figure needs.
pub fn series_table(s: &FullSeries) -> Table {
    Table::new()
        .f64("t", s.t.clone())
        .f64("t_gait", s.t_gait.clone())
        .f64("phi", s.phi.clone())
        .f64("omega", s.omega.clone())
        .f64("q_hip", s.q_hip.clone())
        .f64("q_knee", s.q_knee.clone())
        .f64("q_hip_b", s.q_hip_b.clone())
        .f64("q_knee_b", s.q_knee_b.clone())
        .with("stance", Column::I64(s.stance.clone()))
        .f64("pelvis", s.pelvis.clone())
        .f64("x_p", s.x_p.clone())
        .f64("z_p", s.z_p.clone())
        .with("force_error", Column::OptF64(s.force_error.clone()))
        .with("x_r", Column::OptF64(s.x_r.clone()))
        .with(
            "plate2_excursion",
            Column::OptF64(s.plate2_excursion.clone()),
        )
        .with("theta", Column::OptF64(s.theta.clone()))
}

/// Write `DIR/gait/…` and `DIR/bws/…` (each system's own tables and metrics),
/// `DIR/full_timeseries.parquet` and the joint `DIR/metrics.json`.
pub fn write_outputs(dir: &Path, run: &FullRun) -> anyhow::Result<()> {
    super::gait::write_outputs(&dir.join("gait"), &run.gait)?;
    super::bws::series_table(&run.bws)
        .write_parquet(&dir.join("bws").join("timeseries.parquet"))?;
    write_json(&dir.join("bws").join("metrics.json"), &run.bws.to_json())?;
    if let Some(s) = &run.series {
        series_table(s).write_parquet(&dir.join("full_timeseries.parquet"))?;
    }
    write_json(&dir.join("metrics.json"), &run.metrics_json())?;
    Ok(())
}

/// A short summary of a coupled run.
pub fn summary(run: &FullRun) -> String {
    let g = &run.gait.metrics;
    let c = &run.coupling_metrics;
    use crate::output::console::fig;
    let last = |v: &Vec<f64>| v.last().map_or("-".into(), |x| fig(*x, 4));
    let mut s = format!("full system: {}\n", run.status());
    s += &format!(
        "  gait: status {}, final RRMSE hip {} knee {}, final period {} s\n",
        g.status,
        last(&g.rrmse_hip),
        last(&g.rrmse_knee),
        fig(g.final_period, 3)
    );
    s += &format!(
        "  coupling: stride {} m, mean speed {} m/s (range {}–{}), pelvis mean {} m, \
         peak-to-peak {} m (last cycle {}, {} bumps)\n",
        fig(c.stride_length, 3),
        fig(c.speed_mean, 3),
        fig(c.speed_min, 3),
        fig(c.speed_max, 3),
        fig(c.pelvis_mean, 4),
        fig(c.pelvis_peak_to_peak, 4),
        c.pelvis_peak_to_peak_last_cycle
            .map_or("-".into(), |v| format!("{} m", fig(v, 4))),
        c.pelvis_bumps_last_cycle
            .map_or("-".into(), |v| v.to_string()),
    );
    s += &super::bws::summary(&run.bws);
    s
}

/// `rehabtune simulate full`.
pub fn simulate(args: &FullArgs) -> anyhow::Result<i32> {
    let cfg = full_config(args.condition, args.no_position_control, &args.config)?;
    let dir = args.out.clone().unwrap_or_else(|| {
        let pc = if cfg.bws.position_control.enabled {
            ""
        } else {
            "-nopc"
        };
        PathBuf::from(format!(
            "results/runs/full-c{}{pc}",
            args.condition.number()
        ))
    });
    super::study::check_out(&dir)?;
    super::out_kind::check_kind(&dir, super::out_kind::OutKind::Run)?;
    let gait_bytes = crate::gait::recorded_bytes(&cfg.gait);
    let bws_bytes =
        crate::bws::recorded_bytes(&cfg.bws, cfg.bws.scenario.pretension + cfg.gait.duration);
    crate::core::memory::fits(
        &format!(
            "recording gait.duration = {} s at gait.dt = {} s with the BWS",
            cfg.gait.duration, cfg.gait.dt
        ),
        gait_bytes.saturating_add(bws_bytes),
    )
    .map_err(super::study::UsageError)?;
    // A desired-trajectory CSV is read before the output folder is made.
    crate::gait::desired_trajectories(&cfg.gait.desired)?;
    super::study::create_out(&dir)?;
    let run = full::simulate(&cfg, true)?;
    write_outputs(&dir, &run)?;
    if !args.no_plots {
        // the stacked figure here, each system's own in its subfolder
        if let Err(e) = crate::plot::plot_tree(&dir) {
            eprintln!("warning: figures not drawn: {e:#} (retry with `rehabtune plot`)");
        }
    }
    crate::out!("{}", summary(&run));
    crate::outln!("wrote {}", dir.display());
    Ok(if run.status() == "diverged" { 1 } else { 0 })
}

fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// `rehabtune bench full`: the coupled condition-3 run (40 s of gait after the BWS
/// pretension) against the gait-only run and the BWS-only run of the same motion, and the
/// coupled run as a batch of `lanes` copies in lockstep ([`full::simulate_batch`]; the copies'
/// BWS lanes share one motion), the batch time amortised per evaluation.
pub fn bench(args: &BenchArgs) -> anyhow::Result<i32> {
    let lanes = super::study::parse_lanes(args.lanes)?;
    let cfg = full_config(GaitPreset(gait::Condition::Three), false, &args.config)?;
    let repeat = args.repeat.max(1);
    let copies = vec![&cfg; lanes];
    // the motion of the BWS-only run: the coupling of one gait run, built once outside the timing
    let g = gait::simulate(&cfg.gait, true)?;
    let coupling = full::couple_run(&cfg, &g)?;
    let sc = full::scenario(&cfg, &coupling);
    let (mut tg, mut tb, mut tf, mut tbatch) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeat {
        let t0 = Instant::now();
        std::hint::black_box(gait::simulate(&cfg.gait, false)?);
        tg.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        std::hint::black_box(crate::bws::simulation::simulate_scenario(
            &cfg.bws, &sc, "full", false,
        ));
        tb.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let run = full::simulate(&cfg, false)?;
        tf.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let runs = full::simulate_batch(&copies, lanes);
        tbatch.push(t0.elapsed().as_secs_f64() / lanes as f64);
        // The batch's lanes are the scalar run, bit for bit.
        for r in runs {
            anyhow::ensure!(
                r?.metrics_json() == run.metrics_json(),
                "a batch lane differs from the scalar run"
            );
        }
        last = Some(run);
    }
    let run = last.expect("at least one repetition");
    let (mg, mb, mf) = (median(&mut tg), median(&mut tb), median(&mut tf));
    let mbatch = median(&mut tbatch);
    let sim = run.bws.metrics.end_time;
    crate::outln!(
        "full condition 3 ({} s gait + {} s pretension = {sim} s simulated), median of {repeat} runs:",
        cfg.gait.duration, cfg.bws.scenario.pretension
    );
    crate::outln!("  gait only (recording off)      {:8.2} ms", mg * 1e3);
    crate::outln!("  BWS only, same motion          {:8.2} ms", mb * 1e3);
    crate::outln!(
        "  sum                            {:8.2} ms",
        (mg + mb) * 1e3
    );
    crate::outln!(
        "  coupled                        {:8.2} ms  = {:.3} × sum (target ≤ 1.20); {:.0}× real time",
        mf * 1e3,
        mf / (mg + mb),
        sim / mf
    );
    crate::outln!(
        "  {:<31}{:8.2} ms  per evaluation; coupled / batch {:.2}",
        format!("coupled, batch (--lanes {lanes})"),
        mbatch * 1e3,
        mf / mbatch
    );
    crate::outln!("  status {}", run.status());
    Ok(0)
}
