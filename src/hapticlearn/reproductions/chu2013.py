"""Chu et al. (PHAC-1, ICRA 2013; PHAC-2, RAS 2015): haptic adjectives from the Penn team's own features and splits.

On ``phac2-penn-bolt-features`` (600 trials, 60 objects, 4 EPs, 24 adjectives) every learner is trained, per
adjective, on the Penn train split and scored by F1 of the positive class on the Penn test split; the mean over
the 24 adjectives is set beside the published figures (PHAC-1: 0.57 static, 0.79 dynamic; PHAC-2: 0.77).

Learners:

- ``static_best_ep``: paper 004's static learner, gradient tree boosting per EP, tuned and EP-selected by
  object-aware CV on the training objects only (the paper picked the EP on test data and called that biased);
- ``static_all_eps``: the same on all four EPs' 188 features;
- ``svm_hmm_scores`` (**leaky**): linear SVM on the 16 shipped HMM log-likelihoods. Penn trained those HMMs on the
  positive trials of the test objects too (``docs/penn-static-features.md`` §6), so this number is optimistic;
- modern baselines on the 188 static features: random forest, and logistic regression on quantile-normalised
  features (the TDC column has outliers up to 3e12).

The Penn splits divide one object's runs 5/5 for ``nice``, ``sticky`` and ``unpleasant``; results give the mean over
the other 21 (object-disjoint) adjectives too.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.metrics import f1_score, precision_score, recall_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import QuantileTransformer

from ..evaluation import PredefinedObjectSplit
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

__all__ = ["PUBLISHED", "load_penn", "run"]

DATASET = "phac2-penn-bolt-features"

#: Published mean F1 over adjectives on unfelt objects.
PUBLISHED: dict[str, dict[str, Any]] = {
    "phac1_static": {"mean_f1": 0.57, "source": "Chu et al., ICRA 2013 (PHAC-1), static features"},
    "phac1_dynamic": {"mean_f1": 0.79, "source": "Chu et al., ICRA 2013 (PHAC-1), dynamic (HMM) features"},
    "phac2": {"mean_f1": 0.77, "source": "Chu et al., RAS 2015 (PHAC-2)"},
}

FAST_GRID = {"learning_rate": [0.2], "n_estimators": [20], "max_depth": [2]}


def load_penn(data: str | Path | None = None):
    """The Penn features via :func:`hapticlearn.datasets.load_phac2_penn_features`.

    ``data`` is the dataset folder itself or the folder that holds it (default: the data home).
    """
    from ..datasets import load_phac2_penn_features

    if data is None:
        return load_phac2_penn_features()
    data = Path(data)
    return load_phac2_penn_features(data_home=data.parent if data.name == DATASET else data)


def _learners(feats, fast: bool, seed: int) -> dict[str, dict[str, Any]]:
    """name -> {make: () -> estimator, X: features, leaky: bool, description}."""
    X_static = feats.features().to_numpy(dtype=float)
    ep_cols = ep_columns_from_names([c.replace("__", "/", 1) for c in feats.features().columns])
    grid = FAST_GRID if fast else None
    cv = 2 if fast else 3
    out: dict[str, dict[str, Any]] = {
        "static_best_ep": {
            "make": lambda: StaticBestEPClassifier(ep_cols, param_grid=grid, cv=cv, random_state=seed),
            "X": lambda adj: X_static,
            "leaky": False,
            "description": "gradient tree boosting per EP, EP chosen by CV on training objects (paper 004 static)",
        },
        "static_all_eps": {
            "make": lambda: StaticAllEPsClassifier(param_grid=grid, cv=cv, random_state=seed),
            "X": lambda adj: X_static,
            "leaky": False,
            "description": "gradient tree boosting on the 188 static features of all 4 EPs",
        },
        "svm_hmm_scores": {
            "make": lambda: LinearSVMCV(
                C_grid=(0.1, 1.0) if fast else (0.01, 0.1, 1.0, 10.0), cv=cv, random_state=seed
            ),
            "X": lambda adj: feats.hmm_scores(adj).to_numpy(dtype=float),
            "leaky": True,
            "description": "linear SVM on the 16 shipped HMM log-likelihoods; the HMMs saw test positives",
        },
        "logreg_all_eps": {
            "make": lambda: make_pipeline(
                QuantileTransformer(n_quantiles=100, output_distribution="normal"),
                make_classifier("logistic_regression", random_state=seed, C=0.1, class_weight="balanced"),
            ),
            "X": lambda adj: X_static,
            "leaky": False,
            "description": "quantile-normalised static features (188) → class-balanced logistic regression",
        },
    }
    if fast:  # CI: the all-EPs boosting (188 features) is the slow one
        del out["static_all_eps"]
    else:
        out["random_forest_all_eps"] = {
            "make": lambda: make_classifier(
                "random_forest",
                random_state=seed,
                n_estimators=300,
                class_weight="balanced_subsample",
                min_samples_leaf=2,
            ),
            "X": lambda adj: X_static,
            "leaky": False,
            "description": "random forest (300 trees, balanced) on the 188 static features",
        }
    return out


def evaluate_learner(
    make: Callable[[], Any], features: Callable[[str], np.ndarray], feats, adjectives: list[str], *, desc: str
) -> dict[str, Any]:
    """Train/test one learner on every adjective's Penn split; per-adjective F1, precision, recall."""
    groups = feats.groups
    per_adjective: dict[str, dict[str, Any]] = {}
    for adj in progress(adjectives, desc=desc):
        X = features(adj)
        y = feats.labels(adj).astype(int)
        split = PredefinedObjectSplit(
            np.where(feats.splits[adj].to_numpy() == "test", 0, -1),
            allow_object_overlap=not feats.is_object_disjoint(adj),
        )
        train, test = next(split.split(X, y, groups))
        model = SafeBinaryClassifier(make()).fit(X[train], y[train], groups=groups[train])
        pred = model.predict(X[test])
        entry = {
            "f1": float(f1_score(y[test], pred, zero_division=0)),
            "precision": float(precision_score(y[test], pred, zero_division=0)),
            "recall": float(recall_score(y[test], pred, zero_division=0)),
            "n_test_trials": int(len(test)),
            "n_test_positive_trials": int(y[test].sum()),
            "test_objects": sorted(set(groups[test].tolist()), key=int),
            "object_disjoint": bool(not split.straddling_objects_[0]),
        }
        inner = model.estimator_
        if inner is not None and hasattr(inner, "best_ep_"):
            entry["best_ep"] = inner.best_ep_
            entry["validation_f1"] = inner.validation_f1_
        per_adjective[adj] = entry
    f1s = np.array([v["f1"] for v in per_adjective.values()])
    disjoint = np.array([v["f1"] for v in per_adjective.values() if v["object_disjoint"]])
    boot = np.random.default_rng(0).choice(f1s, size=(2000, len(f1s))).mean(axis=1)
    return {
        "mean_f1": float(f1s.mean()),
        "mean_f1_ci95_over_adjectives": [float(np.quantile(boot, 0.025)), float(np.quantile(boot, 0.975))],
        "mean_f1_object_disjoint": float(disjoint.mean()) if len(disjoint) else None,
        "per_adjective": per_adjective,
    }


