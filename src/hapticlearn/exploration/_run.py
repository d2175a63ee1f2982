"""`run_exploration`: one task's policies evaluated on held-out objects, written as results, a figure and a report.

What ``hapticlearn explore TASK`` and the ``exploration`` reproduction call. Each supported task names how its
recordings are built, its protocol (objects held out) and the papers' fixed order:

* ``phac2/adjectives`` (real): Penn's 4 EPs per trial; 5-fold object-grouped CV over the 60 objects (Penn's
  per-adjective splits serve one adjective each, an episode serves all 24); fixed order squeeze, hold, slow slide,
  fast slide (paper 004's order without its tap, which Penn's files lack).
* ``vt60/category`` (real): 11 touches and 10 photos per object; one instance of every class held out per fold
  (6 folds); fixed order touches only (paper 002: accuracy touch by touch).
* ``sim-phac/adjectives`` (simulated): the simulator's five EPs; 5-fold object-grouped CV (3-fold with ``fast``).

Stopping thresholds are fixed before the run (``min_gain``, ``max_entropy``), never chosen on held-out objects.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..model_selection import ObjectGroupKFold
from ..utils import logger, write_json
from ._belief import EPBeliefModel
from ._evaluate import ExplorationResults, evaluate_exploration
from ._policies import FixedOrderPolicy, GreedyInfoGainPolicy, RandomPolicy

__all__ = ["EXPLORE_TASKS", "make_policies", "run_exploration"]


@dataclass(frozen=True)
class _ExploreTask:
    load: Any
    order: tuple[str, ...] | None
    protocol: Any = None
    goal: str = ""


def _phac2(data_home=None, fast=False, seed=0):
    from ._data import phac2_recordings

    data = phac2_recordings(data_home)
    if fast:  # 20 objects, for a first look
        keep = np.isin(data.groups, np.unique(data.groups)[::3])
        data = _subset(data, keep)
    return data


def _vt60(data_home=None, fast=False, seed=0):
    from ._data import vt60_recordings

    return vt60_recordings(data_home)


def _pr2_hold(data_home=None, fast=False, seed=0):
    from ._data import pr2_hold_recordings

    return pr2_hold_recordings(data_home)


def _sim_phac(data_home=None, fast=False, seed=0):
    from ._data import simulated_phac_recordings

    return simulated_phac_recordings(12 if fast else 40, 2 if fast else 5, random_state=seed)


def _subset(data, keep):
    from ..evaluation import TaskData, take

    idx = np.flatnonzero(keep)
    return TaskData(take(data.X, idx), data.y[idx], data.classes, data.groups[idx], data.trial_ids[idx], data.source)


EXPLORE_TASKS: dict[str, _ExploreTask] = {
    "phac2/adjectives": _ExploreTask(
        _phac2, ("squeeze", "hold", "slow_slide", "fast_slide"),
        lambda data, seed: ObjectGroupKFold(5, random_state=seed),
        "greedy reaches the all-EPs F1 (within its CI) with at most 60 % of the EPs on average, and beats the "
        "fixed order at a budget of one and of two EPs"),
    "vt60/category": _ExploreTask(
        _vt60, ("touch",), None,
        "stopping when confident reaches the 11-touch accuracy with fewer touches on average than a fixed count"),
    "pr2-hold/adjectives": _ExploreTask(
        _pr2_hold, ("hold",), None,
        "stopping when confident reaches the 10-hold F1 with fewer holds on average than a fixed count"),
    "sim-phac/adjectives": _ExploreTask(
        _sim_phac, None,
        lambda data, seed: ObjectGroupKFold(5 if len(np.unique(data.groups)) >= 30 else 3, random_state=seed),
        "greedy beats the fixed order at small budgets (simulated data)"),
}


def make_policies(order, *, min_gain: float = 0.01, max_entropy: float = 0.2) -> dict[str, Any]:
    """The compared policies: fixed order (and with its stopping rule), random, greedy (and with its stopping rule)."""
    return {
        "fixed": FixedOrderPolicy(order),
        "fixed_stop": FixedOrderPolicy(order, max_entropy=max_entropy),
        "random": RandomPolicy(),
        "greedy": GreedyInfoGainPolicy(),
        "greedy_stop": GreedyInfoGainPolicy(min_gain=min_gain, max_entropy=max_entropy),
    }


def _headline(res: ExplorationResults, metric: str) -> list[dict[str, Any]]:
    base = res.baselines[res.baselines["metric"] == metric].set_index("baseline")["value"]
    rows = []
    curves = res.curves[res.curves["metric"] == metric]
    for r in curves[curves["budget"].isin([1, 2])].itertuples():
        if r.policy in ("fixed", "random", "greedy"):
            rows.append({"pipeline": f"{r.policy} @ {r.budget} action(s)", "metric": metric, "value": r.value,
                         "ci_low": r.ci_low, "ci_high": r.ci_high})
    for r in res.final[res.final["metric"] == metric].itertuples():
        rows.append({"pipeline": f"{r.policy} (until it stops: {r.mean_actions:.2f} actions on average)",
                     "metric": metric, "value": r.value, "ci_low": r.ci_low, "ci_high": r.ci_high})
    for row in rows:
        row.update(chance=float(base["chance"]), majority=float(base["majority"]), published=None, leaky=False,
                   object_overlap=False)
    return rows


def goal_check(res: ExplorationResults, task: str) -> dict[str, Any]:
    """The issue's goal for ``task``, measured: the numbers it compares and whether it holds."""
    metric = res.record["scoring"][0]
    final = res.final[res.final["metric"] == metric].set_index("policy")
    n_sources = len(res.record["sources"])
    if task.startswith(("vt60", "pr2-hold")):  # one source: recording again or stopping
        touch_all, stop = final.loc["fixed"], final.loc["fixed_stop"]
        curve = res.curves[(res.curves["policy"] == "fixed") & (res.curves["metric"] == metric)].set_index("budget")
        # the fixed count a stopping rule must beat: the smallest count whose accuracy is at least the stop's
        enough = curve[curve["value"] >= stop["value"]]
        fixed_count = int(enough.index.min()) if len(enough) else None
        return {
            "all_touches": {"value": touch_all["value"], "ci": [touch_all["ci_low"], touch_all["ci_high"]],
                            "touches": touch_all["mean_actions"]},
            "stop_when_confident": {"value": stop["value"], "ci": [stop["ci_low"], stop["ci_high"]],
                                    "mean_touches": stop["mean_actions"]},
            "smallest_fixed_count_as_accurate": fixed_count,
            "met": bool(stop["value"] >= touch_all["ci_low"] and fixed_count is not None
                        and stop["mean_actions"] < fixed_count),
        }
    at = res.curves[res.curves["metric"] == metric].set_index(["policy", "budget"])["value"]
    allp, stop = final.loc["greedy"], final.loc["greedy_stop"]
    within = [b for (p, b), v in at.items() if p == "greedy" and b > 0 and v >= allp["ci_low"]]
    smallest = min(within) if within else None
    beats = bool(at[("greedy", 1)] > at[("fixed", 1)] and at[("greedy", 2)] > at[("fixed", 2)])
    return {
        "greedy_smallest_budget_within_all_eps_ci": smallest,
        "met_with_a_fixed_budget": bool(smallest is not None and smallest <= 0.6 * n_sources and beats),
        "all_eps": {"value": allp["value"], "ci": [allp["ci_low"], allp["ci_high"]]},
        "greedy_stop": {"value": stop["value"], "mean_eps": stop["mean_actions"],
                        "fraction_of_eps": stop["mean_actions"] / n_sources},
        "budget_1": {"greedy": at[("greedy", 1)], "fixed": at[("fixed", 1)]},
        "budget_2": {"greedy": at[("greedy", 2)], "fixed": at[("fixed", 2)]},
        "met": bool(stop["value"] >= allp["ci_low"] and stop["mean_actions"] <= 0.6 * n_sources and beats),
    }


