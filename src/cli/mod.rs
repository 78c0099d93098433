//! The `rehabtune` command line. Exit status: 0 success, 1 a run failed, 2 bad input, 141 stdout
//! closed by its reader ([`crate::output::console`]).

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::config::{ConfigError, Layers, Origin};
use crate::tune::preset::{BwsPreset, GaitPreset};
use crate::Config;

pub mod bws;
pub mod check;
pub mod eval;
pub mod full;
pub mod gait;
pub mod merge;
pub mod out_kind;
pub mod plot;
pub mod race;
pub mod report;
pub mod reproduce;
pub mod study;
pub mod study_checks;
pub mod study_end;

/// Simulate and tune a gait-adaptation exoskeleton and an active body-weight support.
#[derive(Debug, Parser)]
#[command(name = "rehabtune", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the complete default configuration of a system as TOML.
    Config {
        /// `gait`, `bws`, `full` or `all`.
        system: ConfigSystem,
    },
    /// Run a tuning study (a TOML file in `studies/`).
    Study(study::StudyArgs),
    /// Race solvers on a study: each solver and seed at the same evaluation budget, compared.
    Race(race::RaceArgs),
    /// Join the shards of a study into one result.
    Merge(merge::MergeArgs),
    /// Run one evaluation and print its metrics (and objective) as JSON.
    Eval(eval::EvalArgs),
    /// Re-evaluate stored best gains; exit 0 only if within their tolerance.
    Check(check::CheckArgs),
    /// Run every experiment of both papers and check the claims of docs/model.md §4.
    Reproduce(reproduce::ReproduceArgs),
    /// Simulate one system and write its tables and metrics.
    #[command(subcommand)]
    Simulate(SimulateCommand),
    /// Redraw every figure of a run or study folder (or a folder of them) from its tables.
    Plot(plot::PlotArgs),
    /// Write `report.html` for a study, `reproduce` folder or run (or every one below a folder).
    Report(report::ReportArgs),
    /// Time the simulations (release build, one core); without a target, every system.
    Bench {
        #[command(subcommand)]
        target: Option<BenchTarget>,
    },
}

/// The systems `simulate` can run.
#[derive(Debug, Subcommand)]
pub enum SimulateCommand {
    /// Gait-trajectory adaptation \[G\].
    Gait(gait::GaitArgs),
    /// Active body-weight support \[B\].
    Bws(bws::BwsArgs),
    /// The full system: the adapted gait \[G\] driving the body-weight support \[B\].
    Full(full::FullArgs),
}

/// The systems `bench` can time.
#[derive(Debug, Subcommand)]
pub enum BenchTarget {
    /// The gait conditions.
    Gait {
        /// Repetitions per benchmark.
        #[arg(long, alias = "repeat", default_value_t = 20)]
        repeats: usize,
        /// Lane width of the batch figure, 1, 2, 4 or 8 (default: the CPU's, 8 with AVX-512,
        /// 4 with AVX2).
        #[arg(long, value_name = "N")]
        lanes: Option<usize>,
    },
    /// The BWS walking scenario (25 s simulated).
    Bws(bws::BenchArgs),
    /// The coupled condition-3 run against the sum of the gait-only and BWS-only runs.
    Full(full::BenchArgs),
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ConfigSystem {
    Gait,
    Bws,
    /// The gait → BWS coupling (`full.*`).
    Full,
    All,
}

/// `--condition 1|2|3`: the gait's presets.
impl ValueEnum for GaitPreset {
    fn value_variants<'a>() -> &'a [Self] {
        &GaitPreset::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(["1", "2", "3"][usize::from(self.number() - 1)]).help(self.help()))
    }
}

/// `--scenario step|squat|walk`: the BWS presets.
impl ValueEnum for BwsPreset {
    fn value_variants<'a>() -> &'a [Self] {
        &BwsPreset::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()).help(self.help()))
    }
}

