"""Chu et al. (PHAC-1, ICRA 2013; PHAC-2, RAS 2015): haptic adjectives from the Penn team's own features and splits.

Task ``phac2/adjectives`` (``phac2-penn-bolt-features``: 600 trials, 60 objects, 4 EPs, 24 adjectives) with its
default protocol, Penn's shipped per-adjective train/test splits: every learner is trained, per adjective, on the
Penn train split and scored by the F1 of the positive class on the Penn test split. Two averages are reported:

- the mean F1 over the 24 adjectives (and over the 21 whose split holds whole objects out), the per-adjective view;
- paper 004's average (§V-A: "calculated by object rather than by adjective"): the F1 of each test trial's adjective
  set, pooled over the adjectives whose Penn test split holds that trial, averaged within and then over objects
  (:meth:`Results.f1_by_object`). The published 0.57 / 0.79 are of that kind, on PHAC-1's 8 unfelt objects.

Learners:

- ``static_best_ep``: paper 004's static learner, gradient tree boosting per EP, tuned and EP-selected by
  object-aware CV on the training objects only (the paper picked the EP on test data and called that biased);
- ``static_all_eps``: the same on all four EPs' 188 features (full mode only: it is the slow one);
- ``svm_hmm_scores`` (**leaky**): linear SVM on the 16 shipped HMM log-likelihoods of each adjective. Penn trained
  those HMMs on the positive trials of the test objects too (``docs/penn-static-features.md`` §6);
- modern baselines on the 188 static features: logistic regression on quantile-normalised features (the TDC column
  has outliers up to 3e12), and a class-balanced random forest (full mode only).

The Penn splits divide one object's runs 5/5 for ``nice``, ``sticky`` and ``unpleasant`` (their rows say
``object_overlap=True``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.metrics import f1_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import QuantileTransformer

from ..evaluation import Evaluation, Results
from ..model_selection import bootstrap_ci
from ..models import (
    LinearSVMCV,
    SafeBinaryClassifier,
    StaticAllEPsClassifier,
    StaticBestEPClassifier,
    ep_columns_from_names,
    make_classifier,
)
from ..utils import logger, progress, run_record, write_json
from ._registry import check_out_dir, register

__all__ = ["LEAKY", "PUBLISHED", "TASK", "headline", "run"]

DATASET = "phac2-penn-bolt-features"
TASK = "phac2/adjectives"
#: Learners that saw test labels by design: Penn's HMMs were trained on the test objects' positive trials.
LEAKY = frozenset({"svm_hmm_scores"})

#: Published F1 on unfelt objects, each with where it is stated and how it was averaged.
PUBLISHED: dict[str, dict[str, Any]] = {
    "phac1_static": {
        "f1": 0.57,
        "average": "by object",
        "source": "Chu et al., ICRA 2013 (paper 004), abstract and §V-A: static features, best EP per adjective "
        "chosen on the test set; F1 calculated by object on the 8 previously unfelt objects of Fig. 6 (PHAC-1: "
        "51 objects, 34 adjectives, 5 EPs, not this corpus)",
    },
    "phac1_dynamic": {
        "f1": 0.79,
        "average": "by object",
        "source": "Chu et al., ICRA 2013 (paper 004), abstract and §V-B: SVM on the HMM log-likelihoods of 4 EPs x "
        "4 sensors, same 8 unfelt objects",
    },
    "phac2": {
        "f1": 0.77,
        "average": "not verified",
        "source": "Chu et al., RAS 2015 (PHAC-2); that paper is not among this project's sources, so its section and "
        "averaging are not verified here",
    },
}

FAST_GRID = {"learning_rate": [0.2], "n_estimators": [20], "max_depth": [2]}


def _learners(feats, fast: bool, seed: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(pipelines, X)`` for :meth:`Evaluation.run`: the estimators, and the HMM scores' per-adjective input."""
    ep_cols = ep_columns_from_names([c.replace("__", "/", 1) for c in feats.features().columns])
    grid = FAST_GRID if fast else None
    cv = 2 if fast else 3
    learners: dict[str, Any] = {
        "static_best_ep": StaticBestEPClassifier(ep_cols, param_grid=grid, cv=cv, random_state=seed),
        "static_all_eps": StaticAllEPsClassifier(param_grid=grid, cv=cv, random_state=seed),
        "svm_hmm_scores": LinearSVMCV(C_grid=(0.1, 1.0) if fast else (0.01, 0.1, 1.0, 10.0), cv=cv,
                                      random_state=seed),
        "logreg_all_eps": make_pipeline(
            QuantileTransformer(n_quantiles=100, output_distribution="normal"),
            make_classifier("logistic_regression", random_state=seed, C=0.1, class_weight="balanced"),
        ),
        "random_forest_all_eps": make_classifier(
            "random_forest", random_state=seed, n_estimators=300, class_weight="balanced_subsample",
            min_samples_leaf=2,
        ),
    }
    if fast:  # CI: the all-EPs boosting (188 features) and the forest are the slow ones
        del learners["static_all_eps"], learners["random_forest_all_eps"]
    pipelines = {name: SafeBinaryClassifier(est) for name, est in learners.items()}  # one-class training splits
    X = {"svm_hmm_scores": lambda adjective: feats.hmm_scores(adjective).to_numpy(dtype=float)}
    return pipelines, X


