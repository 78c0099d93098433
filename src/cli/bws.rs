//! `rehabtune simulate bws` and `rehabtune bench bws`: the body-weight support \[B\] from the
//! command line.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::ConfigArgs;
use crate::bws::{simulate as simulate_bws, BwsConfig, BwsRun, Status};
use crate::config::{ConfigError, Origin};
use crate::output::{write_json, Table};
use crate::tune::preset::BwsPreset;
use crate::Config;

/// Arguments of `rehabtune simulate bws`.
#[derive(Debug, Clone, Args)]
pub struct BwsArgs {
    /// Scenario preset (default: `bws.scenario.kind` of the configuration).
    #[arg(long, value_enum)]
    pub scenario: Option<BwsPreset>,
    /// Brake the winch (plate-2 position control off).
    #[arg(long)]
    pub no_position_control: bool,
    /// Configuration file and `--set` overrides.
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Output folder (default `results/runs/bws-<scenario>[-nopc]`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Do not draw the figures (`DIR/figures/*.png`, `*.svg`).
    #[arg(long)]
    pub no_plots: bool,
}

/// Arguments of `rehabtune bench bws`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Repetitions.
    #[arg(long, default_value_t = 10)]
    pub repeat: usize,
    /// Lane width of the batch figure, 1, 2, 4 or 8 (default: the CPU's, 8 with AVX-512,
    /// 4 with AVX2).
    #[arg(long, value_name = "N")]
    pub lanes: Option<usize>,
    /// Configuration file and `--set` overrides (default: the walking scenario).
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// Build the configuration: defaults → presets → `--config` → `--set`.
fn build(
    scenario: Option<BwsPreset>,
    no_pc: bool,
    args: &ConfigArgs,
) -> Result<BwsConfig, ConfigError> {
    let mut base = Config::default();
    let mut names = Vec::new();
    if let Some(s) = scenario {
        s.apply(&mut base);
        names.push(format!("--scenario {}", s.name()));
    }
    if no_pc {
        base.bws.position_control.enabled = false;
        names.push("--no-position-control".into());
    }
    let origin = if names.is_empty() {
        Origin::Default
    } else {
        Origin::Preset(names.join(" "))
    };
    Ok(args.build(&base, origin)?.bws)
}

/// The time series as a table.
pub fn series_table(run: &BwsRun) -> Table {
    let mut t = Table::new();
    if let Some(s) = &run.series {
        for (name, v) in s.columns() {
            t = t.f64(name, v.clone());
        }
    }
    t
}

/// `rehabtune simulate bws`: run, write `timeseries.parquet` and `metrics.json`, summarise.
pub fn simulate(args: &BwsArgs) -> anyhow::Result<i32> {
    let cfg = build(args.scenario, args.no_position_control, &args.config)?;
    let dir = args.out.clone().unwrap_or_else(|| {
        let pc = if cfg.position_control.enabled {
            ""
        } else {
            "-nopc"
        };
        PathBuf::from(format!("results/runs/bws-{}{pc}", cfg.scenario.kind.name()))
    });
    super::study::check_out(&dir)?;
    super::out_kind::check_kind(&dir, super::out_kind::OutKind::Run)?;
    // Reads a CSV motion (refusing one too long for the plant step) and bounds the recording.
    let scenario = crate::bws::scenario::Scenario::new(&cfg)?;
    crate::core::memory::fits(
        &format!(
            "recording {} s of the scenario at bws.control.plant_step = {} s",
            scenario.duration, cfg.control.plant_step
        ),
        crate::bws::recorded_bytes(&cfg, scenario.duration),
    )
    .map_err(super::study::UsageError)?;
    super::study::create_out(&dir)?;
    let run = simulate_bws(&cfg, true)?;
    series_table(&run).write_parquet(&dir.join("timeseries.parquet"))?;
    write_json(&dir.join("metrics.json"), &run.to_json())?;
    if !args.no_plots {
        // The tables are written; a figure that cannot be drawn is a warning, not a failed run.
        if let Err(e) = crate::plot::draw_folder(&dir) {
            eprintln!("warning: figures not drawn: {e:#} (retry with `rehabtune plot`)");
        }
    }
    crate::out!("{}", summary(&run));
    crate::outln!("wrote {}", dir.display());
    Ok(match run.metrics.status {
        Status::Diverged => 1,
        _ => 0,
    })
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.filter(|v| v.is_finite())
        .map_or("—".into(), |v| format!("{v:.4} {unit}"))
}

/// A short human-readable summary of a run.
pub fn summary(run: &BwsRun) -> String {
    use crate::output::console::fig;
    let m = &run.metrics;
    let mut s = String::new();
    let status = match m.status {
        Status::Ok => "ok".to_string(),
        Status::Diverged => format!(
            "DIVERGED at t = {:.4} s",
            m.diverged_at.unwrap_or(m.end_time)
        ),
        Status::Stopped => format!("stopped at t = {:.4} s", m.stopped_at.unwrap_or(m.end_time)),
    };
    s += &format!(
        "bws {} (position control {}): {status}\n",
        m.scenario,
        if m.position_control { "on" } else { "off" }
    );
    s += &format!(
        "  force error from t = {:.1} s: max {}, rms {}\n",
        m.force_window_start,
        opt(m.force_error_max, "N"),
        opt(m.force_error_rms, "N")
    );
    s += &format!(
        "  pretension: rise {}, settle {}, steady-state error {}\n",
        opt(m.rise_time, "s"),
        opt(m.settle_time, "s"),
        opt(m.steady_state_error, "N")
    );
    s += &format!(
        "  rope angle max {}°, plate-2 excursion [{}, {}] m\n",
        fig(m.rope_angle_max_deg, 4),
        fig(m.plate2_min, 4),
        fig(m.plate2_max, 4)
    );
    s += &format!(
        "  saturation: cylinder {}, winch {}, gantry {}\n",
        fig(m.saturation.cylinder, 3),
        fig(m.saturation.winch, 3),
        fig(m.saturation.gantry, 3)
    );
    s += &format!(
        "  e-stops: {}; slack events: {}\n",
        if m.estops.is_empty() {
            "none".to_string()
        } else {
            m.estops
                .iter()
                .map(|e| format!("{:?} at {:.3} s", e.kind, e.time))
                .collect::<Vec<_>>()
                .join(", ")
        },
        m.slack_events.len()
    );
    s
}

/// `rehabtune bench bws`: time the walking scenario (recording off), one configuration at a
/// time (`--lanes 1`, the scalar path) and as a batch of `lanes` copies in lockstep
/// ([`crate::bws::simulate_batch`]), the batch time amortised per evaluation.
pub fn bench(args: &BenchArgs) -> anyhow::Result<i32> {
    let lanes = super::study::parse_lanes(args.lanes)?;
    let cfg = build(Some(BwsPreset::Walk), false, &args.config)?;
    let repeat = args.repeat.max(1);
    let mut scalar = Vec::with_capacity(repeat);
    let mut batch = Vec::with_capacity(repeat);
    let mut last = None;
    let copies = vec![&cfg; lanes];
    for _ in 0..repeat {
        let t0 = Instant::now();
        let run = match simulate_bws(&cfg, false) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(2);
            }
        };
        scalar.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let runs = crate::bws::simulate_batch(&copies, lanes);
        batch.push(t0.elapsed().as_secs_f64() / lanes as f64);
        // The batch's lanes are the scalar run, bit for bit.
        for r in runs {
            anyhow::ensure!(
                r.is_ok_and(|r| r.metrics == run.metrics),
                "a batch lane differs from the scalar run"
            );
        }
        last = Some(run);
    }
    let run = last.expect("at least one repetition");
    let sim = run.metrics.end_time;
    crate::outln!(
        "bws {} ({} s simulated, plant step {} s, control {} Hz), {repeat} runs:",
        run.metrics.scenario,
        sim,
        cfg.control.plant_step,
        cfg.control.rate
    );
    let line = |name: &str, times: &mut Vec<f64>| -> anyhow::Result<f64> {
        times.sort_by(f64::total_cmp);
        let (min, median) = (times[0], times[times.len() / 2]);
        crate::outln!(
            "  {name}: min {:.2} ms, median {:.2} ms per evaluation; simulated/wall time {:.0}× \
             (min), {:.0}× (median)",
            min * 1e3,
            median * 1e3,
            sim / min,
            sim / median
        );
        Ok(median)
    };
    let s = line("scalar (--lanes 1)", &mut scalar)?;
    let b = line(&format!("batch (--lanes {lanes})"), &mut batch)?;
    crate::outln!("  batch speed-up per evaluation {:.2}× (median)", s / b);
    crate::outln!("  status {:?}", run.metrics.status);
    mixed_batch(&cfg, lanes)?;
    Ok(0)
}

