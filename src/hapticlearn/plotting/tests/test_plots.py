"""Plots of scores, confusion matrices, per-label F1 and curves: golden values on small fixed inputs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("matplotlib")

from hapticlearn.plotting import (
    label_f1,
    plot_accuracy_vs_touches,
    plot_confusion,
    plot_confusion_matrix,
    plot_label_f1,
    plot_learning_curve,
    plot_scores,
    save_figure,
    score_table,
)


def _frame() -> pd.DataFrame:
    rows = []
    for pipeline, values in {"chance": [0.2, 0.3], "majority": [0.5, 0.5], "rf": [0.7, 0.8, 0.9]}.items():
        for fold, v in enumerate(values):
            rows.append({"task": "t", "data": "simulated", "pipeline": pipeline, "fold": fold, "metric": "accuracy",
                         "label": "", "value": v})
            rows.append({"task": "t", "data": "simulated", "pipeline": pipeline, "fold": fold, "metric": "f1_macro",
                         "label": "", "value": v / 2})
    return pd.DataFrame(rows)


def _texts(fig) -> list[str]:
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def test_score_table_t_interval_over_folds():
    table = score_table(_frame()).set_index("pipeline")
    assert table.attrs["metric"] == "accuracy"  # the first metric is the headline
    rf = table.loc["rf"]
    assert rf["mean"] == pytest.approx(0.8)
    # t(0.975, 2) = 4.302653, std 0.1, n 3 -> half width 0.248414
    assert rf["ci_high"] - rf["mean"] == pytest.approx(4.302653 * 0.1 / np.sqrt(3), rel=1e-5)
    assert rf["n_folds"] == 3 and "over folds" in rf["ci"]
    assert table.loc["majority", "ci_low"] == pytest.approx(0.5)  # zero spread, zero width
    assert score_table(_frame(), metric="f1_macro").set_index("pipeline").loc["rf", "mean"] == pytest.approx(0.4)


def test_score_table_keeps_a_summary_ci():
    summary = pd.DataFrame({"pipeline": ["rf", "chance"], "metric": ["accuracy"] * 2, "label": ["", ""],
                            "mean": [0.8, 0.25], "ci_low": [0.6, 0.1], "ci_high": [0.9, 0.4], "n_folds": [3, 3]})
    table = score_table(summary).set_index("pipeline")
    assert table.loc["rf", ["ci_low", "ci_high"]].tolist() == [0.6, 0.9]
    assert "over test objects" in table.loc["rf", "ci"]


def test_score_table_errors_name_the_problem():
    with pytest.raises(ValueError, match="metric 'auc' is not in the table"):
        score_table(_frame(), metric="auc")
    two = pd.concat([_frame(), _frame().assign(task="u")])
    with pytest.raises(ValueError, match="several tasks"):
        score_table(two)
    with pytest.raises(ValueError, match="columns pipeline, metric and value"):
        score_table(pd.DataFrame({"x": [1]}))


def test_plot_scores_draws_baselines_as_lines_and_pipelines_as_points():
    fig = plot_scores(_frame(), published={"rf": 0.85})
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["rf"]  # baselines are lines, not rows
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "chance 0.250" in legend and "majority 0.500" in legend and "published" in legend
    vlines = [line.get_xdata()[0] for line in ax.get_lines() if len(set(line.get_xdata())) == 1
              and line.get_linestyle() in ("--", ":")]
    assert sorted(vlines) == pytest.approx([0.25, 0.5])
    assert "0.800" in _texts(fig)
    assert ax.get_title() == "t (simulated data): accuracy"
    with pytest.raises(ValueError, match="not in the table"):
        plot_scores(_frame(), published={"svm": 0.9})


def test_confusion_is_normalised_per_true_class_with_counts_and_a_colour_bar():
    fig = plot_confusion(["a", "a", "a", "b"], ["a", "b", "b", "b"], labels=["a", "b", "c"])
    texts = _texts(fig)
    assert texts[:3] == ["0.33\n1", "0.67\n2", "0.00\n0"]  # row a: 1 of 3 right
    assert texts[3:6] == ["0.00\n0", "1.00\n1", "0.00\n0"]
    assert texts[6:9] == ["—", "—", "—"]  # no true 'c': empty, not zeros
    assert len(fig.axes) == 2  # the matrix and its colour bar
    assert fig.axes[1].get_ylabel() == "fraction of the true class (row)"
    image = fig.axes[0].images[0]
    assert image.get_clim() == (0, 1)
    with pytest.raises(ValueError, match=r"labels \['z'\] occur"):
        plot_confusion(["a"], ["z"], labels=["a"])
    with pytest.raises(ValueError, match="square matrix"):
        plot_confusion_matrix(np.ones((2, 3)), ["a", "b"])


def test_confusion_labels_are_not_clipped(tmp_path):
    labels = ["middle_rough_fabric_long_name", "smooth", "very_very_long_label_for_wood"]
    fig = plot_confusion_matrix(np.array([[3, 1, 0], [0, 2, 0], [1, 0, 4]]), labels)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    fig_box = fig.get_window_extent(renderer)
    for tick in [*fig.axes[0].get_xticklabels(), *fig.axes[0].get_yticklabels()]:
        box = tick.get_window_extent(renderer)
        assert box.x0 >= fig_box.x0 - 1 and box.y0 >= fig_box.y0 - 1, tick.get_text()
    path = save_figure(fig, tmp_path / "cm.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*"))  # atomic: no temporary left


def test_label_f1_golden_values_and_plot():
    y_true = np.array([[1, 0], [1, 1], [0, 0], [0, 1]])
    y_pred = np.array([[1, 0], [0, 1], [0, 1], [0, 0]])
    table = label_f1(y_true, y_pred, ["soft", "rough"])
    assert table.loc["soft", "f1"] == pytest.approx(2 / 3)  # tp 1, 2 true, 1 predicted
    assert table.loc["rough", "f1"] == pytest.approx(0.5)  # tp 1, 2 true, 2 predicted
    assert table["support"].tolist() == [2, 2]
    assert table.loc["soft", "chance"] == pytest.approx(0.5)  # positive rate 0.5 -> 0.5 / (0.5 + 0.5)
    fig = plot_label_f1(table)
    assert "n=2" in _texts(fig)
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()] == ["soft", "rough"]
    assert "chance F1 (uniform guess)" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    with pytest.raises(ValueError, match="0/1 matrices"):
        label_f1(y_true, y_pred, ["one"])


def test_curves_draw_one_line_per_pipeline_and_the_baselines():
    fig = plot_accuracy_vs_touches([1, 2, 4], {"rf": [0.5, 0.6, 0.7]}, chance=0.2, majority=[0.3, 0.3, 0.3],
                                   low={"rf": [0.4, 0.5, 0.6]}, high={"rf": [0.6, 0.7, 0.8]})
    ax = fig.axes[0]
    assert [line.get_label() for line in ax.get_lines()] == ["rf", "chance", "majority"]
    assert ax.get_xlabel() == "touches per object at test"
    assert list(ax.get_lines()[1].get_ydata()) == [0.2, 0.2, 0.2]
    assert len(ax.collections) == 1  # the shaded interval
    assert plot_learning_curve([1, 5], {"a": [0.1, 0.2]}).axes[0].get_xlabel() == "training samples per object"
    with pytest.raises(ValueError, match="2 values for 3 x values"):
        plot_learning_curve([1, 2, 3], {"a": [0.1, 0.2]})


def test_confusion_of_many_classes_is_colour_only_and_bounded_in_size():
    labels = [f"object_{i:02d}" for i in range(30)]
    fig = plot_confusion_matrix(np.eye(30, dtype=int) * 2, labels)
    assert not fig.axes[0].texts and "more than 25 classes" in fig.axes[0].get_title()
    assert max(fig.get_size_inches()) <= 14.0
