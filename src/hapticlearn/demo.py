"""The end-to-end demo: synthetic corpus → features → classifier → object-held-out split → report."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.ensemble import RandomForestClassifier
from sklearn.metrics import accuracy_score, confusion_matrix, precision_recall_fscore_support
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from .evaluation import object_train_test_split
from .features import ChannelStatistics
from .sim import simulate
from .utils import logger, sys_info, write_json

__all__ = ["run_demo"]


def run_demo(
    out_dir: str | Path, *, seed: int = 0, n_objects: int = 32, n_trials: int = 4, overwrite: bool = False
) -> dict[str, Any]:
    """Run the demo and write ``report.json`` and ``confusion_matrix.png`` into ``out_dir``.

    The corpus is a small PHAC-2-like simulation (:func:`hapticlearn.sim.simulate`, preset ``"phac"``:
    PR2 with two BioTacs, five EPs). The material family is predicted for objects the model never
    touched (25 % of objects held out; every family with at least two objects is present in test).
    Returns the report.
    """
    start = time.perf_counter()
    out = Path(out_dir)
    report_path = out / "report.json"
    if report_path.exists() and not overwrite:
        raise FileExistsError(f"{report_path} exists; pass overwrite=True to replace it")
    out.mkdir(parents=True, exist_ok=True)
    trials = simulate("phac", n_objects=n_objects, n_trials=n_trials, random_state=seed, verbose=False)
    y, classes = trials.labels("material")
    train, test = object_train_test_split(trials.groups, test_size=0.25, stratify=y, random_state=seed)
    logger.info("demo: %d train trials, %d test trials", len(train), len(test))
    model = make_pipeline(ChannelStatistics(), StandardScaler(), RandomForestClassifier(200, random_state=seed))
    model.fit(trials[train], y[train])
    pred = model.predict(trials[test])
    p, r, f1, support = precision_recall_fscore_support(y[test], pred, labels=classes, zero_division=0)
    cm = confusion_matrix(y[test], pred, labels=classes)
    report = {
        "task": "material",
        "split": "object-held-out (25 % of objects, stratified by material)",
        "data": "hapticlearn.sim.simulate('phac'): simulated PR2 + BioTac corpus",
        "n_train_objects": int(len(np.unique(trials.groups[train]))),
        "n_test_objects": int(len(np.unique(trials.groups[test]))),
        "n_train_trials": int(len(train)),
        "n_test_trials": int(len(test)),
        "accuracy": float(accuracy_score(y[test], pred)),
        "chance": 1 / len(np.unique(y)),  # uniform guessing over the classes
        "majority": float(np.max(np.unique(y[test], return_counts=True)[1]) / len(test)),  # the largest test class
        "per_class": {
            str(c): {"precision": float(p[i]), "recall": float(r[i]), "f1": float(f1[i]), "support": int(support[i])}
            for i, c in enumerate(classes)
        },
        "classes": [str(c) for c in classes],
        "confusion_matrix": cm.tolist(),
        "train_objects": sorted(map(str, np.unique(trials.groups[train]))),
        "test_objects": sorted(map(str, np.unique(trials.groups[test]))),
        "config": {
            "seed": seed,
            "n_objects": n_objects,
            "n_trials": n_trials,
            "pipeline": [type(s).__name__ for s in model.named_steps.values()],
        },
        "versions": sys_info(),
        "leaky": False,
    }
    report["figure"] = _plot_confusion(cm, classes, out / "confusion_matrix.png")
    report["wall_time_s"] = round(time.perf_counter() - start, 3)
    write_json(report_path, report, overwrite=overwrite)
    return report


def _plot_confusion(cm: np.ndarray, classes, path: Path) -> str | None:
    """The test confusion matrix (normalised per true class, counts in the cells) via :mod:`hapticlearn.plotting`."""
    try:
        from .plotting import plot_confusion_matrix, save_figure
        from .plotting._base import pyplot

        pyplot()
    except ImportError:
        logger.warning("matplotlib not installed (pip install 'hapticlearn[plot]'); no confusion-matrix figure")
        return None
    fig = plot_confusion_matrix(cm, classes, title=f"Material of unfelt objects ({int(cm.sum())} test trials, "
                                "simulated data)")
    return save_figure(fig, path).name
