"""Scorers of :class:`~hapticlearn.evaluation.Evaluation`: name -> function of true and predicted labels.

A scorer is ``fn(y_true, y_pred, classes, groups) -> float | dict[label, float]``. A dict gives one value per
label or output (one row each in the results table) and its mean over labels is the headline row (label ``""``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from sklearn import metrics as skm

__all__ = ["DEFAULT_SCORING", "SCORERS", "aligned", "check_scoring", "score"]

Scorer = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], "float | dict[str, float]"]


def aligned(y_true, y_pred) -> tuple[np.ndarray, np.ndarray]:
    """True and predicted labels as arrays, integer predictions in the labels' dtype (fold files store JSON)."""
    yt, yp = np.asarray(y_true), np.asarray(y_pred)
    if yt.dtype != yp.dtype and yt.dtype.kind in "iub":
        yp = yp.astype(yt.dtype)
    return yt, yp


def _per_column(fn) -> Scorer:
    def scorer(y_true, y_pred, classes, groups):
        return {str(c): float(fn(y_true[:, j], y_pred[:, j])) for j, c in enumerate(classes)}

    return scorer


def _binary_counts(a, b) -> tuple[int, int, int]:
    """True positives, true and predicted positives of 0/1 labels (numpy: bootstrap CIs call it thousands of times)."""
    a, b = np.asarray(a).astype(bool), np.asarray(b).astype(bool)
    return int((a & b).sum()), int(a.sum()), int(b.sum())


def _ratio(num: float, den: float) -> float:
    return float(num / den) if den else 0.0  # scikit-learn's zero_division=0


def _f1_positive(a, b) -> float:
    tp, t, p = _binary_counts(a, b)
    return _ratio(2 * tp, t + p)


def _precision_positive(a, b) -> float:
    tp, _, p = _binary_counts(a, b)
    return _ratio(tp, p)


def _recall_positive(a, b) -> float:
    tp, t, _ = _binary_counts(a, b)
    return _ratio(tp, t)


def _accuracy(a, b) -> float:
    return float(np.mean(np.asarray(a) == np.asarray(b)))


def _f1_classes(a, b, average: str) -> float:
    """Macro or support-weighted F1 over the classes in ``a`` or ``b`` (scikit-learn's, ``zero_division=0``)."""
    a, b = np.asarray(a), np.asarray(b)
    classes = np.unique(np.concatenate([a, b]))
    f1 = np.array([_f1_positive(a == c, b == c) for c in classes])
    if average == "macro":
        return float(f1.mean())
    return float(np.average(f1, weights=[np.sum(a == c) for c in classes]))


def _f1_by_object(y_true, y_pred, classes, groups) -> float:
    """Paper 004's average: F1 of each test trial's adjective set, averaged within each object, then over objects."""
    per_trial = _sample_f1(y_true.astype(int), y_pred.astype(int))
    objects = np.unique(groups)
    return float(np.mean([per_trial[groups == o].mean() for o in objects]))


def _sample_f1(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    tp = (t & p).sum(axis=1)
    denom = t.sum(axis=1) + p.sum(axis=1)
    return np.where(denom > 0, 2 * tp / np.maximum(denom, 1), 1.0)


def _exact_match(y_true, y_pred, classes, groups) -> float:
    same = y_true == y_pred
    return float(np.mean(same if same.ndim == 1 else same.all(axis=1)))


def _exact_match_per_head(y_true, y_pred, classes, groups) -> dict[str, float]:
    """Exact match within each head: labels named ``head__label`` form a block scored on its own (paper 000).

    A label without ``__`` is a head of its own (its exact match is its accuracy).
    """
    heads = np.asarray([str(c).split("__", 1)[0] for c in classes])
    return {h: _exact_match(y_true[:, heads == h], y_pred[:, heads == h], classes, groups) for h in np.unique(heads)}


def _one_d(fn) -> Scorer:
    return lambda y_true, y_pred, classes, groups: float(fn(y_true, y_pred))


SCORERS: dict[str, dict[str, Scorer]] = {
    "single": {
        "accuracy": _one_d(_accuracy),
        "balanced_accuracy": _one_d(skm.balanced_accuracy_score),
        "f1_macro": _one_d(lambda a, b: _f1_classes(a, b, "macro")),
        "f1_weighted": _one_d(lambda a, b: _f1_classes(a, b, "weighted")),
    },
    "binary": {  # one label of a multilabel task evaluated on its own splits
        "f1": _one_d(_f1_positive),
        "precision": _one_d(_precision_positive),
        "recall": _one_d(_recall_positive),
        "accuracy": _one_d(_accuracy),
    },
    "multilabel": {
        "f1": _per_column(_f1_positive),
        "f1_by_object": _f1_by_object,
        "exact_match": _exact_match,
        "exact_match_per_head": _exact_match_per_head,
        "hamming": lambda t, p, c, g: float(np.mean(t != p)),
    },
    "multioutput": {
        "accuracy": _per_column(_accuracy),
        "f1_weighted": _per_column(lambda a, b: _f1_classes(a, b, "weighted")),
        "exact_match": _exact_match,
    },
}
SCORERS["graded"] = SCORERS["single"]

#: Scoring used when an Evaluation names none, by kind.
DEFAULT_SCORING: dict[str, tuple[str, ...]] = {
    "single": ("accuracy", "f1_macro"),
    "graded": ("accuracy", "f1_weighted"),
    "binary": ("f1", "precision", "recall"),
    "multilabel": ("f1", "f1_by_object", "exact_match"),
    "multioutput": ("accuracy", "f1_weighted", "exact_match"),
}


def check_scoring(scoring, kind: str) -> tuple[str, ...]:
    """The scorer names for ``kind``; unknown names are refused with the valid ones listed."""
    names = DEFAULT_SCORING[kind] if scoring is None else ((scoring,) if isinstance(scoring, str) else tuple(scoring))
    unknown = [n for n in names if n not in SCORERS[kind]]
    if unknown:
        raise ValueError(f"scoring {unknown} is not defined for {kind} targets; choose from {sorted(SCORERS[kind])}")
    return names


def score(name: str, kind: str, y_true, y_pred, classes, groups) -> dict[str, float]:
    """``{label: value}`` of one scorer, the mean over labels under ``""`` (a plain float is ``{"": value}``)."""
    value = SCORERS[kind][name](np.asarray(y_true), np.asarray(y_pred), np.asarray(classes), np.asarray(groups))
    if isinstance(value, dict):
        return {"": float(np.mean(list(value.values()))), **value}
    return {"": float(value)}
