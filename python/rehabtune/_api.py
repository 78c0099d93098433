"""The Python API over the extension module: dicts of assignments instead of ``--set`` strings,
tables as :class:`~rehabtune.Table`, studies that pickle."""

from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _rehabtune
from ._table import Table

#: A point or a set of overrides: dotted configuration key -> value.
Assignments = Mapping[str, Any]
#: ``progress(done, total, best)``: evaluations done, planned (None if open-ended), best
#: first objective so far (None before the first).
ProgressCallback = Callable[[int, Optional[int], Optional[float]], Any]
PathLike = Union[str, "os.PathLike[str]"]


def _toml(value: Any) -> str:
    """A Python value as the TOML text of a ``--set`` value (floats exactly: ``repr``)."""
    if type(value) is float and value - value == 0.0:
        # The common case first (an optimiser's finite float): ``repr`` is exact.
        return repr(value)
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"cannot pass {type(value).__name__} {value!r} as a configuration value")


def _sets(assignments: Optional[Assignments]) -> list[str]:
    """``{"a.b": 1.5}`` -> ``["a.b=1.5"]``: the command line's ``--set`` assignments."""
    return [f"{k}={_toml(v)}" for k, v in (assignments or {}).items()]


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _preset(p: Union[str, int, None]) -> Optional[str]:
    return None if p is None else str(p)


def system_names() -> list[str]:
    """The systems: ``synthetic``, ``gait``, ``bws``, ``full``."""
    return _rehabtune.system_names()


def config(
    system: str,
    preset: Union[str, int, None] = None,
    set: Optional[Assignments] = None,
    config_file: Optional[PathLike] = None,
) -> dict:
    """The configuration tree of ``system`` (``"gait"``, ``"bws"``, ``"full"``) from its
    ``preset`` (a gait condition 1, 2, 3; a BWS scenario ``"step"``, ``"squat"``, ``"walk"``),
    ``config_file`` and the ``set`` overrides (dotted key -> value), layered in that order as
    ``rehabtune eval --system`` layers them, as nested dicts of the sections the system reads.
    Units are SI (s, m, kg, N, rad) as in ``rehabtune config``.

    Raises :class:`RefusedError` (a ``ValueError``) with the command line's message, naming the
    key and the allowed range, for an unknown or unread key or a value out of range.
    """
    return _rehabtune.config(system, _preset(preset), _sets(set), _path(config_file))


@dataclass
class Run:
    """One simulation: its ``metrics`` (the run's ``metrics.json``: floats, lists per cycle,
    nested dicts; times in s, forces in N, lengths in m, angles in rad unless named ``_deg``)
    and its ``tables`` (name -> :class:`Table`)."""

    system: str
    metrics: dict
    tables: dict = field(default_factory=dict)

    @property
    def status(self) -> str:
        """``"ok"``, or how the run ended (``"diverged"``, …)."""
        return str(self.metrics.get("status", "ok"))

    def __getattr__(self, name: str) -> Table:
        tables = self.__dict__.get("tables", {})
        if name in tables:
            return tables[name]
        raise AttributeError(name)


def simulate(
    system: str,
    preset: Union[str, int, None] = None,
    set: Optional[Assignments] = None,
    config_file: Optional[PathLike] = None,
    record: bool = True,
) -> Run:
    """Run ``system`` once (``rehabtune simulate``), the configuration as in :func:`config`.

    The tables: gait ``timeseries`` (t in s, phi in rad, omega in rad/s, joint angles q in rad,
    torques tau in N m; with ``record``) and ``cycles`` (per cycle k: RRMSE of window k,
    period in s); bws ``timeseries`` (with ``record``: forces in N, positions in m, the rope
    angle theta in rad); full ``timeseries``, ``gait_timeseries``, ``gait_cycles`` and
    ``bws_timeseries``. ``run.timeseries`` is ``run.tables["timeseries"]``. The GIL is released
    while it runs.
    """
    metrics, tables = _rehabtune.simulate(
        system, _preset(preset), _sets(set), _path(config_file), record
    )
    return Run(system, metrics, {k: Table(v) for k, v in tables.items()})


