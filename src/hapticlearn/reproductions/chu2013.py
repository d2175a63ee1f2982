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
  those HMMs on the positive trials of the test objects too (``docs/features-penn.md``, "The HMM scores");
- modern baselines on the 188 static features: logistic regression on quantile-normalised features (the TDC column
  has outliers up to 3e12), and a class-balanced random forest (full mode only).

The Penn splits divide one object's runs 5/5 for ``nice``, ``sticky`` and ``unpleasant`` (their rows say
``object_overlap=True``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.impute import SimpleImputer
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
from ..utils import logger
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


def _learners(feats, fast: bool, seed: int, n_jobs: int | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(pipelines, X)`` for :meth:`Evaluation.run`: the estimators, and the HMM scores' per-adjective input.

    ``n_jobs`` goes to the boosting grid searches (most of the time) and the forest; scores do not depend on it.
    """
    ep_cols = ep_columns_from_names([c.replace("__", "/", 1) for c in feats.features().columns])
    grid = FAST_GRID if fast else None
    cv = 2 if fast else 3
    learners: dict[str, Any] = {
        "static_best_ep": StaticBestEPClassifier(ep_cols, param_grid=grid, cv=cv, random_state=seed, n_jobs=n_jobs),
        "static_all_eps": StaticAllEPsClassifier(param_grid=grid, cv=cv, random_state=seed, n_jobs=n_jobs),
        "svm_hmm_scores": LinearSVMCV(C_grid=(0.1, 1.0) if fast else (0.01, 0.1, 1.0, 10.0), cv=cv,
                                      random_state=seed),
        "logreg_all_eps": make_pipeline(
            QuantileTransformer(n_quantiles=100, output_distribution="normal"),
            make_classifier("logistic_regression", random_state=seed, C=0.1, class_weight="balanced"),
        ),
        "random_forest_all_eps": make_classifier(
            "random_forest", random_state=seed, n_estimators=300, class_weight="balanced_subsample",
            min_samples_leaf=2, n_jobs=n_jobs,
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
def run(
    out_dir: str | Path, *, data: str | Path | None = None, fast: bool = False, seed: int = 0, n_jobs: int = 1
) -> dict[str, Any]:
    """Every learner on every adjective's Penn split through :class:`Evaluation`; the :class:`Results` go to
    ``out_dir`` (``Results.load(out_dir)``), with the published figures and :func:`headline` in its record.

    ``data`` is the data home (default ``$HAPTICLEARN_DATA``). ``n_jobs`` (joblib workers, ``-1`` all cores) runs
    the boosting grid searches in parallel; the results do not depend on it. Returns the results as JSON with the
    headline as ``summary``.
    """
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    evaluation = Evaluation(TASK, out=out_dir, random_state=seed, data_home=data)
    feats = evaluation.load().source
    pipelines, X = _learners(feats, fast, seed, n_jobs)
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

_HMM_SENSORS = ("pac", "pdc", "electrodes", "tac")  # Penn's four HMM sensors (docs/features-penn.md)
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
    """Static learner, dynamic HMM learner and MiniRocket from raw simulated signals, per-adjective object splits.

    A task on the simulated PHAC preset (or the TrialSet file ``data``), the adjectives with at least 2 positive and
    2 negative objects, paper 004's per-adjective stratified object split, one :class:`Evaluation`; the
    :class:`Results` go to ``out_dir``.
    """
    from ..evaluation import AdjectiveStratifiedObjectSplit, Task, TaskData
    from ..features import PHACStaticFeatures
    from ..models import DynamicHMMClassifier

    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    if data is not None:
        from ..io import read_trialset

        trials = read_trialset(data)
    else:
        from ..sim import simulate

        trials = simulate("phac", size="tiny" if fast else "default", random_state=seed)
    simulated = trials.provenance.get("source") == "hapticlearn.sim.simulate"
    eps = [e for e in _PHAC_EPS if e in trials.eps]
    n_tp = 10 if fast else 25
    X_raw, names = trials.to_array(eps, n_timepoints=n_tp, return_names=True, antialias=True)
    stats = PHACStaticFeatures(eps=eps)  # the 47 static features per EP of paper 004 (modern mode)
    X_static = stats.fit_transform(trials)  # trial by trial, label-free: computed once for every fold
    ep_cols = ep_columns_from_names([n.replace("__", "/", 1) for n in stats.get_feature_names_out()])
    y_all, adjectives = trials.labels("adjectives")
    # adjectives with at least 2 positive and 2 negative objects can be split 2/3-1/3 by object
    table = trials.multilabels["adjectives"]
    usable = [a for a in adjectives if 2 <= int(table[a].sum()) <= len(table) - 2]
    columns = [list(adjectives).index(a) for a in usable]
    task = Task(
        "chu2013-synthetic/adjectives",
        dataset=str(data) if data is not None else "sim:phac",
        target="adjectives",
        kind="multilabel",
        data="simulated" if simulated else "real",
        description="adjectives of unfelt objects from raw PHAC signals (those with >= 2 positive, 2 negative objects)",
    )
    task_data = TaskData(trials, y_all[:, columns], np.asarray(usable, dtype=object), trials.groups,
                         trials.trial_ids, source=trials)
    grid = FAST_GRID if fast else None
    learners: dict[str, Any] = {
        "static_best_ep": StaticBestEPClassifier(ep_cols, param_grid=grid, cv=2, random_state=seed),
        "dynamic_hmm": DynamicHMMClassifier(
            hmm_channel_groups(names),
            n_timepoints=n_tp,
            n_symbols=4 if fast else 10,
            n_states=3 if fast else 12,
            n_iter=20 if fast else 100,
            cv=2,
            random_state=seed,
        ),
    }
    X = {"static_best_ep": X_static, "dynamic_hmm": X_raw}
    if not fast:
        learners["minirocket"] = make_classifier("minirocket", random_state=seed)
        X["minirocket"] = X_raw
    evaluation = Evaluation(task, AdjectiveStratifiedObjectSplit(random_state=seed), out=out_dir, random_state=seed,
                            data=task_data)
    pipelines = {name: SafeBinaryClassifier(est) for name, est in learners.items()}
    # an unidentifiable TDC time constant is NaN (features' quality flag): imputed from the training trials
    pipelines["static_best_ep"] = make_pipeline(SimpleImputer(strategy="median", keep_empty_features=True),
                                                pipelines["static_best_ep"])
    results = evaluation.run(pipelines, X=X)
    summary = results.summary(ci=False).query("metric == 'f1' and label == ''").set_index("pipeline")["mean"]
    results.record.update(
        reproduction={"name": "chu2013_synthetic", "data": str(data) if data else "sim.simulate('phac')",
                      "fast": fast, "seed": seed, "eps": eps, "n_timepoints": n_tp},
        published=PUBLISHED,
        adjectives=usable,
    )
    results.save(out_dir, overwrite=True)  # the record now carries the reproduction's settings
    return {**results.to_json(), "summary": {k: round(float(v), 3) for k, v in summary.items()}}
