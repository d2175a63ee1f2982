"""Every metric against values computed by hand on tiny inputs."""

import numpy as np
import pytest

from hapticlearn.model_selection import (
    accuracy,
    bootstrap_ci,
    confusion,
    exact_match_accuracy,
    f1_summary,
    hamming_loss,
    per_label_auc,
    per_label_scores,
    score_multilabel,
    score_single,
)

YT = np.array([[1, 0], [1, 1], [0, 1], [0, 0]])
YP = np.array([[1, 1], [0, 1], [0, 1], [1, 0]])


def test_per_label_scores_by_hand():
    s = per_label_scores(YT, YP, labels=["hard", "soft"])
    # hard: TP 1, FP 1, FN 1; soft: TP 2, FP 1, FN 0
    assert s["hard"] == {"precision": 0.5, "recall": 0.5, "f1": 0.5, "support": 2}
    assert s["soft"]["precision"] == pytest.approx(2 / 3)
    assert s["soft"]["recall"] == 1.0 and s["soft"]["f1"] == pytest.approx(0.8) and s["soft"]["support"] == 2


def test_f1_averages_by_hand():
    f = f1_summary(YT, YP)
    assert f["macro"] == pytest.approx(0.65)
    assert f["weighted"] == pytest.approx(0.65)
    assert f["micro"] == pytest.approx(2 * 0.6 * 0.75 / 1.35)  # P 3/5, R 3/4
    assert f["samples"] == pytest.approx((2 / 3 + 2 / 3 + 1 + 0) / 4)


def test_hamming_accuracy_auc_by_hand():
    assert hamming_loss(YT, YP) == pytest.approx(3 / 8)
    assert accuracy(YT, YP) == pytest.approx(0.25)  # only sample 3 has the exact label set
    scores = np.array([[0.9, 0.1], [0.4, 0.2], [0.5, 0.3], [0.1, 0.4]])
    auc = per_label_auc(np.column_stack([YT[:, 0], [1, 1, 1, 1]]), scores, labels=["a", "b"])
    assert auc == {"a": 0.75, "b": None}  # 3 of 4 positive/negative pairs ordered; b has one class
    assert accuracy(["a", "b", "c", "a"], ["a", "b", "b", "b"]) == 0.5


def test_exact_match_across_tasks_by_hand():
    true = {"material": np.array(["a", "b", "c", "a"]), "hard": np.array([0, 1, 1, 0])}
    pred = {"material": np.array(["a", "b", "b", "a"]), "hard": np.array([0, 0, 1, 0])}
    assert exact_match_accuracy(true, pred) == 0.5  # right in both tasks: samples 1 and 4
    with pytest.raises(ValueError, match="tasks differ"):
        exact_match_accuracy(true, {"material": pred["material"]})


def test_confusion_and_single_summary_by_hand():
    c = confusion(["a", "a", "b", "c"], ["a", "b", "b", "a"], labels=["a", "b", "c"])
    assert c == {"labels": ["a", "b", "c"], "matrix": [[1, 1, 0], [0, 1, 0], [1, 0, 0]]}
    s = score_single(np.array(["a", "a", "b", "c"]), np.array(["a", "b", "b", "a"]), labels=["a", "b", "c"])
    assert s["accuracy"] == 0.5
    # a: P 1/2 R 1/2 F1 1/2; b: P 1/2 R 1 F1 2/3; c: 0
    assert s["f1"]["macro"] == pytest.approx((0.5 + 2 / 3 + 0) / 3)
    assert s["f1"]["weighted"] == pytest.approx((0.5 * 2 + 2 / 3 * 1 + 0) / 4)
    m = score_multilabel(YT, YP, YP * 0.9, labels=["hard", "soft"])
    assert m["hamming_loss"] == pytest.approx(3 / 8) and set(m) == {
        "per_label",
        "f1",
        "hamming_loss",
        "exact_match",
        "auc",
    }


def test_bootstrap_resamples_objects_not_trials():
    # object A: 3 trials right; object B: 1 trial wrong. Object replicates give 0, 0.75 or 1 only.
    yt = np.array([1, 1, 1, 1])
    yp = np.array([1, 1, 1, 0])
    ci = bootstrap_ci(accuracy, yt, yp, ["A", "A", "A", "B"], n_boot=400, random_state=0)
    assert ci["estimate"] == 0.75 and ci["low"] == 0.0 and ci["high"] == 1.0 and ci["n_objects"] == 2
    same = bootstrap_ci(accuracy, yt, yt, ["A", "A", "B", "B"], n_boot=50)
    assert same["low"] == same["high"] == 1.0
    with pytest.raises(ValueError, match="groups"):
        bootstrap_ci(accuracy, yt, yp, ["A"])


def test_shape_errors():
    with pytest.raises(ValueError, match="shape"):
        per_label_scores(YT, YP[:, :1])
    with pytest.raises(ValueError, match="2-D"):
        f1_summary([1, 0], [1, 0])