@register(
    "chu2013",
    paper="Chu et al., ICRA 2013 / RAS 2015 (004)",
    description="haptic adjectives on the Penn PHAC-2 features with Penn's own splits, vs the published F1",
    default_data=DATASET,
)
def run(out_dir: str | Path, *, data: str | Path | None = None, fast: bool = False, seed: int = 0) -> dict[str, Any]:
    """Run every learner on every adjective; write ``out_dir/results.json`` and ``per_adjective_f1.csv``."""
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    feats = load_penn(data)
    adjectives = list(feats.adjective_names)
    config = {
        "reproduction": "chu2013",
        "dataset": DATASET,
        "data": data,
        "fast": fast,
        "split": "Penn predefined per-adjective train/test split",
        "metric": "F1 of the positive class on test trials, averaged over adjectives",
    }
    results: dict[str, Any] = run_record(config, seed)
    results["published"] = PUBLISHED
    results["learners"] = {}
    timings = {}
    for name, spec in _learners(feats, fast, seed).items():
        t0 = time.perf_counter()
        res = evaluate_learner(spec["make"], spec["X"], feats, adjectives, desc=name)
        timings[name] = time.perf_counter() - t0
        res.update(leaky=spec["leaky"], description=spec["description"], wall_s=round(timings[name], 2))
        results["learners"][name] = res
        logger.info("chu2013 %s: mean F1 %.3f (leaky=%s)", name, res["mean_f1"], spec["leaky"])
    honest = {k: v for k, v in results["learners"].items() if not v["leaky"]}
    best = max(honest, key=lambda k: honest[k]["mean_f1"])
    results["straddling_adjectives"] = [a for a in adjectives if not feats.is_object_disjoint(a)]
    results["summary"] = {
        "mean_f1": {k: round(v["mean_f1"], 3) for k, v in results["learners"].items()},
        "leaky": [k for k, v in results["learners"].items() if v["leaky"]],
        "best_honest": best,
        "best_honest_mean_f1": round(honest[best]["mean_f1"], 3),
        "published_phac2": PUBLISHED["phac2"]["mean_f1"],
        "gap_to_phac2": round(honest[best]["mean_f1"] - PUBLISHED["phac2"]["mean_f1"], 3),
        "note": "best_honest is picked on the test split among the honest learners; as a selection it is optimistic",
    }
    table = pd.DataFrame(
        {k: {a: v["per_adjective"][a]["f1"] for a in adjectives} for k, v in results["learners"].items()}
    )
    table.index.name = "adjective"
    out_dir.mkdir(parents=True, exist_ok=True)
    table.to_csv(out_dir / "per_adjective_f1.csv", float_format="%.4f")
    write_json(out_dir / "results.json", results)
    return results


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