def simulate_batch(
    system: str,
    points: Sequence[Assignments],
    preset: Union[str, int, None] = None,
    config_file: Optional[PathLike] = None,
    threads: Optional[int] = None,
    lanes: Optional[int] = None,
) -> list[dict]:
    """Run many configurations of ``system`` (each a dict of overrides over one ``preset`` and
    ``config_file``) in SIMD lanes (``lanes`` 1, 2, 4 or 8; default the CPU's) over ``threads``
    worker threads (default all cores), the GIL released: their metrics, in order, each bit for
    bit what :func:`simulate` gives. A run that failed is ``{"status": "failed", "message":
    …}``. Ctrl-C stops the batch within about a second (``KeyboardInterrupt``).
    """
    return _rehabtune.simulate_batch(
        system, [_sets(p) for p in points], _preset(preset), _path(config_file), threads, lanes
    )


def _progress_printer(progress: Union[bool, ProgressCallback, None]) -> Optional[ProgressCallback]:
    """``True``: a progress line (tqdm's bar where tqdm is installed, in a notebook too)."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    try:
        from tqdm.auto import tqdm  # type: ignore[import-not-found]
    except ImportError:
        tqdm = None
    if tqdm is not None:
        bar: Any = None

        def show(done: int, total: Optional[int], best: Optional[float]) -> None:
            nonlocal bar
            if bar is None:
                bar = tqdm(total=total, unit="eval")
            bar.n = done
            if best is not None:
                bar.set_postfix(best=f"{best:.6g}", refresh=False)
            bar.refresh()
            if total is not None and done >= total:
                bar.close()

        return show

    def line(done: int, total: Optional[int], best: Optional[float]) -> None:
        of = f"/{total}" if total else ""
        b = "-" if best is None else f"{best:.6g}"
        print(f"\revaluations {done}{of}  best {b}", end="", file=sys.stdout, flush=True)
        if total is not None and done >= total:
            print(file=sys.stdout, flush=True)

    return line


@dataclass
class StudyResult:
    """A study run into a folder: ``out`` (the folder), ``stop_reason`` (``"completed"``,
    ``"max_evaluations"``, ``"target"``, ``"wall_clock"``), ``best`` (the best evaluation:
    ``id``, ``phase``, ``status``, ``objective``, ``objectives``, ``parameters``, ``metrics``,
    ``wall_time`` in s; None without a feasible one) and ``evaluations`` (the
    ``evaluations.parquet`` table)."""

    out: str
    stop_reason: str
    best: Optional[dict]
    evaluations: Table


class Study:
    """A tuning study (a study TOML file: system, preset, parameters, objectives, constraints,
    population, solver, budget, seed), validated as ``rehabtune study`` validates it.

    ``Study.from_file(path)`` or ``Study.from_toml(text, path=…)``; relative files the study
    names are read from the current folder, as on the command line. A ``Study`` pickles (its
    text and path), so ``multiprocessing``, ``concurrent.futures`` and Ray can ship it.
    Refused input raises :class:`RefusedError` with the command line's message.
    """

    def __init__(self, text: str, path: PathLike = "study.toml"):
        self._path = os.fspath(path)
        self._inner = _rehabtune.Study(text, self._path)
        self._space: Optional[dict] = None

    @classmethod
    def from_file(cls, path: PathLike) -> "Study":
        """Read and validate a study file."""
        with open(path, encoding="utf-8") as f:
            return cls(f.read(), path)

    @classmethod
    def from_toml(cls, text: str, path: PathLike = "study.toml") -> "Study":
        """Validate a study given as TOML text (``path`` names it in messages)."""
        return cls(text, path)

    def __reduce__(self) -> tuple:
        return (Study, (self.text, os.path.abspath(self._path)))

    def __repr__(self) -> str:
        return f"Study({self._path!r}, system={self.system!r}, parameters={self.parameters})"

    @property
    def text(self) -> str:
        """The study file's text."""
        return self._inner.text

    @property
    def path(self) -> str:
        """The study file's path as given."""
        return self._path

    @property
    def system(self) -> str:
        """The system the study tunes."""
        return self._inner.system

    @property
    def hash(self) -> str:
        """The text's FNV-1a hash (hex), as the study log records it."""
        return self._inner.hash

    @property
    def space(self) -> dict:
        """The search space as ``rehabtune eval --space`` prints it: ``parameters`` (key,
        lower, upper, scale, kind, start?, values?), ``objectives`` (name, direction) and
        ``penalty`` (the objective of a failed, diverged or infeasible evaluation)."""
        if self._space is None:
            self._space = self._inner.space()
        return self._space

    @property
    def parameters(self) -> list[str]:
        """The parameter keys, in study order (the columns of a point array)."""
        return [p["key"] for p in self.space["parameters"]]

    @property
    def objectives(self) -> list[str]:
        """The objective names (one, or two for a Pareto front); all are minimised."""
        return [o["name"] for o in self.space["objectives"]]

    def distributions(self) -> dict:
        """The search space as ``optuna.distributions`` (key -> Float- or IntDistribution,
        ``log`` for a log-scaled parameter). Needs optuna."""
        from .optuna import distributions

        return distributions(self)

    def evaluate(
        self, point: Optional[Assignments] = None, threads: int = 1, lanes: Optional[int] = None
    ) -> dict:
        """Evaluate one point (study parameter -> value; other keys the system reads set the
        study's base; unassigned parameters at their start): the dict ``rehabtune eval --study
        FILE --set key=value …`` prints, bit for bit — ``status`` (``"ok"``, ``"infeasible"``,
        ``"diverged"``, ``"failed"``), ``message``, ``objective`` (the first), ``objectives``,
        ``parameters`` (the values that ran: an integer parameter rounded), ``given``,
        ``metrics`` (averaged over the population's patients), ``threads``, ``wall_time`` (s).
        A value outside the study's bounds raises :class:`RefusedError`."""
        return self._inner.evaluate(_sets(point), threads, lanes)

    def _points(self, points: Union[Sequence[Assignments], np.ndarray]) -> list[list[str]]:
        if isinstance(points, np.ndarray):
            arr = np.asarray(points, dtype=np.float64)
            if arr.ndim != 2 or arr.shape[1] != len(self.parameters):
                raise _rehabtune.RefusedError(
                    f"points: an array of shape (n, {len(self.parameters)}) (rows = points, "
                    f"columns = {', '.join(self.parameters)}), not {arr.shape}"
                )
            keys = self.parameters
            return [[f"{k}={_toml(float(v))}" for k, v in zip(keys, row)] for row in arr]
        return [_sets(p) for p in points]

    def evaluate_batch(
        self,
        points: Union[Sequence[Assignments], np.ndarray],
        threads: Optional[int] = None,
        lanes: Optional[int] = None,
        progress: Union[bool, ProgressCallback, None] = None,
    ) -> list[dict]:
        """Evaluate many points — dicts as for :meth:`evaluate`, or an array whose rows are
        points and columns the :attr:`parameters` — in SIMD lanes (``lanes`` 1, 2, 4 or 8) over
        ``threads`` worker threads (default all cores), the GIL released: one dict per point,
        in order, each bit for bit what :meth:`evaluate` gives. ``progress``: True for a
        progress line, or a callback ``(done, total, best)``. Ctrl-C stops it within about a
        second (``KeyboardInterrupt``)."""
        return self._inner.evaluate_batch(
            self._points(points), threads, lanes, _progress_printer(progress)
        )

    def run(
        self,
        out: PathLike,
        threads: Optional[int] = None,
        lanes: Optional[int] = None,
        resume: bool = False,
        shard: Optional[str] = None,
        polish: Optional[int] = None,
        plots: bool = True,
        sensitivity: bool = True,
        progress: Union[bool, ProgressCallback, None] = True,
    ) -> StudyResult:
        """Run the whole study into the folder ``out``, as ``rehabtune study FILE --out OUT``
        does with the same options (``shard="K/N"``, ``polish=N``; ``plots=False`` is
        ``--no-plots``, ``sensitivity=False`` ``--no-sensitivity``): the same log, tables,
        figures and report page, bit for bit. Returns its :class:`StudyResult`. ``progress``:
        True for a progress bar (tqdm's, if installed), or a callback ``(done, total, best)``.

        Ctrl-C stops it within about a batch: nothing is half-written — the log and the tables
        are written with ``stop_reason = "interrupted"``, ``resume=True`` continues it — and
        ``KeyboardInterrupt`` is raised."""
        r = self._inner.run(
            os.fspath(out),
            threads,
            lanes,
            resume,
            shard,
            polish,
            plots,
            sensitivity,
            _progress_printer(progress),
        )
        return StudyResult(
            out=os.fspath(r["out"]),
            stop_reason=r["stop_reason"],
            best=r["best"],
            evaluations=Table(r["evaluations"]),
        )