def _mean_ci(values: pd.Series, n_boot: int) -> list[float]:
    """95 % CI of the mean of per-adjective F1s, the adjectives resampled (:func:`bootstrap_ci` over labels)."""
    v = values.to_numpy(dtype=float)
    res = bootstrap_ci(lambda t, p: float(np.mean(t)), v, v, values.index.to_numpy(), n_boot=n_boot)
    return [round(res["low"], 4), round(res["high"], 4)]


def headline(results: Results, *, n_boot: int = 1000) -> dict[str, dict[str, Any]]:
    """Per pipeline: mean F1 over adjectives (all, object-disjoint; CIs over adjectives) and paper 004's F1 by
    object (CI over test objects)."""
    f1 = results.frame.query("metric == 'f1' and label != ''")
    per_adjective = f1.pivot(index="label", columns="pipeline", values="value")
    disjoint = sorted(set(f1.loc[~f1["object_overlap"], "label"]))
    by_object = results.f1_by_object(n_boot=n_boot).set_index("pipeline")
    out: dict[str, dict[str, Any]] = {}
    for pipeline, row in by_object.iterrows():
        values = per_adjective[pipeline]
        out[str(pipeline)] = {
            "leaky": bool(row["leaky"]),
            "mean_f1": round(float(values.mean()), 4),
            "mean_f1_ci95": _mean_ci(values, n_boot),
            "mean_f1_object_disjoint": round(float(values[disjoint].mean()), 4),
            "mean_f1_object_disjoint_ci95": _mean_ci(values[disjoint], n_boot),
            "f1_by_object": round(float(row["value"]), 4),
            "f1_by_object_ci95": [round(float(row["ci_low"]), 4), round(float(row["ci_high"]), 4)],
            "n_adjectives": len(values),
            "n_object_disjoint_adjectives": len(disjoint),
            "n_test_objects": int(row["n_objects"]),
        }
    return out


@register(
    "chu2013",
    paper="Chu et al., ICRA 2013 / RAS 2015 (004)",
    description="haptic adjectives on the Penn PHAC-2 features with Penn's own splits, vs the published F1",
    default_data=DATASET,
)
def run(out_dir: str | Path, *, data: str | Path | None = None, fast: bool = False, seed: int = 0) -> dict[str, Any]:
    """Every learner on every adjective's Penn split through :class:`Evaluation`; the :class:`Results` go to
    ``out_dir`` (``Results.load(out_dir)``), with the published figures and :func:`headline` in its record.

    ``data`` is the data home (default ``$HAPTICLEARN_DATA``). Returns the results as JSON with the headline as
    ``summary``.
    """
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    evaluation = Evaluation(TASK, out=out_dir, random_state=seed, data_home=data)
    feats = evaluation.load().source
    pipelines, X = _learners(feats, fast, seed)
    results = evaluation.run(pipelines, X=X, leaky=LEAKY)
    top = headline(results)
    for name, entry in top.items():
        logger.info("chu2013 %s: mean F1 %.3f, by object %.3f (leaky=%s)", name, entry["mean_f1"],
                    entry["f1_by_object"], entry["leaky"])
    results.record.update(
        reproduction={"name": "chu2013", "dataset": DATASET, "data": data, "fast": fast, "seed": seed},
        published=PUBLISHED,
        headline=top,
        straddling_adjectives=[a for a in feats.adjective_names if not feats.is_object_disjoint(a)],
    )
    results.save(out_dir, overwrite=True)  # the record now carries the published figures and the headline
    return {**results.to_json(), "summary": top}


# -- the full raw pipeline on the synthetic PHAC preset ---------------------------------------------------------------

_HMM_SENSORS = ("pac", "pdc", "electrodes", "tac")  # Penn's four HMM sensors (docs/penn-static-features.md §6)
_PHAC_EPS = ["squeeze", "hold", "slow_slide", "fast_slide"]


def _sensor_of(modality: str, channel: str) -> str:
    if modality.endswith("_pac"):
        return "pac"
    if channel.upper().startswith("E") and channel[1:].isdigit():
        return "electrodes"
    return channel.lower()


