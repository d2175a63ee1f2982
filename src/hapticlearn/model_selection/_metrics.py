"""Metrics of the papers: per-label scores, averaged F1s, AUC, exact match across tasks, bootstrap CIs over objects.

Thin, tested wrappers over :mod:`sklearn.metrics` that return plain dicts (JSON-ready), plus the two things
scikit-learn lacks: exact-match accuracy across several single-label tasks (paper 000's "precision matching") and
confidence intervals that resample *test objects*, not trials (trials of one object are not independent).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from sklearn import metrics as skm
from sklearn.utils import check_random_state

__all__ = [
    "accuracy",
    "bootstrap_ci",
    "confusion",
    "exact_match_accuracy",
    "f1_summary",
    "hamming_loss",
    "per_label_auc",
    "per_label_scores",
    "score_multilabel",
    "score_single",
]


def _check_pair(y_true, y_pred, *, ndim: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    if y_true.shape != y_pred.shape:
        raise ValueError(f"y_true has shape {y_true.shape} but y_pred has {y_pred.shape}")
    if ndim is not None and y_true.ndim != ndim:
        raise ValueError(f"expected {ndim}-D labels, got shape {y_true.shape}")
    if not len(y_true):
        raise ValueError("no samples to score")
    return y_true, y_pred


def per_label_scores(y_true, y_pred, *, labels=None) -> dict[str, dict[str, float]]:
    """Precision, recall, F1 and support per label of a 0/1 matrix ``(n_samples, n_labels)``.

    A label with no predicted (or no true) positives gets precision (or recall) 0, as in scikit-learn
    with ``zero_division=0``.
    """
    y_true, y_pred = _check_pair(y_true, y_pred, ndim=2)
    names = [str(x) for x in labels] if labels is not None else [str(i) for i in range(y_true.shape[1])]
    if len(names) != y_true.shape[1]:
        raise ValueError(f"{len(names)} label names for {y_true.shape[1]} label columns")
    p, r, f, s = skm.precision_recall_fscore_support(y_true, y_pred, average=None, zero_division=0)
    return {
        n: {"precision": float(a), "recall": float(b), "f1": float(c), "support": int(d)}
        for n, a, b, c, d in zip(names, p, r, f, s)
    }


def f1_summary(y_true, y_pred) -> dict[str, float]:
    """Macro, micro, weighted and sample-averaged F1 of a 0/1 label matrix."""
    y_true, y_pred = _check_pair(y_true, y_pred, ndim=2)
    return {
        avg: float(skm.f1_score(y_true, y_pred, average=avg, zero_division=0))
        for avg in ("macro", "micro", "weighted", "samples")
    }


def per_label_auc(y_true, y_score, *, labels=None) -> dict[str, float | None]:
    """ROC AUC per label; ``None`` where a label has only one class in ``y_true`` (AUC undefined)."""
    y_true, y_score = _check_pair(y_true, y_score, ndim=2)
    names = [str(x) for x in labels] if labels is not None else [str(i) for i in range(y_true.shape[1])]
    out: dict[str, float | None] = {}
    for j, name in enumerate(names):
        col = y_true[:, j]
        out[name] = None if len(np.unique(col)) < 2 else float(skm.roc_auc_score(col, y_score[:, j]))
    return out


def hamming_loss(y_true, y_pred) -> float:
    """Fraction of wrong label entries."""
    y_true, y_pred = _check_pair(y_true, y_pred)
    return float(skm.hamming_loss(y_true, y_pred))


def accuracy(y_true, y_pred) -> float:
    """Fraction of samples whose label is right (single-label) or whose label set is exactly right (multilabel)."""
    y_true, y_pred = _check_pair(y_true, y_pred)
    return float(skm.accuracy_score(y_true, y_pred))


def exact_match_accuracy(y_true: Mapping[str, np.ndarray], y_pred: Mapping[str, np.ndarray]) -> float:
    """Fraction of samples right in *every* task at once (paper 000's "precision matching").

    ``y_true`` and ``y_pred`` map task name → labels of the same samples.
    """
    if set(y_true) != set(y_pred):
        raise ValueError(f"tasks differ: true {sorted(y_true)} vs predicted {sorted(y_pred)}")
    if not y_true:
        raise ValueError("no tasks to match")
    ok = None
    for task in y_true:
        t, p = _check_pair(y_true[task], y_pred[task])
        hit = (t == p) if t.ndim == 1 else (t == p).all(axis=1)
        if ok is not None and hit.shape != ok.shape:
            raise ValueError(f"task {task!r} has {len(hit)} samples, others {len(ok)}")
        ok = hit if ok is None else ok & hit
    return float(np.mean(ok))


def confusion(y_true, y_pred, *, labels=None) -> dict:
    """Confusion matrix (rows: true, columns: predicted) with its class order."""
    y_true, y_pred = _check_pair(y_true, y_pred, ndim=1)
    labels = np.asarray(labels) if labels is not None else np.unique(np.concatenate([y_true, y_pred]))
    return {"labels": labels.tolist(), "matrix": skm.confusion_matrix(y_true, y_pred, labels=labels).tolist()}


def bootstrap_ci(
    metric: Callable[[np.ndarray, np.ndarray], float],
    y_true,
    y_pred,
    groups,
    *,
    n_boot: int = 1000,
    level: float = 0.95,
    random_state=0,
    with_groups: bool = False,
) -> dict[str, float]:
    """Percentile bootstrap CI of ``metric`` that resamples **test objects** with replacement.

    Each replicate draws as many objects as there are, with replacement, and takes all their trials;
    replicates where ``metric`` is undefined (raises ``ValueError``) are dropped and counted. With
    ``with_groups=True`` the metric is called as ``metric(y_true, y_pred, groups)``, each drawn copy of an
    object under its own id (for metrics averaged by object). This is the project's one CI function.
    """
    y_true, y_pred = _check_pair(y_true, y_pred)
    groups = np.asarray(groups)
    if len(groups) != len(y_true):
        raise ValueError(f"groups has {len(groups)} entries for {len(y_true)} samples")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    objects = np.unique(groups)
    members = [np.flatnonzero(groups == o) for o in objects]
    rng = check_random_state(random_state)
    values = []
    for _ in range(n_boot):
        pick = rng.randint(0, len(objects), size=len(objects))
        idx = np.concatenate([members[i] for i in pick])
        args = (np.repeat(np.arange(len(pick)), [len(members[i]) for i in pick]),) if with_groups else ()
        try:
            values.append(float(metric(y_true[idx], y_pred[idx], *args)))
        except ValueError:
            continue
    if not values:
        raise ValueError("the metric was undefined on every bootstrap replicate")
    alpha = (1 - level) / 2
    return {
        "estimate": float(metric(y_true, y_pred, *((groups,) if with_groups else ()))),
        "low": float(np.quantile(values, alpha)),
        "high": float(np.quantile(values, 1 - alpha)),
        "level": level,
        "n_boot": len(values),
        "n_objects": len(objects),
    }


def score_multilabel(y_true, y_pred, y_score=None, *, labels=None) -> dict:
    """Every multilabel metric in one JSON-ready dict."""
    out = {
        "per_label": per_label_scores(y_true, y_pred, labels=labels),
        "f1": f1_summary(y_true, y_pred),
        "hamming_loss": hamming_loss(y_true, y_pred),
        "exact_match": accuracy(y_true, y_pred),
    }
    if y_score is not None:
        out["auc"] = per_label_auc(y_true, y_score, labels=labels)
    return out


def score_single(y_true, y_pred, *, labels=None) -> dict:
    """Accuracy, macro/weighted F1, per-class scores and the confusion matrix of a single-label task."""
    y_true, y_pred = _check_pair(y_true, y_pred, ndim=1)
    labels = np.asarray(labels) if labels is not None else np.unique(np.concatenate([y_true, y_pred]))
    p, r, f, s = skm.precision_recall_fscore_support(y_true, y_pred, labels=labels, zero_division=0)
    return {
        "accuracy": accuracy(y_true, y_pred),
        "f1": {
            avg: float(skm.f1_score(y_true, y_pred, labels=labels, average=avg, zero_division=0))
            for avg in ("macro", "weighted")
        },
        "per_label": {
            str(c): {"precision": float(a), "recall": float(b), "f1": float(d), "support": int(e)}
            for c, a, b, d, e in zip(labels, p, r, f, s)
        },
        "confusion": confusion(y_true, y_pred, labels=labels),
    }
