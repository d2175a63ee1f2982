"""Material classification on ``biotac-slide-20mat`` (Gao et al. 2020): static features and MiniRocket from raw signals.

One BioTac slid over 20 flat materials, 50 trials each. **There is one physical sample per material**, so an
object-disjoint split is impossible for the material task: every material has trials in training and test, and a
classifier may recognise that very sample (its wear, its position on the rig) rather than the material. The
material numbers here therefore come from a within-object trial split (:class:`WithinObjectTrialSplit`, 1 test :
4 train per material, repeated), are labelled ``object_overlap: true``, and answer "new touches of known
samples". What *can* be held out is the material itself for a coarser property: roughness (smooth / middle rough /
rough) is also evaluated leave-one-material-out, which asks whether the roughness of an unseen material is
recognised.

Pipelines: ``static`` = the PHAC-1 static features of paper 004 (:class:`~hapticlearn.features.PHACStaticFeatures`,
modern mode, one BioTac, no gripper: PDC, PAC spectral moments, TAC, TDC time constant, electrode PCA
polynomials) → random forest; ``minirocket`` = MiniRocket on the 22 DC channels resampled
to 200 points (4000 kernels; 1000 in fast mode) → ridge. Fast mode: 8 trials per material, one repeat.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import clone

from ..evaluation import LeaveOneObjectOut, WithinObjectTrialSplit, score_single, split_manifest
from ..features import PHACStaticFeatures
from ..models import make_classifier
from ..utils import logger, progress, run_record, write_json
from ._registry import check_out_dir, register

__all__ = ["run"]

DATASET = "biotac-slide-20mat"
N_TIMEPOINTS = 200


def _load(data, fast: bool):
    from ..datasets import load_biotac_slide

    trials = range(1, 9) if fast else None
    if data is None:
        return load_biotac_slide(trials=trials)
    data = Path(data)
    return load_biotac_slide(data.parent if data.name == DATASET else data, trials=trials)


def _evaluate(model, X, y, splits, classes, desc: str) -> dict[str, Any]:
    folds, preds, trues = [], [], []
    for train, test in progress(splits, desc=desc):
        fitted = clone(model).fit(X[train], y[train])
        pred = fitted.predict(X[test])
        folds.append(float(np.mean(pred == y[test])))
        preds.append(pred)
        trues.append(y[test])
    scores = score_single(np.concatenate(trues), np.concatenate(preds), labels=classes)
    return {
        "accuracy_per_fold": folds,
        "mean_accuracy": float(np.mean(folds)),
        "std_accuracy": float(np.std(folds)),
        "macro_f1_pooled": scores["f1"]["macro"],
        "confusion": scores["confusion"],
    }


@register(
    "gao2020",
    paper="Gao et al. 2020, BioTac sliding on 20 materials",
    description="material classification from raw BioTac slides: static features and MiniRocket; honest about splits",
    default_data=DATASET,
)
def run(out_dir: str | Path, *, data: str | Path | None = None, fast: bool = False, seed: int = 0) -> dict[str, Any]:
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    trials = _load(data, fast)
    groups = trials.groups
    n_repeats = 1 if fast else 3
    t0 = time.perf_counter()
    # the PHAC-1 static features of paper 004 (modern mode: one BioTac, no gripper on this rig)
    X_static = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit_transform(trials)
    X_raw = trials.to_array(["slide"], ["biotac0"], n_timepoints=N_TIMEPOINTS)
    feature_s = time.perf_counter() - t0
    pipelines = {
        "static": (make_classifier("random_forest", random_state=seed, n_estimators=100 if fast else 300), X_static),
        "minirocket": (make_classifier("minirocket", random_state=seed, n_kernels=1000 if fast else 4000), X_raw),
    }
    tasks = {
        "material": (WithinObjectTrialSplit((1, 4), n_repeats=n_repeats, random_state=seed), True),
        "roughness": (LeaveOneObjectOut(), False),
    }
    config = {
        "reproduction": "gao2020",
        "dataset": DATASET,
        "data": data,
        "fast": fast,
        "n_trials": len(trials),
        "n_timepoints": N_TIMEPOINTS,
        "protocols": {k: type(v[0]).__name__ for k, v in tasks.items()},
    }
    results: dict[str, Any] = run_record(config, seed)
    results["note"] = (
        "One physical sample per material: an object-disjoint split is impossible for the material task. Material "
        "accuracy is measured with a within-object trial split (1:4, objects straddle train and test) and describes "
        "new touches of known samples, not unseen materials. Roughness is evaluated leave-one-material-out "
        "(object-disjoint)."
    )
    results["tasks"] = {}
    for task, (splitter, overlap) in tasks.items():
        y, classes = trials.labels(task)
        y = y.astype(str)
        classes = np.asarray([str(c) for c in classes])
        entry: dict[str, Any] = {
            "protocol": splitter.protocol,
            "object_overlap": overlap,
            "n_classes": len(classes),
            "chance": float(np.max(np.unique(y, return_counts=True)[1]) / len(y)),
            "pipelines": {},
        }
        splits = list(splitter.split(X_static, y, groups))  # the same folds for every pipeline
        entry["split_manifest"] = split_manifest(splitter, groups=groups, folds=splits)
        for name, (model, X) in pipelines.items():
            t1 = time.perf_counter()
            res = _evaluate(model, X, y, splits, classes, desc=f"{task}/{name}")
            res["wall_s"] = round(time.perf_counter() - t1, 2)
            entry["pipelines"][name] = res
            logger.info("gao2020 %s/%s: accuracy %.3f", task, name, res["mean_accuracy"])
        results["tasks"][task] = entry
    results["feature_wall_s"] = round(feature_s, 2)
    results["summary"] = {
        f"{task}/{name}": round(v["mean_accuracy"], 3)
        for task, e in results["tasks"].items()
        for name, v in e["pipelines"].items()
    }
    results["summary"]["note"] = "material: within-object split (objects straddle); roughness: leave-one-material-out"
    write_json(out_dir / "results.json", results)
    return results