def run_exploration(task: str, out_dir, *, data_home=None, fast: bool = False, seed: int = 0,
                    min_gain: float = 0.01, max_entropy: float = 0.2, overwrite: bool = False,
                    n_boot: int = 500, data=None, temperature: float | str = "auto") -> dict[str, Any]:
    """Evaluate :func:`make_policies` on ``task`` into ``out_dir``: results.json, episodes.csv, curve.png,
    report.html. Returns the results record with the goal check.

    ``temperature``: of the belief model (:class:`EPBeliefModel`; ``"auto"`` chooses it on each fold's training
    objects).
    """
    from ..plotting import save_figure
    from ..report import write_report
    from ._plot import plot_exploration

    if task not in EXPLORE_TASKS:
        raise ValueError(f"exploration is set up for tasks {sorted(EXPLORE_TASKS)}, not {task!r}")
    out = Path(out_dir)
    if (out / "results.json").exists() and not overwrite:
        raise FileExistsError(f"{out / 'results.json'} exists; pass overwrite=True or choose another folder")
    spec = EXPLORE_TASKS[task]
    t0 = time.perf_counter()
    data = data if data is not None else spec.load(data_home, fast, seed)
    t_load = time.perf_counter() - t0
    protocol = spec.protocol(data, seed) if spec.protocol is not None else None
    policies = make_policies(spec.order, min_gain=min_gain, max_entropy=max_entropy)
    logger.info("explore %s: %d cases of %d objects", task, len(data.groups), len(np.unique(data.groups)))
    multilabel = np.asarray(data.y).ndim == 2
    belief = EPBeliefModel(temperature=temperature, decision="f1" if multilabel else "map", random_state=seed)
    res = evaluate_exploration(task, policies, data=data, protocol=protocol, belief=belief, random_state=seed,
                               n_boot=n_boot)
    res.record["timings"] = {"load_s": round(t_load, 1), "evaluate_s": round(time.perf_counter() - t0 - t_load, 1)}
    res.record["goal"] = {"statement": spec.goal, **goal_check(res, task)}
    res.record["thresholds"] = {"min_gain_bits_per_label": min_gain, "max_entropy_bits_per_label": max_entropy,
                                "temperature": temperature}
    res.save(out, overwrite=overwrite)
    metric = res.record["scoring"][0]
    fig = save_figure(plot_exploration(res, metric), out / "curve.png")
    notes = [
        f"Data: {res.record['data']}. Protocol: {res.record['protocol_description']} "
        f"({res.record['n_folds']} folds, {res.record['n_objects']} objects, each held out once); the belief model "
        "(calibrated per-source classifiers, Platt scaling on inner object folds) is fitted on training objects only.",
        f"Goal: {spec.goal}. Measured: {res.record['goal']}.",
        "Stopping thresholds were fixed before the run: "
        f"min_gain={min_gain} bits per label, max_entropy={max_entropy} bits per label.",
        "CIs: percentile bootstrap over held-out objects of the pooled predictions.",
    ]
    warnings = ["The posterior treats a case's recordings as independent given the label (naive Bayes); repeated "
                "recordings of one object are not, so confidence grows faster than accuracy."]
    if not res.record["goal"]["met"]:
        warnings.insert(0, f"Goal not met: {spec.goal}.")
    write_report(out, title=f"Active exploration: {task}", headline=_headline(res, metric), warnings=warnings,
                 tables=[("Score against actions allowed", res.curves), ("Until each policy stops", res.final)],
                 figures=[("Score against actions allowed", fig)], notes=notes, data=res.record["data"],
                 protocol=res.record["protocol_description"], meta={"task": task, "seed": seed,
                                                                     "cases": res.record["n_cases"]},
                 overwrite=overwrite)
    write_json(out / "results.json", res.to_dict() | {"goal": res.record["goal"]}, overwrite=True)
    return res.to_dict()
