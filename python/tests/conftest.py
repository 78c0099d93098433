"""Shared fixtures: the repository, the built command line (target/release/rehabtune, which the
tests compare with) and its `eval` as JSON."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("REHABTUNE_BIN", REPO / "target" / "release" / "rehabtune"))
STUDIES = REPO / "studies"


@pytest.fixture(autouse=True)
def _in_repo(monkeypatch):
    # Studies name their files relative to the repository, as on the command line.
    monkeypatch.chdir(REPO)


def cli(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run the command line."""
    assert BIN.exists(), f"{BIN} is not built: cargo build --release"
    return subprocess.run([str(BIN), *args], cwd=REPO, capture_output=True, text=True, check=check)


def cli_eval(study: Path, sets: dict) -> dict:
    """`rehabtune eval --study STUDY --set k=v …` as parsed JSON (values passed with repr)."""
    args = ["eval", "--study", str(study)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v!r}"]
    return json.loads(cli(*args).stdout)


def same(a: dict, b: dict) -> None:
    """Two evaluations equal but for their wall time (floats compared exactly)."""
    a = {k: v for k, v in a.items() if k != "wall_time"}
    b = {k: v for k, v in b.items() if k != "wall_time"}
    assert a == b
