"""Tiny recorded corpora for the exploration tests: one informative source among noise, objects held out."""

from __future__ import annotations

import numpy as np
import pytest

from hapticlearn import MultimodalArrays
from hapticlearn.evaluation import TaskData


def make_toy(n_objects: int = 12, n_cases: int = 2, n_classes: int = 3, seed: int = 0, signal: float = 3.0):
    """Cases of ``n_objects`` objects: ``noise`` says nothing, ``weak`` a little, ``strong`` (2 touches) a lot."""
    rng = np.random.default_rng(seed)
    objects = np.repeat([f"obj{i:02d}" for i in range(n_objects)], n_cases)
    y = np.repeat(np.arange(n_objects) % n_classes, n_cases)
    n = len(y)
    onehot = np.eye(n_classes)[y]
    X = MultimodalArrays({
        "noise": rng.normal(size=(n, 1, 4)),
        "weak": (0.6 * signal * onehot + rng.normal(size=(n, n_classes)))[:, None, :],
        "strong": signal * onehot[:, None, :] + rng.normal(size=(n, 2, n_classes)),
    })
    classes = np.array([f"c{k}" for k in range(n_classes)], dtype=object)
    labels = classes[y]
    return TaskData(X, labels, classes, objects, np.array([f"case{i}" for i in range(n)], dtype=object))


@pytest.fixture
def toy():
    return make_toy()
