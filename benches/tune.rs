//! Benchmark of the tuning engine: a 1000-evaluation grid (10 × 10 × 10 over the hip k_s, k_v,
//! k_a) on condition 1 of \[G\] over 20 s simulated each, at 1 and 2 threads; prints evaluations
//! per second and the speed-up. Run: `cargo bench --bench tune` (release profile).
//! Options: `-- --points N` (per axis, default 10), `-- --threads A,B` (default 1,2).

use std::path::Path;
use std::time::Instant;

use rehabtune::tune::eval::Evaluator;
use rehabtune::tune::{solver, Study};

fn study(points: usize) -> String {
    let mut s =
        String::from("system = \"gait\"\npreset = 1\nseed = 0\n[config]\ngait.duration = 20.0\n");
    for g in ["k_s", "k_v", "k_a"] {
        s.push_str(&format!(
            "[[parameter]]\nkey = \"gait.waveform.gains.hip.{g}\"\nlower = 0.1\nupper = 1.0\npoints = {points}\n"
        ));
    }
    s.push_str("[[objective]]\nname = \"rrmse\"\n[[objective.term]]\nmetric = \"rrmse_hip\"\nreduce = \"mean\"\n[[objective.term]]\nmetric = \"rrmse_knee\"\nreduce = \"mean\"\n[solver]\nname = \"grid\"\nbatch = 64\n");
    s
}

/// CPU time (user + system) of this process so far, s (Linux; `None` elsewhere). Printed beside
/// each wall time so that a run on a shared machine shows it did not get its cores.
fn cpu_time() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let points: usize = opt("--points").map_or(10, |p| p.parse().expect("--points N"));
    let threads: Vec<usize> = opt("--threads").map_or(vec![1, 2], |t| {
        t.split(',')
            .map(|x| x.parse().expect("--threads A,B"))
            .collect()
    });
    let text = study(points);
    let study = Study::from_text(Path::new("bench.toml"), &text).expect("valid study");
    let mut rates = Vec::new();
    let mut results = Vec::new();
    for &n in &threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        let ev = Evaluator::unlogged(&study);
        let c0 = cpu_time();
        let t0 = Instant::now();
        pool.install(|| solver::run(&ev, None)).expect("study runs");
        let wall = t0.elapsed().as_secs_f64();
        let cpu = match (c0, cpu_time()) {
            (Some(a), Some(b)) => format!(", CPU {:.0}% of one core", 100.0 * (b - a) / wall),
            _ => String::new(),
        };
        let records = ev.finish();
        let rate = records.len() as f64 / wall;
        println!(
            "tune grid: {} evaluations of condition 1 (20 s simulated each), {n} thread(s): {wall:.3} s, {rate:.1} evaluations/s, {:.0}x real time{cpu}",
            records.len(),
            rate * 20.0
        );
        rates.push(rate);
        results.push(records);
    }
    for w in results.windows(2) {
        assert!(
            w[0].iter().zip(&w[1]).all(|(a, b)| a.same_result(b)),
            "results differ between thread counts"
        );
    }
    if rates.len() >= 2 {
        println!(
            "speed-up {} → {} threads: {:.2} (target >= 1.85); results identical",
            threads[0],
            threads[threads.len() - 1],
            rates[rates.len() - 1] / rates[0]
        );
    }
}
