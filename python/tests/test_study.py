"""`Study.run` is `rehabtune study` (the same tables); Ctrl-C stops it with nothing
half-written and resume finishes it; a Study pickles."""

from __future__ import annotations

import json
import os
import pickle
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import rehabtune
from conftest import STUDIES, cli, same

GRID = """\
system = "synthetic"
seed = 1
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
points = 6
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
points = 5
[[parameter]]
key = "gait.period.n_win"
kind = "integer"
lower = 1
upper = 150
values = [2, 4, 120]
[[objective]]
name = "f"
[[objective.term]]
metric = "f"
[solver]
name = "grid"
"""


def without_wall_time(t: pa.Table) -> pa.Table:
    return t.drop_columns([c for c in t.column_names if "wall_time" in c])


def same_table(t: rehabtune.Table, f: pa.Table) -> None:
    """The returned table is the Parquet file's: the same columns, values (null = NaN)."""
    f = without_wall_time(f)
    assert [c for c in t.columns if "wall_time" not in c] == f.column_names
    for name in f.column_names:
        col = f[name]
        if pa.types.is_floating(col.type):
            np.testing.assert_array_equal(col.to_numpy(zero_copy_only=False), t[name])
        else:
            assert col.to_pylist() == t[name].tolist(), name


def test_run_equals_cli_study(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text(GRID)
    study = rehabtune.Study.from_file(path)
    seen = []
    r = study.run(tmp_path / "py", threads=2, plots=False, progress=lambda *a: seen.append(a))
    cli("study", str(path), "--out", str(tmp_path / "cli"), "--quiet", "--no-plots")
    mine = pq.read_table(tmp_path / "py" / "evaluations.parquet")
    theirs = pq.read_table(tmp_path / "cli" / "evaluations.parquet")
    assert without_wall_time(mine).equals(without_wall_time(theirs))
    assert mine.num_rows == 90 == r.evaluations.num_rows
    # The returned table is the file's.
    same_table(r.evaluations, mine)
    # n_win = 120 panics in the synthetic model: a failed evaluation, not a failed study.
    assert "failed" in set(r.evaluations["status"].tolist())
    summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert r.stop_reason == summary["stop_reason"] == "completed"
    assert r.best["id"] == summary["best"]["id"]
    assert r.best["objective"] == summary["best"]["objectives"]["f"]
    assert seen and seen[-1][0] == 90


def test_interrupt_then_resume(tmp_path):
    # 512 gait runs, a swarm generation per batch: Ctrl-C after a moment stops it at a batch's end.
    study = rehabtune.Study.from_file(STUDIES / "gait_period.toml")
    out = tmp_path / "period"
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        study.run(out, threads=2, plots=False, sensitivity=False, progress=False)
    print(f"KeyboardInterrupt {time.monotonic() - t0 - 0.5:.2f} s after SIGINT")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] == "interrupted"
    done = pq.read_table(out / "evaluations.parquet").num_rows
    assert 0 < done < 512
    r = study.run(out, threads=2, resume=True, plots=False, sensitivity=False, progress=False)
    assert r.evaluations.num_rows == 512
    cli("study", str(STUDIES / "gait_period.toml"), "--out", str(tmp_path / "cli"), "--quiet",
        "--no-plots", "--no-sensitivity")
    theirs = pq.read_table(tmp_path / "cli" / "evaluations.parquet")
    same_table(r.evaluations, theirs)
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert r.stop_reason == cli_summary["stop_reason"] != "interrupted"
    mine = pq.read_table(out / "evaluations.parquet")
    assert without_wall_time(mine).equals(without_wall_time(theirs))


def test_interrupt_batch():
    study = rehabtune.Study.from_file(STUDIES / "bws_force.toml")
    points = [{"bws.rope_force.k_p": 0.2 + i * 1e-3} for i in range(400)]
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        study.evaluate_batch(points, threads=2)
    print(f"KeyboardInterrupt {time.monotonic() - t0 - 0.5:.2f} s after SIGINT")
    # The package goes on.
    assert study.evaluate({})["status"] == "ok"


def _evaluate(study: rehabtune.Study, point: dict) -> dict:
    return study.evaluate(point)


def test_pickle_round_trip():
    study = rehabtune.Study.from_file(STUDIES / "bws_force.toml")
    back = pickle.loads(pickle.dumps(study))
    assert (back.text, back.hash, back.parameters) == (study.text, study.hash, study.parameters)
    point = {"bws.rope_force.lambda": 40.0, "bws.rope_force.k_i": 20.0}
    same(back.evaluate(point), study.evaluate(point))
    with ProcessPoolExecutor(max_workers=1) as pool:
        same(pool.submit(_evaluate, study, point).result(), study.evaluate(point))
