"""An evaluation's warnings and report: never a silent drop, the numbers a person reads, the JSON kept exact."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("matplotlib")

from sklearn.dummy import DummyClassifier

from hapticlearn.evaluation import Evaluation, Results, write_results_report
from hapticlearn.evaluation._results import uncomputed_metric_warnings, unseen_class_warnings
from hapticlearn.model_selection import ObjectGroupKFold, ObjectStratifiedGroupKFold, WithinObjectTrialSplit


def test_unseen_class_warning_golden():
    y = np.array(["a", "a", "b", "b", "c"])
    folds = [(np.array([0, 2]), np.array([1, 3, 4])), (np.array([0, 1, 2, 4]), np.array([3]))]
    notes = unseen_class_warnings(y, folds, ["a", "b", "c"])
    assert len(notes) == 1 and notes[0].startswith("fold 0: test class(es) ['c'] never seen in training (1 test")
    multilabel = np.array([[1, 0], [1, 1], [0, 1]])
    notes = unseen_class_warnings(multilabel, [(np.array([0]), np.array([1, 2]))], ["soft", "hard"])
    assert notes and "['hard']" in notes[0]  # every positive of 'hard' is in test
    binary = np.array([0, 0, 1])  # one label on its own splits
    assert "positives of label ['soft']" in unseen_class_warnings(binary, [(np.array([0, 1]), np.array([2]))],
                                                                    [0, 1], "soft")[0]


def test_uncomputed_metric_warning_names_pipeline_metric_and_folds():
    frame = pd.DataFrame({"pipeline": ["rf", "rf", "rf"], "metric": ["auc", "auc", "accuracy"], "fold": [0, 1, 0],
                          "value": [np.nan, 0.5, 0.7]})
    assert uncomputed_metric_warnings(frame) == [
        "metric 'auc' could not be computed for pipeline 'rf' in fold(s) [0]; its mean is over the other folds"]


def test_group_kfold_that_hides_a_class_warns_and_the_report_says_so(tmp_path):
    # demo/material: 12 objects of 5 materials; plain group 3-fold puts both wood objects into one test fold
    results = Evaluation("demo/material", ObjectGroupKFold(3, random_state=0), out=tmp_path / "run").run(
        {"prior": DummyClassifier(strategy="prior")})
    assert any("never seen in training" in w and "'wood'" in w for w in results.warnings)
    saved = json.loads((tmp_path / "run" / "results.json").read_text())
    assert saved["warnings"] == results.warnings  # kept for machines
    assert Results.load(tmp_path / "run").warnings == results.warnings
    page = write_results_report(results, tmp_path / "run", n_boot=20).read_text()
    assert "never seen in training" in page
    head = re.search(r'<table id="headline".*?</table>', page, re.S)[0]
    assert head.count("<tr") == 1 + 6  # header + prior, chance, majority x accuracy, f1_macro
    assert re.search(r"<td class=\"num\">0\.\d{3}</td>", head) and "0.2500000" not in page
    assert len(re.findall(r'<img src="data:image/png;base64,', page)) == 3  # scores, scores_f1_macro, confusion
    for name in ("scores.png", "scores_f1_macro.png", "confusion.png"):
        assert (tmp_path / "run" / name).read_bytes()[:4] == b"\x89PNG"


def test_a_covering_protocol_has_no_unseen_class_and_straddling_is_flagged(tmp_path):
    honest = Evaluation("demo/material", ObjectStratifiedGroupKFold(2, random_state=0)).run(
        {"prior": DummyClassifier(strategy="prior")})
    assert not any("never seen" in w for w in honest.warnings)
    within = Evaluation("demo/material", WithinObjectTrialSplit((1, 3), n_repeats=1, random_state=0)).run(
        {"prior": DummyClassifier(strategy="prior")})
    assert any("straddle train and test in 1 of 1 folds" in w for w in within.warnings)
    page = write_results_report(within, tmp_path, n_boot=0).read_text()
    assert '<span class="flag">yes</span>' in page and "not unfelt objects" in page


def test_reproduction_report_per_folder_and_combined(tmp_path):
    from hapticlearn.reproductions._report import published_figures, write_reproduction_report

    assert published_figures({"vision": {"": 0.86}, "touch": 0.43, "odd": {"acc": 1}, "flag": True}) == {
        "vision": 0.86, "touch": 0.43}
    for folder, splits in (("a", 2), ("b", 3)):
        Evaluation("demo/material", ObjectStratifiedGroupKFold(splits, random_state=0), out=tmp_path / folder).run(
            {"prior": DummyClassifier(strategy="prior")})
    def published_cells(page: str) -> list[tuple[str, str, str]]:
        head = re.search(r'<table id="headline".*?</table>', page, re.S)[0]
        rows = [re.findall(r"<td[^>]*>(.*?)</td>", r) for r in re.findall(r"<tr[^>]*>(.*?)</tr>", head, re.S)[1:]]
        assert len(rows) == 12 and {r[0] for r in rows} == {"a", "b"}  # 2 folders x 3 pipelines x 2 metrics
        return [(r[0], r[1], r[2]) for r in rows if r[8]]  # results, pipeline, metric where a figure is set

    top = write_reproduction_report(tmp_path, name="demo2026", paper="a paper", published={"prior": 0.3},
                                    published_tasks=("demo/material",), n_boot=10)
    assert top == tmp_path / "report.html"
    # beside the headline metric of the named task only, never beside f1_macro
    assert published_cells(top.read_text()) == [("a", "prior", "accuracy"), ("b", "prior", "accuracy")]
    top = write_reproduction_report(tmp_path, name="demo2026", paper="a paper", published={"prior": 0.3}, n_boot=10)
    assert published_cells(top.read_text()) == []  # two folders and no task named: not guessed
    assert (tmp_path / "a" / "report.html").is_file() and (tmp_path / "b" / "scores.png").is_file()
    assert write_reproduction_report(tmp_path / "empty", name="x", paper="y") is None


def test_pipelines_named_by_touches_get_an_accuracy_vs_touches_figure(tmp_path):
    from hapticlearn.evaluation._report import results_figures

    results = Evaluation("demo/material", ObjectStratifiedGroupKFold(2, random_state=0)).run(
        {"prior/1": DummyClassifier(strategy="prior"), "prior/3": DummyClassifier(strategy="most_frequent")})
    files = results_figures(results, tmp_path)
    assert "touches.png" in files and (tmp_path / "touches.png").read_bytes()[:4] == b"\x89PNG"
    assert "touches.png" not in results_figures(
        Evaluation("demo/material", ObjectStratifiedGroupKFold(2, random_state=0)).run(
            {"prior/1": DummyClassifier(strategy="prior")}), tmp_path / "one")


def test_confusion_shows_the_best_four_of_many_pipelines(tmp_path):
    from hapticlearn.evaluation import results_figures

    pipes = {f"s{i}": DummyClassifier(strategy="stratified", random_state=i) for i in range(5)}
    results = Evaluation("demo/material", ObjectStratifiedGroupKFold(2, random_state=0)).run(pipes)
    results_figures(results, tmp_path)
    from matplotlib.image import imread

    height, width = imread(tmp_path / "confusion.png").shape[:2]
    assert 1.0 < width / height < 1.5  # four panels in a 2 x 2 grid, not five in three rows