def hmm_channel_groups(names: list[str]) -> dict[str, list[int]]:
    """``{"squeeze/pdc": [...], ...}``: one group per EP × Penn sensor (both fingers together), from ``ep/mod/ch``."""
    out: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        ep, mod, ch = name.split("/")
        sensor = _sensor_of(mod, ch)
        if sensor in _HMM_SENSORS:
            out.setdefault(f"{ep}/{sensor}", []).append(i)
    return out


@register(
    "chu2013_synthetic",
    paper="Chu et al., ICRA 2013 (004), on simulated PHAC data",
    description="the full raw pipeline (static features, PCA-k-means-HMM scores, SVM) on sim.simulate('phac')",
    default_data="synthetic",
)
def run_synthetic(
    out_dir: str | Path, *, data: str | Path | None = None, fast: bool = False, seed: int = 0
) -> dict[str, Any]:
    """Static learner, dynamic HMM learner and MiniRocket from raw simulated signals, per-adjective object splits."""
    from ..evaluation import AdjectiveStratifiedObjectSplit
    from ..features import PHACStaticFeatures
    from ..models import DynamicHMMClassifier

    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    if data is not None:
        from ..io import read_trialset

        trials = read_trialset(data)
    else:
        from ..sim import simulate

        trials = simulate("phac", size="tiny" if fast else "default", random_state=seed)
    eps = [e for e in _PHAC_EPS if e in trials.eps]
    n_tp = 10 if fast else 25
    X_raw, names = trials.to_array(eps, n_timepoints=n_tp, return_names=True)
    stats = PHACStaticFeatures(eps=eps)  # the 47 static features per EP of paper 004 (modern mode)
    X_static = stats.fit_transform(trials)
    ep_cols = ep_columns_from_names([n.replace("__", "/", 1) for n in stats.get_feature_names_out()])
    groups_hmm = hmm_channel_groups(names)
    y_all, adjectives = trials.labels("adjectives")
    groups = trials.groups
    # adjectives with at least 2 positive and 2 negative objects can be split 2/3-1/3 by object
    table = trials.multilabels["adjectives"]
    usable = [a for a in adjectives if 2 <= int(table[a].sum()) <= len(table) - 2]
    grid = FAST_GRID if fast else None
    learners: dict[str, dict[str, Any]] = {
        "static_best_ep": {
            "make": lambda: StaticBestEPClassifier(ep_cols, param_grid=grid, cv=2, random_state=seed),
            "X": X_static,
        },
        "dynamic_hmm": {
            "make": lambda: DynamicHMMClassifier(
                groups_hmm,
                n_timepoints=n_tp,
                n_symbols=4 if fast else 10,
                n_states=3 if fast else 12,
                n_iter=20 if fast else 100,
                cv=2,
                random_state=seed,
            ),
            "X": X_raw,
        },
    }
    if not fast:
        learners["minirocket"] = {"make": lambda: make_classifier("minirocket", random_state=seed), "X": X_raw}
    config = {
        "reproduction": "chu2013_synthetic",
        "data": data or "sim.simulate('phac')",
        "fast": fast,
        "n_trials": len(trials),
        "n_objects": trials.n_objects,
        "eps": eps,
        "n_timepoints": n_tp,
        "split": "AdjectiveStratifiedObjectSplit (paper 004: 1/3 of positive and negative objects in test)",
    }
    results: dict[str, Any] = run_record(config, seed)
    results["published"] = PUBLISHED
    results["adjectives"] = usable
    results["learners"] = {}
    for name, spec in learners.items():
        t0 = time.perf_counter()
        per: dict[str, Any] = {}
        for adj in progress(usable, desc=name):
            j = list(adjectives).index(adj)
            y = y_all[:, j].astype(int)
            split = AdjectiveStratifiedObjectSplit(random_state=seed)
            train, test = next(split.split(spec["X"], y, groups))
            model = SafeBinaryClassifier(spec["make"]()).fit(spec["X"][train], y[train], groups=groups[train])
            pred = model.predict(spec["X"][test])
            per[adj] = {
                "f1": float(f1_score(y[test], pred, zero_division=0)),
                "test_objects": sorted(set(groups[test].tolist())),
                "n_test_positive_trials": int(y[test].sum()),
            }
        results["learners"][name] = {
            "mean_f1": float(np.mean([v["f1"] for v in per.values()])) if per else None,
            "per_adjective": per,
            "leaky": False,
            "wall_s": round(time.perf_counter() - t0, 2),
        }
    results["summary"] = {
        k: round(v["mean_f1"], 3) if v["mean_f1"] is not None else None for k, v in results["learners"].items()
    }
    write_json(out_dir / "results.json", results)
    return results
