"""The benchmark on the simulated demo task (everywhere) and, in fast mode, on the real corpora (where present)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from hapticlearn.benchmark import (
    LEADERBOARD_COLUMNS,
    BenchmarkPipeline,
    ObjectThresholdClassifier,
    RepeatedObjectGroupKFold,
    get_benchmark_task,
    list_benchmark_tasks,
    run_benchmark,
    slug,
)
from hapticlearn.benchmark._threshold import _best_threshold

DEMO = "demo/material"
CHEAP = ["stats_hgb"]


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    return out, run_benchmark(out, tasks=[DEMO], pipelines=CHEAP, fast=True, n_threads=1)


def test_registry_lists_every_corpus_and_protocol():
    names = list_benchmark_tasks()
    for name in ("phac2/adjectives@penn", "phac2/adjectives@cv", "pr2-hold/object", "pr2-hold/adjectives",
                 "slide20/material", "slide20/roughness", "slide20/thickness", "vt60/category", "vt60/instance"):
        assert name in names
        assert get_benchmark_task(name).real
    assert list_benchmark_tasks(real=False) == [DEMO]
    families = {p.family for n in names for p in get_benchmark_task(n).pipelines.values()}
    assert families == {"paper", "classical", "neural", "fusion"}
    with pytest.raises(KeyError, match="unknown benchmark task"):
        get_benchmark_task("nope")
    with pytest.raises(ValueError, match="family"):
        BenchmarkPipeline(lambda s, f: None, family="magic")


def test_demo_writes_tidy_results_leaderboard_and_details(demo_run):
    out, bench = demo_run
    for name in ("results.csv", "leaderboard.csv", "leaderboard.md", "index.html", "benchmark.json"):
        assert (out / name).is_file(), name
    assert (out / "figures" / "demo_material.png").is_file()
    assert (out / "tasks" / "demo_material" / "summary.csv").is_file()
    assert (out / "cache").is_dir()
    tidy = pd.read_csv(out / "results.csv")
    assert set(tidy["pipeline"]) == {"chance", "majority", "stats_hgb"}
    assert set(tidy["data"]) == {"simulated"}
    assert (tidy["cpu_s"] > 0).all()
    board = bench.leaderboard()
    assert list(board.columns) == list(LEADERBOARD_COLUMNS)
    assert board["pipeline"].tolist() == ["stats_hgb"]
    row = board.iloc[0]
    # 12 demo objects in 4 materials, object-stratified 3-fold: majority scores 1/4 of the test trials
    assert row["n_objects"] == 12 and row["n_folds"] == 3
    assert row["majority"] == pytest.approx(0.25)
    assert 0 <= row["ci_low"] <= row["score"] <= row["ci_high"] <= 1
    assert not row["leaky"] and not row["object_overlap"]
    md = (out / "leaderboard.md").read_text()
    assert "simulated data" in md and "chance" in md and "majority 0.250" in md


def test_rerun_reuses_finished_pipelines_and_same_seed_same_numbers(demo_run, tmp_path):
    out, bench = demo_run
    again = run_benchmark(out, tasks=[DEMO], pipelines=[*CHEAP, "stats_logreg"], fast=True, n_threads=1)
    timings = again.timings[DEMO]
    assert timings["stats_hgb"]["reused"] and timings["baselines"]["reused"]
    assert not timings["stats_logreg"]["reused"]
    fresh = run_benchmark(tmp_path, tasks=[DEMO], pipelines=CHEAP, fast=True, n_threads=1)
    a = bench.leaderboard().set_index("pipeline")["score"]
    b = fresh.leaderboard().set_index("pipeline")["score"]
    assert a["stats_hgb"] == b["stats_hgb"]
    assert again.leaderboard().set_index("pipeline").loc["stats_hgb", "score"] == a["stats_hgb"]


def test_unknown_pipeline_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="unknown pipelines"):
        run_benchmark(tmp_path / "b", tasks=[DEMO], pipelines=["nope"])
    assert not (tmp_path / "b").exists()


def test_missing_dataset_is_skipped_with_its_reason(tmp_path):
    bench = run_benchmark(tmp_path, tasks=["slide20/roughness"], data_home=tmp_path / "empty")
    assert "biotac-slide-20mat" in bench.record["skipped"]["slide20/roughness"]
    assert "Skipped" in (tmp_path / "leaderboard.md").read_text()
    assert json.loads((tmp_path / "benchmark.json").read_text())["skipped"]


def test_slug():
    assert slug("phac2/adjectives@penn") == "phac2_adjectives-penn"
    assert slug("corradi_touch/11") == "corradi_touch_11"


def test_repeated_object_group_kfold_tests_every_trial_once_per_repeat():
    groups = np.repeat(np.arange(12), 3)
    cv = RepeatedObjectGroupKFold(4, n_repeats=3, random_state=1)
    folds = list(cv.split(None, None, groups))
    assert len(folds) == cv.get_n_splits() == 12
    counts = np.zeros(len(groups), dtype=int)
    for train, test in folds:
        assert not set(groups[train]) & set(groups[test])
        counts[test] += 1
    assert (counts == 3).all()
    firsts = [tuple(sorted(set(groups[t]))) for _, t in folds[::4]]
    assert len(set(firsts)) > 1  # every repeat shuffles the objects afresh


def test_best_threshold_golden():
    y = np.array([0, 0, 1, 0, 1, 1])
    scores = np.array([0.1, 0.2, 0.3, 0.35, 0.6, 0.9])
    # cutting at 0.3 gives tp 3, pred 4: F1 6/7, the best of the candidates
    assert _best_threshold(y, scores) == pytest.approx(0.3)


def test_threshold_classifier_finds_a_rare_class_a_half_cut_misses():
    from sklearn.linear_model import LogisticRegression

    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(40), 5)
    y = np.repeat((np.arange(40) % 8 == 0).astype(int), 5)  # 5 positive objects of 40
    X = rng.normal(size=(200, 3)) + 0.8 * y[:, None]
    plain = LogisticRegression(C=0.01).fit(X, y)
    tuned = ObjectThresholdClassifier(LogisticRegression(C=0.01), random_state=0).fit(X, y, groups=groups)
    assert plain.predict(X).sum() == 0
    assert tuned.predict(X).sum() > 0
    assert tuned.threshold_ < 0.5
    with pytest.raises(ValueError, match="0/1 labels"):
        ObjectThresholdClassifier(LogisticRegression()).fit(X, np.zeros(200, dtype=int), groups=groups)


@pytest.mark.realdata
def test_real_fast_penn_and_slides(shared_datasets, tmp_path):
    """Fast mode on two real corpora: exact counts, and scores beside their baselines."""
    bench = run_benchmark(tmp_path, tasks=["phac2/adjectives@penn", "slide20/roughness"],
                          pipelines=["logreg_quantile", "stats_logreg"], fast=True, data_home=shared_datasets,
                          n_threads=1)
    board = bench.leaderboard().set_index(["task", "pipeline"])
    penn = board.loc[("phac2/adjectives@penn", "logreg_quantile")]
    assert penn["data"] == "real" and penn["n_objects"] == 60 and penn["n_folds"] == 4  # 4 adjectives in fast mode
    assert np.isfinite(penn["f1_by_object"])
    slide = board.loc[("slide20/roughness", "stats_logreg")]
    assert slide["n_objects"] == 6 and slide["n_folds"] == 6  # leave-one-material-out over 6 materials
    assert not slide["object_overlap"]


def test_canary_on_the_demo_task_scores_like_chance(tmp_path):
    from hapticlearn.benchmark import run_canary

    res = run_canary(DEMO, "stats_logreg", tmp_path, fast=True)
    assert res["metric"] == "accuracy" and res["low"] <= res["high"]
    assert res["passed"]  # permuted labels: an honest pipeline stays inside the null interval
    assert (tmp_path / "demo_material" / "stats_logreg" / "results.json").is_file()


def test_touch_sequence_product_multiplies_posteriors_and_skips_padding():
    from sklearn.linear_model import LogisticRegression

    from hapticlearn.benchmark._visuotactile import TouchSequenceProduct

    rng = np.random.default_rng(0)
    X = rng.normal(size=(40, 3))
    y = np.repeat([0, 1], 20)
    X[y == 1] += 1
    model = TouchSequenceProduct(LogisticRegression()).fit(X, y)
    seq = np.full((2, 3, 3), np.nan)  # case 0: two touches, case 1: one touch (the rest padding)
    seq[0, :2], seq[1, 0] = X[:2], X[2]
    base = model.estimator_.predict_proba(X[:3])
    expected = base[0] * base[1] / (base[0] * base[1]).sum()
    np.testing.assert_allclose(model.predict_proba(seq), np.vstack([expected, base[2]]), rtol=1e-6)
    np.testing.assert_allclose(model.predict_proba(X[:3]), base)


def test_select_threshold_picks_the_informative_candidate_on_inner_object_folds():
    from sklearn.compose import ColumnTransformer
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline

    from hapticlearn.benchmark import ObjectSelectThresholdClassifier

    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(30), 4)
    y = np.repeat((np.arange(30) % 3 == 0).astype(int), 4)  # 10 positive objects of 30
    X = rng.normal(size=(120, 2))
    X[:, 1] += 2.0 * y  # column 1 tells the classes apart, column 0 is noise

    def column(i):
        return make_pipeline(ColumnTransformer([("c", "passthrough", [i])]), LogisticRegression())

    model = ObjectSelectThresholdClassifier([("noise", column(0)), ("signal", column(1))], random_state=0)
    model.fit(X, y, groups=groups)
    assert model.selected_ == "signal"
    assert model.inner_f1_["signal"] > model.inner_f1_["noise"]
    assert set(model.predict(X)) <= {0, 1} and model.predict_proba(X).shape == (120, 2)
    again = ObjectSelectThresholdClassifier([("noise", column(0)), ("signal", column(1))], random_state=0)
    assert again.fit(X, y, groups=groups).threshold_ == model.threshold_  # same seed, same numbers
    with pytest.raises(ValueError, match="at least one"):
        ObjectSelectThresholdClassifier([]).fit(X, y, groups=groups)


def test_deep_late_fusion_cases_pairs_training_rows_and_averages_over_touches():
    from sklearn.linear_model import LogisticRegression

    from hapticlearn import MultimodalArrays
    from hapticlearn.benchmark._visuotactile import DeepLateFusionCases

    class Concat(LogisticRegression):  # a stand-in for the network: NaN (missing modality) read as 0
        def _cat(self, X):
            return np.nan_to_num(np.hstack([X["vision"], X["touch"]]))

        def fit(self, X, y):
            self.n_rows_ = len(y)
            return super().fit(self._cat(X), y)

        def predict_proba(self, X):
            return super().predict_proba(self._cat(X))

    rng = np.random.default_rng(0)
    y = np.repeat([0, 1], 6)
    vision = np.empty(12, dtype=object)
    touch = np.full((12, 3, 2), np.nan)
    for i in range(12):  # even rows: a photo; odd rows: two touches
        if i % 2 == 0:
            vision[i] = rng.normal(size=2) + 2 * y[i]
        else:
            touch[i, :2] = rng.normal(size=(2, 2)) + 2 * y[i]
    model = DeepLateFusionCases(Concat(), n_pairs=1, random_state=0).fit(MultimodalArrays({"vision": vision,
                                                                                          "touch": touch}), y)
    # 6 photos + 12 touches alone, and per class max(3 photos, 6 touches) = 6 pairs
    assert model.estimator_.n_rows_ == 6 + 12 + 2 * 6
    test_touch = np.full((2, 3, 2), np.nan)
    test_touch[0, :2] = [[2, 2], [2.5, 2]]
    test_touch[1, 0] = [-1, -1]
    test = MultimodalArrays({"vision": np.array([np.array([2.0, 2.0]), np.array([-1.0, -1.0])], dtype=object),
                             "touch": test_touch})
    P = model.predict_proba(test)
    np.testing.assert_allclose(P.sum(axis=1), 1.0)
    assert list(model.predict(test)) == [1, 0]
    pair = lambda j: MultimodalArrays({"vision": np.array([[2.0, 2.0]]), "touch": test_touch[:1, j]})  # noqa: E731
    logs = np.log([model.estimator_.predict_proba(pair(j))[0] for j in range(2)]).mean(axis=0)
    np.testing.assert_allclose(P[0], np.exp(logs) / np.exp(logs).sum(), rtol=1e-4)  # float32 inputs


def test_every_raw_tactile_task_has_both_neural_models_and_vt60_its_fusion_rows():
    for name in ("pr2-hold/object", "pr2-hold/adjectives", "slide20/material", "slide20/roughness",
                 "slide20/thickness"):
        pipes = get_benchmark_task(name).pipelines
        assert {"tactile_cnn", "haptic_image_cnn"} <= {n for n, p in pipes.items() if p.family == "neural"}
        assert pipes["haptic_image_cnn"].input == "haptic_image"
    for name in ("vt60/category", "vt60/instance"):
        fusion = {n.split("/")[0] for n, p in get_benchmark_task(name).pipelines.items() if p.family == "fusion"}
        assert {"product_effnet_pixels", "average_effnet_pixels", "deep_late_effnet_pixels"} <= fusion
