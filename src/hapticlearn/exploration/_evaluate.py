"""Evaluate exploration policies on held-out objects: score against EPs/touches used, cost to reach a confidence.

:func:`evaluate_exploration` follows the evaluation spine: the task's (or a given) object-held-out protocol, the
straddling guard on every fold, a belief model fitted on the training objects of each fold only (its calibration on
inner object folds of those), every policy replayed on each held-out case, the chance and majority baselines scored
beside, and the same seed giving the same numbers. Scores pool the held-out cases of all folds (each object is held
out once) with a bootstrap CI over test objects. :class:`ExplorationClassifier` is the same thing as a scikit-learn
estimator, for :class:`~hapticlearn.evaluation.Evaluation`.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from ..evaluation import BASELINES, SCORERS, Task, TaskData, bootstrap_ci, check_split, get_task, take
from ..utils import logger, progress, run_record, to_jsonable, write_json
from ._belief import EPBeliefModel
from ._episodes import Episode, run_episode
from ._replay import ReplayEnv

__all__ = ["ExplorationClassifier", "ExplorationResults", "evaluate_exploration"]


def _case_seed(seed: int, fold: int, case: int) -> int:
    return int(np.random.SeedSequence([seed, zlib.crc32(b"explore"), fold, case]).generate_state(1)[0])


def _evidence(belief: EPBeliefModel, X) -> dict[str, np.ndarray]:
    """``belief.observe`` of every recording of every case: source -> ``(n_cases, n_recordings, L, K)``."""
    out = {}
    for source in belief.sources_:
        arr = np.asarray(X[source], dtype=float)
        arr = arr[:, None, :] if arr.ndim == 2 else arr
        flat = arr.reshape(-1, arr.shape[2])
        q = np.full((len(flat), belief.n_factors_, belief.n_values_), np.nan)
        present = ~np.isnan(flat).all(axis=1)
        if present.any():
            q[present] = belief.observe(source, flat[present])
        out[source] = q.reshape(arr.shape[0], arr.shape[1], belief.n_factors_, belief.n_values_)
    return out


@dataclass
class ExplorationResults:
    """Tidy results of :func:`evaluate_exploration`.

    ``curves``: one row per policy, budget (actions allowed, 0 = the prior's decision) and metric: the pooled
    score, its CI, the mean actions and cost actually used. ``final``: one row per policy and metric at the end of
    its episodes (its stopping rule or the full budget). ``baselines``: chance and majority per metric.
    ``episodes``: one row per policy and held-out case (actions taken, cost, whether it stopped on its own).
    """

    curves: pd.DataFrame
    final: pd.DataFrame
    baselines: pd.DataFrame
    episodes: pd.DataFrame
    record: dict[str, Any] = field(default_factory=dict)

    def score(self, policy: str, budget: int | None = None, metric: str | None = None) -> float:
        """One pooled score: a policy at a budget (``None``: at the end of its episodes)."""
        metric = metric or self.record["scoring"][0]
        table = self.final if budget is None else self.curves[self.curves["budget"] == budget]
        row = table[(table["policy"] == policy) & (table["metric"] == metric)]
        if row.empty:
            raise KeyError(f"no result for policy {policy!r}, budget {budget}, metric {metric!r}")
        return float(row["value"].iloc[0])

    def to_dict(self) -> dict[str, Any]:
        return {
            **self.record,
            "curves": self.curves.to_dict(orient="records"),
            "final": self.final.to_dict(orient="records"),
            "baselines": self.baselines.to_dict(orient="records"),
        }

    def save(self, out: str | Path, *, overwrite: bool = False) -> Path:
        """``results.json`` (record, curves, final, baselines) and ``episodes.csv`` under ``out``."""
        out = Path(out)
        if (out / "results.json").exists() and not overwrite:
            raise FileExistsError(f"{out / 'results.json'} exists; pass overwrite=True or choose another folder")
        out.mkdir(parents=True, exist_ok=True)
        tmp = out / "episodes.csv.tmp"
        self.episodes.to_csv(tmp, index=False)
        tmp.replace(out / "episodes.csv")
        write_json(out / "results.json", to_jsonable(self.to_dict()), overwrite=True)
        return out


def _metric(kind: str, name: str, classes) -> Any:
    fn = SCORERS[kind][name]

    def value(y_true, y_pred, groups):
        v = fn(np.asarray(y_true), np.asarray(y_pred), np.asarray(classes), np.asarray(groups))
        return float(np.mean(list(v.values()))) if isinstance(v, dict) else float(v)

    return value


def evaluate_exploration(
    task: Task | str,
    policies: Mapping[str, Any],
    *,
    data: TaskData | None = None,
    protocol=None,
    belief: EPBeliefModel | None = None,
    max_actions: int | None = None,
    costs=None,
    max_cost: float | None = None,
    scoring=None,
    confidence: float = 0.9,
    random_state: int = 0,
    n_boot: int = 500,
    data_home=None,
    out: str | Path | None = None,
    overwrite: bool = False,
) -> ExplorationResults:
    """Replay every policy on the held-out cases of every fold; see the module docstring.

    Parameters
    ----------
    task : Task or str
        Its ``kind`` (single or multilabel), name and real/simulated flag are recorded beside every number.
    policies : mapping of name -> Policy
    data : TaskData, optional
        ``X`` a mapping source -> ``(n_cases, n_recordings, n_features)`` (:mod:`hapticlearn.exploration._data`
        builds them from the corpora); default ``task.load()``.
    protocol : splitter, optional
        Default the task's; per-label protocols cannot be used (one episode serves all labels).
    belief : EPBeliefModel, optional
        Cloned and fitted on each fold's training cases.
    max_actions, costs, max_cost
        The budget of every episode (:class:`ReplayEnv`); ``max_actions`` defaults to all recordings.
    scoring : str or list of str, optional
        Scorer names of :data:`~hapticlearn.evaluation.SCORERS` (default the first default of the kind).
    confidence : float
        For ``cost_to_confidence``: the cost at which every factor's posterior first reaches this probability.
    """
    task = get_task(task)
    if task.kind not in ("single", "multilabel"):
        raise ValueError(f"task {task.name!r} is {task.kind}; exploration supports single and multilabel targets")
    if not policies:
        raise ValueError("no policies to evaluate")
    data = data if data is not None else task.load(data_home)
    protocol = protocol if protocol is not None else task.default_protocol(data, random_state)
    if getattr(protocol, "per_label", False):
        raise ValueError(f"{type(protocol).__name__} splits every label on its own; exploration serves all labels "
                         "with one episode per case: pass an object-grouped splitter such as ObjectGroupKFold(5)")
    names = {"single": ("accuracy",), "multilabel": ("f1",)}[task.kind]
    scoring = names if scoring is None else ((scoring,) if isinstance(scoring, str) else tuple(scoring))
    unknown = [s for s in scoring if s not in SCORERS[task.kind]]
    if unknown:
        raise ValueError(f"scoring {unknown} is not defined for {task.kind} targets; choose from "
                         f"{sorted(SCORERS[task.kind])}")
    belief = belief if belief is not None else EPBeliefModel(random_state=random_state)
    y, groups = data.y, data.groups
    folds = list(protocol.split(np.zeros(len(groups)), y if y.ndim == 1 else None, groups))
    for train, test in folds:
        check_split(protocol, groups, train, test)
    test_all = np.concatenate([test for _, test in folds])
    if len(np.unique(test_all)) != len(test_all):
        logger.info("explore: the protocol tests some cases more than once; each test counts as a case")

    with threadpool_limits(1):
        results = _replay_folds(task, policies, data, folds, belief, max_actions, costs, max_cost, random_state)
    episodes, base_pred, rows, y_true, obj, fitted, temperatures = results
    y_true, obj = np.asarray(y_true), np.asarray(obj, dtype=object)
    n_sources = len(fitted.sources_)
    max_len = max(ep.n_actions for eps in episodes.values() for ep in eps)
    budgets = range(0, max_len + 1)

    def scored(metric_name: str, pred) -> dict[str, float]:
        fn = _metric(task.kind, metric_name, data.classes)
        pred = np.asarray(pred)
        ci = bootstrap_ci(fn, y_true, pred.astype(y_true.dtype), obj, n_boot=n_boot, random_state=random_state,
                          with_groups=True)
        return {"value": ci["estimate"], "ci_low": ci["low"], "ci_high": ci["high"]}

    meta = {"task": task.name, "data": task.data, "protocol": type(protocol).__name__}
    curve_rows, final_rows, base_rows = [], [], []
    for metric_name in scoring:
        for base, pred in base_pred.items():
            base_rows.append({**meta, "baseline": base, "metric": metric_name, **scored(metric_name, pred)})
        for name, eps in episodes.items():
            for b in budgets:
                used = [min(b, ep.n_actions) for ep in eps]
                cost = [ep.costs[u] for ep, u in zip(eps, used)]
                curve_rows.append({**meta, "policy": name, "budget": b, "metric": metric_name,
                                   **scored(metric_name, [ep.decision_at(b) for ep in eps]),
                                   "mean_actions": float(np.mean(used)), "mean_cost": float(np.mean(cost))})
            reach = [_cost_to(ep, confidence) for ep in eps]
            reached = [c for c in reach if c is not None]
            final_rows.append({
                **meta, "policy": name, "metric": metric_name,
                **scored(metric_name, [ep.decisions[-1] for ep in eps]),
                "mean_actions": float(np.mean([ep.n_actions for ep in eps])),
                "fraction_of_sources": float(np.mean([ep.n_actions for ep in eps])) / n_sources,
                "mean_cost": float(np.mean([ep.costs[-1] for ep in eps])),
                "stopped_early": float(np.mean([ep.stopped for ep in eps])),
                "confidence": confidence,
                "reached_confidence": float(len(reached) / len(reach)),
                "median_cost_to_confidence": float(np.median(reached)) if reached else None,
            })
    record = run_record({"task": task.name, "policies": {n: repr(p) for n, p in policies.items()},
                         "belief": repr(belief), "protocol": repr(protocol), "max_actions": max_actions,
                         "max_cost": max_cost, "costs": None if costs is None else to_jsonable(costs)}, random_state)
    record.update(task=task.to_dict(), data=task.data, scoring=list(scoring), sources=list(fitted.sources_),
                  n_folds=len(folds), n_cases=len(y_true), n_objects=int(len(np.unique(obj))),
                  belief_temperature_per_fold=temperatures,
                  protocol_name=type(protocol).__name__,
                  protocol_description=getattr(protocol, "protocol", type(protocol).__name__))
    results = ExplorationResults(pd.DataFrame(curve_rows), pd.DataFrame(final_rows), pd.DataFrame(base_rows),
                                 pd.DataFrame(rows), record)
    if out is not None:
        results.save(out, overwrite=overwrite)
    return results


def _replay_folds(task, policies, data, folds, belief, max_actions, costs, max_cost, random_state):
    """Fit the belief on each fold's training cases and replay every policy on its held-out cases."""
    y, groups = data.y, data.groups
    episodes: dict[str, list[Episode]] = {name: [] for name in policies}
    base_pred: dict[str, list] = {name: [] for name in BASELINES}
    rows, y_true, obj, temperatures = [], [], [], []
    for k, (train, test) in enumerate(progress(folds, desc=f"explore {task.name}")):
        fitted = clone(belief).fit(take(data.X, train), y[train], groups[train])
        temperatures.append(fitted.temperature_)
        X_test = take(data.X, test)
        env = ReplayEnv(X_test, y[test], belief=fitted, costs=costs, max_actions=max_actions, max_cost=max_cost,
                        evidence=_evidence(fitted, X_test))
        for name, policy in policies.items():
            for i, case in enumerate(test):
                ep = run_episode(env, policy, seed=_case_seed(random_state, k, i), options={"case": i})
                episodes[name].append(ep)
                rows.append({"policy": name, "fold": k, "trial_id": data.trial_ids[case], "object_id": groups[case],
                             "n_actions": ep.n_actions, "cost": ep.costs[-1], "stopped": ep.stopped,
                             "actions": " ".join(ep.actions)})
        for base, make in BASELINES.items():
            dummy = make(_case_seed(random_state, k, 2**31)).fit(np.zeros((len(train), 1)), y[train])
            base_pred[base].extend(list(dummy.predict(np.zeros((len(test), 1)))))
        y_true.extend(list(y[test]))
        obj.extend(list(groups[test]))
    return episodes, base_pred, rows, y_true, obj, fitted, temperatures


def _cost_to(ep: Episode, confidence: float) -> float | None:
    """The first cost at which every factor's posterior reached ``confidence`` (``None``: never)."""
    for c, conf in zip(ep.costs, ep.confidences):
        if conf >= confidence:
            return c
    return None


class ExplorationClassifier(ClassifierMixin, BaseEstimator):
    """An exploration policy as a classifier: ``predict`` runs one replay episode per case and returns its decision.

    ``fit`` fits the belief model on the training cases (``groups``: their objects, for the inner calibration
    folds; requested through metadata routing, so :class:`~hapticlearn.evaluation.Evaluation` passes them).
    ``X`` maps sources to ``(n_cases, n_recordings, n_features)`` arrays (a :class:`~hapticlearn.MultimodalArrays`).

    Parameters
    ----------
    policy : Policy
    belief : EPBeliefModel, optional
    max_actions, costs, max_cost
        The budget of each episode (:class:`ReplayEnv`).
    random_state : int, default=0

    Attributes
    ----------
    belief_ : EPBeliefModel
    n_actions_ : ndarray
        Actions used on each case of the last ``predict``.
    """

    __metadata_request__fit = {"groups": True}

    def __init__(self, policy=None, *, belief=None, max_actions=None, costs=None, max_cost=None, random_state=0):
        self.policy = policy
        self.belief = belief
        self.max_actions = max_actions
        self.costs = costs
        self.max_cost = max_cost
        self.random_state = random_state

    def fit(self, X, y, groups=None):
        belief = self.belief if self.belief is not None else EPBeliefModel(random_state=self.random_state)
        self.belief_ = clone(belief).fit(X, y, groups)
        self.classes_ = self.belief_.classes_
        return self

    def predict(self, X):
        from ._policies import GreedyInfoGainPolicy

        check_is_fitted(self, "belief_")
        policy = self.policy if self.policy is not None else GreedyInfoGainPolicy()
        env = ReplayEnv(X, belief=self.belief_, costs=self.costs, max_actions=self.max_actions,
                        max_cost=self.max_cost, evidence=_evidence(self.belief_, X))
        eps = [run_episode(env, policy, seed=_case_seed(self.random_state, 0, i), options={"case": i})
               for i in range(env.n_cases)]
        self.n_actions_ = np.array([ep.n_actions for ep in eps])
        return np.asarray([ep.decisions[-1] for ep in eps])
