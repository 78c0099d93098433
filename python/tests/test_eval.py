"""`Study.evaluate` is `rehabtune eval --study … --set …` bit for bit; `evaluate_batch` is
sequential `evaluate`; refusals carry the command line's message."""

from __future__ import annotations

import numpy as np
import pytest

import rehabtune
from conftest import STUDIES, cli, cli_eval, same

BWS = STUDIES / "bws_force.toml"
PERIOD = STUDIES / "gait_period.toml"


def random_points(study: rehabtune.Study, n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    pts = []
    for _ in range(n):
        p = {}
        for q in study.space["parameters"]:
            lo, hi = q["lower"], q["upper"]
            u = rng.random()
            v = lo * (hi / lo) ** u if q["scale"] == "log" else lo + (hi - lo) * u
            p[q["key"]] = v
        pts.append(p)
    return pts


def test_evaluate_equals_cli_eval():
    study = rehabtune.Study.from_file(BWS)
    for point in [{}] + random_points(study, 2, seed=1):
        mine = study.evaluate(point)
        same(mine, cli_eval(BWS, point))
        assert mine["status"] in ("ok", "infeasible", "diverged", "failed")
        assert set(mine["parameters"]) == set(study.parameters)


def test_integer_parameter_rounded_as_cli():
    study = rehabtune.Study.from_file(PERIOD)
    point = {"gait.period.n_win": 2.5, "gait.period.k_p": 3.0}
    mine = study.evaluate(point)
    assert mine["parameters"]["gait.period.n_win"] == 3
    same(mine, cli_eval(PERIOD, point))


def test_base_key_sets_the_base_as_cli():
    study = rehabtune.Study.from_file(PERIOD)
    point = {"gait.period.k_i": 0.7, "gait.duration": 12.0}
    mine = study.evaluate(point)
    same(mine, cli_eval(PERIOD, point))
    assert mine != study.evaluate({"gait.period.k_i": 0.7})


def test_batch_equals_sequential():
    study = rehabtune.Study.from_file(BWS)
    points = random_points(study, 6, seed=2)
    seq = [study.evaluate(p) for p in points]
    for threads, lanes in [(2, None), (1, 1)]:
        batch = study.evaluate_batch(points, threads=threads, lanes=lanes)
        assert len(batch) == len(points)
        for a, b in zip(batch, seq):
            a = dict(a, threads=1)
            same(a, b)
    # Rows of an array are points, columns the parameters in study order.
    arr = np.array([[p[k] for k in study.parameters] for p in points])
    for a, b in zip(study.evaluate_batch(arr, threads=2), seq):
        assert a["objectives"] == b["objectives"] and a["metrics"] == b["metrics"]


def test_batch_progress_callback():
    study = rehabtune.Study.from_file(PERIOD)
    seen = []
    out = study.evaluate_batch(
        [{"gait.period.k_p": 1.0 + i / 10} for i in range(8)],
        threads=2,
        progress=lambda done, total, best: seen.append((done, total)),
    )
    assert len(out) == 8
    assert seen and seen[-1] == (8, 8)


def _cli_error(*args: str) -> str:
    r = cli(*args, check=False)
    assert r.returncode == 2
    return r.stderr.strip().removeprefix("error: ")


def test_bad_key_raises_with_the_cli_message():
    study = rehabtune.Study.from_file(BWS)
    with pytest.raises(rehabtune.RefusedError) as e:
        study.evaluate({"gait.period.k_p": 1.0})
    assert isinstance(e.value, ValueError)
    assert "gait.period.k_p" in str(e.value)
    assert str(e.value) == _cli_error("eval", "--study", str(BWS), "--set", "gait.period.k_p=1.0")


def test_out_of_bounds_raises_with_the_cli_message():
    study = rehabtune.Study.from_file(BWS)
    with pytest.raises(rehabtune.RefusedError) as e:
        study.evaluate({"bws.rope_force.k_d": 0.5})
    assert "bws.rope_force.k_d" in str(e.value) and "allowed" in str(e.value)
    assert str(e.value) == _cli_error(
        "eval", "--study", str(BWS), "--set", "bws.rope_force.k_d=0.5"
    )


def test_config_refusals_name_the_key():
    with pytest.raises(ValueError) as e:
        rehabtune.config("gait", 1, {"gait.period.no_such_key": 1})
    assert "gait.period.no_such_key" in str(e.value)
    with pytest.raises(rehabtune.RefusedError) as e:
        rehabtune.config("gait", 1, {"gait.period.n_win": 0})
    assert str(e.value) == _cli_error(
        "eval", "--system", "gait", "--preset", "1", "--set", "gait.period.n_win=0"
    )
    c = rehabtune.config("gait", 2, {"gait.period.n_win": 32})
    assert c["gait"]["period"]["n_win"] == 32 and set(c) == {"gait"}


def test_bad_study_text_raises():
    with pytest.raises(rehabtune.RefusedError) as e:
        rehabtune.Study.from_toml('system = "nope"\n', path="mine.toml")
    assert "mine.toml" in str(e.value) and "system" in str(e.value)


def test_panic_becomes_an_exception():
    with pytest.raises(rehabtune.RustPanic, match="a test panic"):
        rehabtune._rehabtune.panic_for_test()
    # The interpreter and the package go on.
    assert rehabtune.config("bws", "walk")["bws"]
