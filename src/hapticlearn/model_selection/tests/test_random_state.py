"""Seeded splitters take ``random_state`` as scikit-learn does: an int, None or a RandomState."""

import numpy as np
import pytest

from hapticlearn.model_selection import (
    CategoryCoveringObjectSplit,
    ObjectGroupKFold,
    TrainValTestObjectSplit,
    WithinObjectTrialSplit,
    bootstrap_ci,
)

GROUPS = np.repeat([f"o{i}" for i in range(12)], 3)
Y = np.repeat(np.arange(12) % 3, 3)


def _folds(splitter):
    return [(tr.tolist(), te.tolist()) for tr, te in splitter.split(None, Y, GROUPS)]


@pytest.mark.parametrize(
    "make",
    [
        lambda rs: ObjectGroupKFold(3, random_state=rs),
        lambda rs: CategoryCoveringObjectSplit(test_size=0.3, n_repeats=2, random_state=rs),
        lambda rs: WithinObjectTrialSplit((1, 2), n_repeats=2, random_state=rs),
        lambda rs: TrainValTestObjectSplit(val_size=0.2, test_size=0.2, random_state=rs),
    ],
)
def test_int_and_randomstate_seed_alike(make):
    assert _folds(make(7)) == _folds(make(np.random.RandomState(7)))
    assert _folds(make(7)) == _folds(make(7))
    assert _folds(make(7)) != _folds(make(8))
    assert len(_folds(make(None))) == len(_folds(make(7)))


def test_bootstrap_ci_by_object_takes_a_randomstate_and_groups():
    t = np.array([1, 1, 0, 0, 1, 0])
    p = np.array([1, 0, 0, 0, 1, 1])
    g = np.array(["a", "a", "b", "b", "c", "c"])
    a = bootstrap_ci(lambda x, y: float(np.mean(x == y)), t, p, g, n_boot=200, random_state=3)
    b = bootstrap_ci(lambda x, y: float(np.mean(x == y)), t, p, g, n_boot=200, random_state=np.random.RandomState(3))
    assert a == b and a["estimate"] == pytest.approx(4 / 6) and a["low"] <= a["estimate"] <= a["high"]
    seen = []
    bootstrap_ci(lambda x, y, groups: seen.append(len(set(groups))) or 0.0, t, p, g, n_boot=5, with_groups=True)
    assert seen[:1] == [3] and all(n == 3 for n in seen)  # every drawn copy of an object under its own id
