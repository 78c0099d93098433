"""rehabtune in process: simulate the gait-trajectory adaptation [G], the active body-weight
support [B] and the two coupled, and tune their gains, from Python.

- :func:`config`, :func:`simulate`, :func:`simulate_batch`: one system's configuration (a
  preset, a file, ``set`` overrides), one run (metrics and :class:`Table` s), many runs in SIMD
  lanes over threads;
- :class:`Study`: a study file's search space, :meth:`Study.evaluate` (``rehabtune eval
  --study``), :meth:`Study.evaluate_batch`, :meth:`Study.run` (``rehabtune study``);
- :mod:`rehabtune.optuna`: an Optuna objective and a batched ask-and-tell loop.

Everything runs the command line's code, so results are bit for bit the same. Bad input raises
:class:`RefusedError` (a ``ValueError``) with the command line's message; a Rust panic raises
:class:`RustPanic` (a ``RuntimeError``).
"""

from ._rehabtune import RefusedError, RustPanic, __version__, lane_width
from ._table import Table
from ._api import (
    Run,
    Study,
    StudyResult,
    config,
    simulate,
    simulate_batch,
    system_names,
)

__all__ = [
    "RefusedError",
    "RustPanic",
    "Run",
    "Study",
    "StudyResult",
    "Table",
    "__version__",
    "config",
    "lane_width",
    "simulate",
    "simulate_batch",
    "system_names",
]
