"""Kerzel et al. 2019 (paper 003): NICO haptic object classification with CNN, LSTM and MLP.

The three channel-group CNNs (position, current, tactile) and the CNN / LSTM / MLP on all eight channels,
10-fold cross-validation with an 80/10/10 split (one ninth of every training fold stops early),
accuracy and confusion matrices beside the published figures. The class *is* the object here (16 objects,
100 squeezes each), so the folds split squeezes, not objects, exactly as in the paper.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..utils import progress, run_record, write_json
from ._registry import check_out_dir, register

PUBLISHED = {
    "position": 0.253,
    "current": 0.525,
    "tactile": 0.476,
    "cnn": 0.666,
    "lstm": 0.598,
    "mlp": 0.534,
}
PUBLISHED_STD = {"position": 0.022, "current": 0.038, "tactile": 0.022, "cnn": 0.029, "lstm": 0.058, "mlp": 0.021}


#: training settings of the full mode; the paper stops on validation accuracy with patience 50
TRAINING = {"max_epochs": 150, "patience": 20}


def _models(fast: bool, seed: int) -> dict[str, Any]:
    from ..models.torch import NicoCNNClassifier, NicoLSTMClassifier, NicoMLPClassifier

    common = {**TRAINING, "max_epochs": 2 if fast else TRAINING["max_epochs"], "random_state": seed}
    return {
        "position": NicoCNNClassifier(channels="position", **common),
        "current": NicoCNNClassifier(channels="current", **common),
        "tactile": NicoCNNClassifier(channels="tactile", **common),
        "cnn": NicoCNNClassifier(**common),
        "lstm": NicoLSTMClassifier(**common),
        "mlp": NicoMLPClassifier(**common),
    }


@register(
    "kerzel2019",
    paper="003 Kerzel et al. 2019, NICO haptic object classification",
    description="channel-group CNNs and CNN/LSTM/MLP, 10-fold CV on the simulated NICO preset",
    default_data="simulated NICO preset",
)
def run(out_dir, *, data=None, fast: bool = False, seed: int = 0, models: tuple[str, ...] | None = None) -> dict:
    """Run the reproduction into ``out_dir``; ``fast`` uses the tiny preset, 2 folds and 2 epochs."""
    from sklearn.base import clone
    from sklearn.metrics import confusion_matrix
    from sklearn.model_selection import StratifiedKFold

    from ..evaluation import split_manifest
    from ._neural_data import load_nico_arrays

    if data is not None:
        raise ValueError("kerzel2019 runs on the simulated NICO preset; --data is not supported yet")
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    start = time.perf_counter()
    loaded = load_nico_arrays("tiny" if fast else "default", random_state=seed)
    X, y = loaded["X"], loaded["y"]
    classes = sorted(np.unique(y).tolist())
    n_splits = 2 if fast else 10
    folds = list(StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=seed).split(X, y))
    estimators = _models(fast, seed)
    if models is not None:
        estimators = {k: v for k, v in estimators.items() if k in models}
    table: dict[str, Any] = {}
    for name, template in progress(list(estimators.items()), desc="kerzel2019 models"):
        accs, n_epochs, cm = [], [], np.zeros((len(classes), len(classes)), dtype=int)
        for train, test in folds:
            est = clone(template).set_params(classes=classes).fit(X[train], y[train])
            n_epochs.append(est.n_epochs_)
            pred = est.predict(X[test])
            accs.append(float(np.mean(pred == y[test])))
            cm += confusion_matrix(y[test], pred, labels=classes)
        table[name] = {
            "accuracy_mean": float(np.mean(accs)),
            "accuracy_std": float(np.std(accs)),
            "folds": accs,
            "published_accuracy": PUBLISHED[name],
            "published_std": PUBLISHED_STD[name],
            "n_parameters": int(est.n_parameters_),
            "n_epochs": n_epochs,
            "confusion_matrix": cm.tolist(),
        }
    summary = {
        name: {"ours": round(row["accuracy_mean"], 3), "published": row["published_accuracy"]}
        for name, row in table.items()
    }
    results = {
        **run_record(
            {
                "fast": fast,
                "n_splits": n_splits,
                "n_cases": int(len(X)),
                "models": list(estimators),
                "training": {k: getattr(template, k) for k in ("max_epochs", "patience", "batch_size", "optimizer")},
            },
            seed,
        ),
        "reproduction": "kerzel2019",
        "data": loaded["source"],
        "split": f"{n_splits}-fold stratified CV over squeezes (classes are objects); 1/9 of each training fold "
        "for early stopping (the paper's 80/10/10)",
        "object_overlap": True,
        "split_manifest": split_manifest(
            None, groups=y, folds=folds
        ),  # the classes are the objects: every object has squeezes on both sides by design
        "classes": classes,
        "results": table,
        "summary": summary,
        "wall_time_s": time.perf_counter() - start,
    }
    write_json(out_dir / "results.json", results, overwrite=False)
    return results