/// `--config FILE` and repeated `--set key=value`, applied in that order over a preset.
#[derive(Debug, Clone, Default, Args)]
pub struct ConfigArgs {
    /// TOML file overriding the defaults (keys as printed by `rehabtune config`).
    #[arg(long = "config", value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one value, e.g. `--set gait.period.n_win=32` (repeatable, applied last).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl ConfigArgs {
    /// Layer the file and the assignments over `base` and validate.
    pub fn build(&self, base: &Config, origin: Origin) -> Result<Config, ConfigError> {
        let mut layers = Layers::new(base, origin);
        if let Some(path) = &self.config {
            layers.file(path)?;
        }
        for a in &self.set {
            layers.set(a)?;
        }
        layers.build()
    }
}

/// Run the command line; returns the exit status.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e)
            if e.downcast_ref::<crate::output::console::ClosedStdout>()
                .is_some() =>
        {
            crate::output::console::CLOSED_STDOUT_STATUS
        }
        Err(e) => {
            let code = if e.downcast_ref::<ConfigError>().is_some()
                || e.downcast_ref::<crate::tune::StudyError>().is_some()
                || e.downcast_ref::<study::UsageError>().is_some()
                || e.downcast_ref::<crate::bws::CsvError>().is_some()
                || e.downcast_ref::<crate::tune::log::LogMismatch>().is_some()
            {
                2
            } else {
                1
            };
            eprintln!("error: {e:#}");
            code
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<i32> {
    match cli.command {
        Command::Config { system } => {
            crate::out!("{}", config_toml(system));
            Ok(0)
        }
        Command::Study(a) => study::run(a),
        Command::Race(a) => race::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Check(a) => check::run(a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Simulate(SimulateCommand::Gait(a)) => gait::simulate(&a),
        Command::Plot(a) => plot::plot(&a),
        Command::Report(a) => report::run(&a),
        Command::Simulate(SimulateCommand::Bws(a)) => bws::simulate(&a),
        Command::Simulate(SimulateCommand::Full(a)) => full::simulate(&a),
        Command::Bench { target } => match target {
            Some(BenchTarget::Gait { repeats, lanes }) => gait::bench(repeats, lanes).map(|()| 0),
            Some(BenchTarget::Bws(args)) => bws::bench(&args),
            Some(BenchTarget::Full(args)) => full::bench(&args),
            None => {
                gait::bench(20, None)?;
                bws::bench(&bws::BenchArgs {
                    repeat: 10,
                    lanes: None,
                    config: ConfigArgs::default(),
                })?;
                full::bench(&full::BenchArgs {
                    repeat: 5,
                    lanes: None,
                    config: ConfigArgs::default(),
                })
            }
        },
    }
}

fn config_toml(system: ConfigSystem) -> String {
    #[derive(serde::Serialize)]
    struct Only<'a, T> {
        #[serde(skip_serializing_if = "Option::is_none")]
        gait: Option<&'a T>,
        #[serde(skip_serializing_if = "Option::is_none")]
        bws: Option<&'a crate::bws::BwsConfig>,
        #[serde(skip_serializing_if = "Option::is_none")]
        full: Option<&'a crate::full::FullConfig>,
    }
    let c = Config::default();
    let only = match system {
        ConfigSystem::Gait => Only {
            gait: Some(&c.gait),
            bws: None,
            full: None,
        },
        ConfigSystem::Bws => Only {
            gait: None,
            bws: Some(&c.bws),
            full: None,
        },
        ConfigSystem::Full => Only {
            gait: None,
            bws: None,
            full: Some(&c.full),
        },
        ConfigSystem::All => Only {
            gait: Some(&c.gait),
            bws: Some(&c.bws),
            full: Some(&c.full),
        },
    };
    toml::to_string(&only).expect("configuration serialises")
}

/// Print min and median wall time and the simulated-time-per-wall-time ratio.
pub fn report_bench(name: &str, simulated: f64, times: &mut [f64]) -> anyhow::Result<f64> {
    times.sort_by(f64::total_cmp);
    let min = times[0];
    let median = times[times.len() / 2];
    crate::outln!(
        "{name}: min {:.2} ms, median {:.2} ms over {} runs; {:.0}x real time (median)",
        min * 1e3,
        median * 1e3,
        times.len(),
        simulated / median
    );
    Ok(median)
}
