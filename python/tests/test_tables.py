"""Runs and their tables: polars, pyarrow and pandas take them with the right rows and dtypes;
metrics are the command line's; a batch of runs is bit for bit one run each."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

import rehabtune
from conftest import cli


def check_frames(t: rehabtune.Table) -> None:
    n = t.num_rows
    assert n > 0
    frames = [pl.DataFrame(t), pa.table(t), pd.DataFrame(t)]
    assert [len(f) for f in frames] == [n, n, n]
    pdf, at, pdd = frames
    for name, col in t.items():
        if col.dtype == np.float64:
            assert pdf.schema[name] == pl.Float64
            assert at.schema.field(name).type == pa.float64()
            assert pdd[name].dtype == np.float64
        elif col.dtype == np.int64:
            assert pdf.schema[name] == pl.Int64
            assert at.schema.field(name).type == pa.int64()
            assert pdd[name].dtype == np.int64
        else:
            assert pdf.schema[name] == pl.String
            assert pa.types.is_string(at.schema.field(name).type)
    assert list(pdf.columns) == t.columns == at.column_names == list(pdd.columns)


def test_gait_condition3_matches_cli(tmp_path):
    run = rehabtune.simulate("gait", 3)
    assert run.status == "ok"
    check_frames(run.timeseries)
    check_frames(run.cycles)
    cli("simulate", "gait", "--condition", "3", "--out", str(tmp_path), "--no-plots")
    assert run.metrics == json.loads((tmp_path / "metrics.json").read_text())
    ts = pq.read_table(tmp_path / "timeseries.parquet")
    assert ts.num_rows == run.timeseries.num_rows
    assert ts.column_names == run.timeseries.columns
    np.testing.assert_array_equal(ts["q_hip"].to_numpy(), run.timeseries["q_hip"])
    cycles = pq.read_table(tmp_path / "cycles.parquet")
    assert cycles.column_names == run.cycles.columns
    assert cycles["cycle"].to_pylist() == run.cycles["cycle"].tolist()


def test_bws_walk_matches_cli(tmp_path):
    run = rehabtune.simulate("bws", "walk")
    check_frames(run.timeseries)
    cli("simulate", "bws", "--scenario", "walk", "--out", str(tmp_path), "--no-plots")
    assert run.metrics == json.loads((tmp_path / "metrics.json").read_text())
    ts = pq.read_table(tmp_path / "timeseries.parquet")
    assert ts.num_rows == run.timeseries.num_rows
    np.testing.assert_array_equal(ts["t"].to_numpy(), run.timeseries["t"])


def test_full_tables():
    run = rehabtune.simulate("full", 3, {"gait.duration": 6.0})
    assert set(run.tables) == {"timeseries", "gait_timeseries", "gait_cycles", "bws_timeseries"}
    for t in run.tables.values():
        check_frames(t)
    assert run.metrics["gait"]["rrmse_hip"]


def test_no_record_keeps_metrics():
    a = rehabtune.simulate("bws", "step", record=False)
    assert "timeseries" not in a.tables
    assert a.metrics == rehabtune.simulate("bws", "step").metrics


def test_simulate_batch_equals_one_by_one():
    points = [{"bws.rope_force.k_p": k} for k in (0.1, 0.2, 0.3, 0.5, 0.8)]
    batch = rehabtune.simulate_batch("bws", points, preset="walk", threads=2)
    for p, m in zip(points, batch):
        assert m == rehabtune.simulate("bws", "walk", p, record=False).metrics
    gait = [{"gait.period.k_p": k} for k in (1.0, 2.0, 3.0)]
    for p, m in zip(gait, rehabtune.simulate_batch("gait", gait, preset=2, lanes=2)):
        assert m == rehabtune.simulate("gait", 2, p, record=False).metrics
