"""Benchmarks of the Python package against the command line (issue 25's targets; one run,
figures as medians, with the load average). Run from the repository root after
`cargo build --release` and `pip install ./python`:

    python python/bench.py [--trials 200] [--points 64]

1. the overhead of `Study.evaluate` beyond the evaluation itself (its `wall_time`), on
   bws_force and on the synthetic system (target <= 0.2 ms);
2. 64 bws_force points: `evaluate_batch` at 2 threads vs 64 `rehabtune eval` processes, one at a
   time and two at a time (target >= 4x);
3. the README's Optuna example (TPE, seed 0, bws_force) one trial at a time in process vs the
   `eval` route: the same trials and best (and the times);
4. the batched ask-and-tell loop (8 trials per batch, 2 threads) vs the `eval` route (target
   >= 3x less wall time).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import sys

import numpy as np
import optuna

# The installed package, not the source folder beside this script.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import rehabtune  # noqa: E402
import rehabtune.optuna as rto  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
BIN = REPO / "target" / "release" / "rehabtune"
STUDY = "studies/bws_force.toml"
SYNTHETIC = """\
system = "synthetic"
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
[[objective]]
name = "f"
[[objective.term]]
metric = "f"
[solver]
name = "random"
samples = 10
"""


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def eval_process(point: dict) -> dict:
    args = [str(BIN), "eval", "--study", STUDY]
    for k, v in point.items():
        args += ["--set", f"{k}={v!r}"]
    run = subprocess.run(args, check=True, capture_output=True, text=True)
    return json.loads(run.stdout)


def points(study: rehabtune.Study, n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        p = {}
        for q in study.space["parameters"]:
            lo, hi, u = q["lower"], q["upper"], rng.random()
            p[q["key"]] = lo * (hi / lo) ** u if q["scale"] == "log" else lo + (hi - lo) * u
        out.append(p)
    return out


def overhead(study: rehabtune.Study, pts: list[dict], repeat: int) -> tuple[float, float]:
    """Median wall time of `evaluate` and median overhead beyond its `wall_time`, ms."""
    walls, over = [], []
    for _ in range(repeat):
        for p in pts:
            t0 = time.perf_counter()
            r = study.evaluate(p)
            w = time.perf_counter() - t0
            walls.append(w)
            over.append(w - r["wall_time"])
    return statistics.median(walls) * 1e3, statistics.median(over) * 1e3


def suggest(trial: optuna.Trial, space: dict) -> dict:
    point = {}
    for p in space["parameters"]:
        log = p["scale"] == "log"
        if p["kind"] == "integer":
            point[p["key"]] = trial.suggest_int(p["key"], p["lower"], p["upper"], log=log)
        else:
            point[p["key"]] = trial.suggest_float(p["key"], p["lower"], p["upper"], log=log)
    return point


def readme_search(objective, space: dict, trials: int, n_jobs: int = 1) -> tuple[optuna.Study, float]:
    search = optuna.create_study(
        direction=space["objectives"][0]["direction"], sampler=optuna.samplers.TPESampler(seed=0)
    )
    search.enqueue_trial({p["key"]: p["start"] for p in space["parameters"] if "start" in p})
    t0 = time.perf_counter()
    search.optimize(objective, n_trials=trials, n_jobs=n_jobs)
    return search, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--points", type=int, default=64)
    a = ap.parse_args()
    os.chdir(REPO)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = rehabtune.Study.from_file(STUDY)
    space = study.space
    print(f"rehabtune {rehabtune.__version__}, {rehabtune.lane_width} SIMD lanes; {load()}")

    # 1. Overhead of evaluate.
    pts = points(study, 8, seed=1)
    study.evaluate(pts[0])
    wall, over = overhead(study, pts, repeat=3)
    syn = rehabtune.Study.from_toml(SYNTHETIC, "synthetic.toml")
    syn_pts = [{"gait.waveform.gains.hip.k_s": 0.2 + i / 100} for i in range(50)]
    syn_wall, syn_over = overhead(syn, syn_pts, repeat=4)
    print(f"1. evaluate overhead beyond the evaluation: bws_force {over:.3f} ms (evaluate "
          f"{wall:.1f} ms); synthetic {syn_over:.3f} ms (evaluate {syn_wall:.3f} ms) "
          f"[target <= 0.2 ms]; {load()}")

    # 2. 64 points: evaluate_batch at 2 threads vs 64 eval processes.
    pts = points(study, a.points, seed=2)
    t0 = time.perf_counter()
    batch = study.evaluate_batch(pts, threads=2)
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    seq = [eval_process(p) for p in pts]
    t_seq = time.perf_counter() - t0
    t0 = time.perf_counter()
    with ThreadPoolExecutor(2) as ex:
        par = list(ex.map(eval_process, pts))
    t_par = time.perf_counter() - t0
    same = all(x["objectives"] == y["objectives"] == z["objectives"] for x, y, z in zip(batch, seq, par))
    print(f"2. {a.points} bws_force points: evaluate_batch(threads=2) {t_batch:.2f} s; "
          f"{a.points} eval processes one at a time {t_seq:.2f} s ({t_seq / t_batch:.2f}x), "
          f"two at a time {t_par:.2f} s ({t_par / t_batch:.2f}x) [target >= 4x]; "
          f"same objectives: {same}; {load()}")

    # 3. The README's Optuna example, one trial at a time: eval route vs in process.
    def via_eval(trial):
        out = eval_process(suggest(trial, space))
        trial.set_user_attr("status", out["status"])
        return out["objective"]

    s_eval, t_eval = readme_search(via_eval, space, a.trials)
    s_proc, t_proc = readme_search(rto.objective(study), space, a.trials)
    same_trials = [t.params for t in s_eval.trials] == [t.params for t in s_proc.trials] and [
        t.value for t in s_eval.trials
    ] == [t.value for t in s_proc.trials]
    print(f"3. README Optuna example, {a.trials} trials (TPE seed 0, n_jobs=1): eval route "
          f"{t_eval:.1f} s, in process {t_proc:.1f} s ({t_eval / t_proc:.2f}x); same trials: "
          f"{same_trials}; best {s_eval.best_value!r} / {s_proc.best_value!r}; {load()}")
    s_eval2, t_eval2 = readme_search(via_eval, space, a.trials, n_jobs=2)
    print(f"   eval route as the README runs it (n_jobs=2): {t_eval2:.1f} s; {load()}")

    # 4. The batched ask-and-tell loop, 8 per batch, 2 threads.
    search = optuna.create_study(sampler=optuna.samplers.TPESampler(seed=0))
    search.enqueue_trial(rto.start_point(study))
    t0 = time.perf_counter()
    rto.optimize_batched(search, study, n_trials=a.trials, batch=8, threads=2)
    t_bat = time.perf_counter() - t0
    print(f"4. batched ask-and-tell (8 per batch, 2 threads), {a.trials} trials: {t_bat:.1f} s; "
          f"eval route n_jobs=1 {t_eval:.1f} s ({t_eval / t_bat:.2f}x), n_jobs=2 "
          f"{t_eval2:.1f} s ({t_eval2 / t_bat:.2f}x) [target >= 3x]; best {search.best_value!r}; "
          f"{load()}")


if __name__ == "__main__":
    main()
