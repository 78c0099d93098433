"""Optuna on a rehabtune study, in process: the search space as ``optuna.distributions``, an
objective for ``optuna.Study.optimize`` and a batched ask-and-tell loop (:func:`optimize_batched`)
that evaluates ``batch`` trials at a time in SIMD lanes over threads.

An evaluation whose ``status`` is ``"capped"`` (a run stopped early because it cannot beat the
best so far; its ``objective`` is then a lower bound, also in ``lower_bound`` where given) is
reported to Optuna as a pruned trial; every other status is a complete trial whose value is the
objective (the study's penalty for ``failed``, ``diverged`` and ``infeasible``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence, Union

if TYPE_CHECKING:
    import optuna as _optuna

    from ._api import Study

#: The evaluation status reported as a pruned trial.
CAPPED = "capped"


def distributions(study: "Study") -> dict:
    """The study's parameters as ``optuna.distributions``: key -> ``FloatDistribution`` or
    ``IntDistribution`` (an integer parameter from its first to its last integer), ``log`` for
    a log-scaled one, in study order."""
    import optuna

    out: dict = {}
    for p in study.space["parameters"]:
        log = p["scale"] == "log"
        if p["kind"] == "integer":
            out[p["key"]] = optuna.distributions.IntDistribution(p["lower"], p["upper"], log=log)
        else:
            out[p["key"]] = optuna.distributions.FloatDistribution(p["lower"], p["upper"], log=log)
    return out


def start_point(study: "Study") -> dict:
    """The parameters' ``start`` values (those the study gives), for ``enqueue_trial``."""
    return {p["key"]: p["start"] for p in study.space["parameters"] if "start" in p}


def _suggest(trial: "_optuna.Trial", study: "Study") -> dict:
    # The same calls as the command line's example in the README, so that a sampler draws the
    # same values whichever route evaluates them.
    point = {}
    for p in study.space["parameters"]:
        log = p["scale"] == "log"
        if p["kind"] == "integer":
            point[p["key"]] = trial.suggest_int(p["key"], p["lower"], p["upper"], log=log)
        else:
            point[p["key"]] = trial.suggest_float(p["key"], p["lower"], p["upper"], log=log)
    return point


def _values(study: "Study", r: dict) -> Union[float, list]:
    if len(study.objectives) == 1:
        return r["objective"]
    return [r["objectives"][name] for name in study.objectives]


def _attrs(trial: Any, r: dict) -> None:
    trial.set_user_attr("status", r["status"])
    if r.get("message"):
        trial.set_user_attr("message", r["message"])
    if r.get("lower_bound") is not None:
        trial.set_user_attr("lower_bound", r["lower_bound"])


def objective(study: "Study", threads: int = 1) -> Callable[["_optuna.Trial"], Any]:
    """An objective for ``optuna_study.optimize(objective(study), n_trials=…)``: suggests
    every parameter of ``study`` (as :func:`distributions` gives them), evaluates the point in
    process (:meth:`Study.evaluate`, bit for bit ``rehabtune eval``), records ``status`` (and
    ``message``) as user attributes and returns the objective (a list of both for a
    two-objective study). A ``"capped"`` evaluation raises ``optuna.TrialPruned``."""
    import optuna

    def run(trial: "_optuna.Trial") -> Any:
        r = study.evaluate(_suggest(trial, study), threads=threads)
        _attrs(trial, r)
        if r["status"] == CAPPED:
            raise optuna.TrialPruned(r.get("message") or "capped")
        return _values(study, r)

    return run


def optimize_batched(
    optuna_study: "_optuna.Study",
    study: "Study",
    n_trials: int,
    batch: int = 8,
    threads: Optional[int] = None,
    lanes: Optional[int] = None,
    callbacks: Sequence[Callable[["_optuna.Study", "_optuna.trial.FrozenTrial"], Any]] = (),
) -> list:
    """Ask-and-tell in batches: ask ``batch`` trials (the study's :func:`distributions`),
    evaluate their points in one :meth:`Study.evaluate_batch` (SIMD lanes over ``threads``),
    tell each its objective — or, for a ``"capped"`` evaluation, ``TrialState.PRUNED`` — until
    ``n_trials`` are told. ``callbacks(optuna_study, frozen_trial)`` are called after each
    tell. Returns the told trials, in order. Ctrl-C stops it within about a second; the trials
    asked and not yet told are told ``FAIL``."""
    import optuna

    dists = distributions(study)
    told: list = []
    while len(told) < n_trials:
        k = min(batch, n_trials - len(told))
        trials = [optuna_study.ask(dists) for _ in range(k)]
        try:
            results = study.evaluate_batch([t.params for t in trials], threads=threads, lanes=lanes)
        except BaseException:
            for t in trials:
                optuna_study.tell(t, state=optuna.trial.TrialState.FAIL)
            raise
        for t, r in zip(trials, results):
            _attrs(t, r)
            if r["status"] == CAPPED:
                frozen = optuna_study.tell(t, state=optuna.trial.TrialState.PRUNED)
            else:
                frozen = optuna_study.tell(t, _values(study, r))
            told.append(frozen)
            for cb in callbacks:
                cb(optuna_study, frozen)
    return told