/// The mixed batch of `bench bws`: 64 runs of walk, squat and step (their presets' durations,
/// a spread of desired forces; some halted by an e-stop) streamed through `lanes` lanes, against
/// the same runs one by one: time per evaluation and the lane utilisation (lane-steps doing
/// work / lane-steps run).
fn mixed_batch(cfg: &crate::bws::BwsConfig, lanes: usize) -> anyhow::Result<()> {
    use crate::bws::ScenarioKind;
    let cfgs: Vec<crate::bws::BwsConfig> = (0..64)
        .map(|k| {
            let mut c = cfg.clone();
            c.apply_scenario([ScenarioKind::Walk, ScenarioKind::Squat, ScenarioKind::Step][k % 3]);
            c.desired_force *= 0.8 + 0.4 * ((k as f64 * 0.618_033_988_75) % 1.0);
            if k % 8 == 3 {
                // a tight force band with the halt on: an e-stop ends the run early
                c.safety.halt = true;
                c.safety.force_band = 2.0;
            }
            c
        })
        .collect();
    let refs: Vec<&crate::bws::BwsConfig> = cfgs.iter().collect();
    let t0 = Instant::now();
    let scalar_runs: Vec<_> = cfgs.iter().map(|c| simulate_bws(c, false)).collect();
    let scalar = t0.elapsed().as_secs_f64() / 64.0;
    let before = crate::core::stream::utilisation();
    let t0 = Instant::now();
    let runs = crate::bws::simulate_batch(&refs, lanes);
    let batch = t0.elapsed().as_secs_f64() / 64.0;
    let after = crate::core::stream::utilisation();
    let same = runs
        .iter()
        .zip(&scalar_runs)
        .all(|(b, s)| matches!((b, s), (Ok(b), Ok(s)) if b.metrics == s.metrics));
    let (run, busy) = (after.0 - before.0, after.1 - before.1);
    crate::outln!(
        "bws mixed batch (64 runs of walk, squat and step) at {lanes} lanes: scalar {:.2} ms, \
         batch {:.2} ms per evaluation; scalar / batch {:.2}; lane utilisation {:.3}{}",
        scalar * 1e3,
        batch * 1e3,
        scalar / batch,
        busy as f64 / run.max(1) as f64,
        if same {
            ""
        } else {
            " (A LANE DIFFERS FROM ITS SCALAR RUN)"
        }
    );
    Ok(())
}
