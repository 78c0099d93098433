"""Optuna in process: 50 trials whose best re-evaluates to the same value; the batched
ask-and-tell loop; a "capped" evaluation told as a pruned trial."""

from __future__ import annotations

import optuna
import pytest

import rehabtune
import rehabtune.optuna as rto
from conftest import STUDIES

optuna.logging.set_verbosity(optuna.logging.WARNING)


@pytest.fixture(scope="module")
def study() -> rehabtune.Study:
    return rehabtune.Study.from_file(STUDIES / "bws_force.toml")


def test_distributions(study):
    d = study.distributions()
    assert list(d) == study.parameters
    assert isinstance(d["bws.rope_force.phi"], optuna.distributions.FloatDistribution)
    assert d["bws.rope_force.phi"].log and not d["bws.rope_force.k_r"].log
    period = rehabtune.Study.from_file(STUDIES / "gait_period.toml").distributions()
    assert period["gait.period.n_win"] == optuna.distributions.IntDistribution(1, 64)


def test_fifty_trials_best_reevaluates(study):
    search = optuna.create_study(sampler=optuna.samplers.TPESampler(seed=0))
    search.enqueue_trial(rto.start_point(study))
    search.optimize(rto.objective(study), n_trials=50)
    assert len(search.trials) == 50
    assert search.trials[0].params == rto.start_point(study)
    best = search.best_trial
    assert best.user_attrs["status"] == "ok"
    assert study.evaluate(best.params)["objective"] == best.value
    # Not the penalty: the search found a feasible point.
    assert best.value < study.space["penalty"]


def test_batched_loop(study):
    search = optuna.create_study(sampler=optuna.samplers.TPESampler(seed=1))
    told = rto.optimize_batched(search, study, n_trials=20, batch=8, threads=2)
    assert len(told) == len(search.trials) == 20
    states = {t.state for t in search.trials}
    assert states == {optuna.trial.TrialState.COMPLETE}
    best = search.best_trial
    assert study.evaluate(best.params)["objective"] == best.value


class Capping:
    """A study whose evaluations past the first report `capped` (as exact capping will)."""

    def __init__(self, study):
        self.study = study

    def __getattr__(self, name):
        return getattr(self.study, name)

    def evaluate_batch(self, points, **kw):
        out = self.study.evaluate_batch(points, **kw)
        for r in out[1:]:
            r.update(status="capped", lower_bound=r["objective"])
        return out

    def evaluate(self, point, **kw):
        r = self.study.evaluate(point, **kw)
        r.update(status="capped", lower_bound=r["objective"])
        return r


def test_capped_is_pruned(study):
    search = optuna.create_study()
    told = rto.optimize_batched(search, Capping(study), n_trials=4, batch=4)
    assert [t.state for t in told] == [optuna.trial.TrialState.COMPLETE] + [
        optuna.trial.TrialState.PRUNED
    ] * 3
    assert told[1].user_attrs["lower_bound"] > 0
    search.optimize(rto.objective(Capping(study)), n_trials=1)
    assert search.trials[-1].state == optuna.trial.TrialState.PRUNED
