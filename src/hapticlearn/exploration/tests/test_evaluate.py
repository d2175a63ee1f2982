"""Evaluating policies on held-out objects: curves, stopping points, baselines, the Evaluation spine."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hapticlearn.evaluation import Evaluation, ObjectGroupKFold, Task
from hapticlearn.exploration import (
    ExplorationClassifier,
    FixedOrderPolicy,
    GreedyInfoGainPolicy,
    evaluate_exploration,
    plot_exploration,
)
from hapticlearn.exploration.tests.conftest import make_toy

TOY = Task("toy/explore", dataset="demo", target="category", data="simulated",
           protocol=lambda data, seed: ObjectGroupKFold(3, random_state=seed))
POLICIES = {"fixed": FixedOrderPolicy(), "greedy": GreedyInfoGainPolicy(),
            "greedy_stop": GreedyInfoGainPolicy(max_entropy=0.3)}


@pytest.fixture(scope="module")
def results():
    return evaluate_exploration(TOY, POLICIES, data=make_toy(), n_boot=50)


def test_curves_cover_every_budget_and_policy(results):
    curves = results.curves
    assert sorted(curves["budget"].unique()) == [0, 1, 2, 3, 4]
    assert set(curves["policy"]) == set(POLICIES)
    assert (curves["data"] == "simulated").all() and (curves["protocol"] == "ObjectGroupKFold").all()
    assert results.record["n_cases"] == 24 and results.record["n_objects"] == 12 and results.record["n_folds"] == 3
    # the prior's decision is the same for every policy; with all recordings used, so is the posterior
    at0 = curves[curves["budget"] == 0]["value"]
    assert at0.nunique() == 1
    assert results.score("fixed", 4) == pytest.approx(results.score("greedy", 4))


def test_greedy_beats_the_fixed_order_at_one_action(results):
    # the fixed order starts with the noise source, greedy with the strong one
    assert results.score("greedy", 1) > results.score("fixed", 1) + 0.3
    assert results.score("greedy", 1) >= 0.8  # one strong touch (signal 3 sd)


def test_stopping_uses_fewer_actions_at_the_same_score(results):
    final = results.final.set_index("policy")
    assert final.loc["greedy_stop", "mean_actions"] < final.loc["greedy", "mean_actions"] == 4
    assert final.loc["greedy_stop", "stopped_early"] > 0.5
    assert final.loc["greedy_stop", "value"] >= final.loc["greedy", "ci_low"]
    assert 0 < final.loc["greedy", "reached_confidence"] <= 1


def test_baselines_and_episodes(results):
    base = results.baselines.set_index("baseline")["value"]
    assert set(base.index) == {"chance", "majority"}
    assert base["majority"] <= 0.5  # three balanced classes
    eps = results.episodes
    assert len(eps) == 3 * 24 and set(eps["fold"]) == {0, 1, 2}
    assert eps[eps["policy"] == "greedy"]["actions"].str.startswith("strong").all()


def test_same_seed_same_numbers_and_saving(results, tmp_path):
    again = evaluate_exploration(TOY, {"greedy": POLICIES["greedy"]}, data=make_toy(), n_boot=50)
    mine = results.curves[results.curves["policy"] == "greedy"].reset_index(drop=True)
    np.testing.assert_allclose(again.curves["value"], mine["value"])
    results.save(tmp_path)
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["data"] == "simulated" and len(saved["curves"]) == len(results.curves)
    assert (tmp_path / "episodes.csv").exists()
    with pytest.raises(FileExistsError, match="results.json exists"):
        results.save(tmp_path)


def test_plot_has_a_line_per_policy_and_the_baselines(results):
    fig = plot_exploration(results)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert {"fixed", "greedy", "greedy_stop", "chance", "majority"} <= set(labels)


def test_per_label_protocols_are_refused():
    class PerLabel(ObjectGroupKFold):
        per_label = True

    with pytest.raises(ValueError, match="splits every label on its own"):
        evaluate_exploration(TOY, POLICIES, data=make_toy(), protocol=PerLabel(3))


def test_exploration_classifier_runs_through_the_evaluation_spine():
    data = make_toy()
    pipes = {"greedy@1": ExplorationClassifier(GreedyInfoGainPolicy(), max_actions=1),
             "fixed@1": ExplorationClassifier(FixedOrderPolicy(), max_actions=1)}
    res = Evaluation(TOY, data=data, scoring="accuracy").run(pipes)
    table = res.summary().set_index("pipeline")["mean"]
    assert table["greedy@1"] > table["fixed@1"] + 0.3
    assert {"chance", "majority"} <= set(table.index)


def test_run_exploration_writes_results_figure_and_report(tmp_path):
    from hapticlearn.evaluation import TaskData
    from hapticlearn.exploration._run import run_exploration

    toy = make_toy()
    onehot = (toy.y[:, None] == toy.classes[None, :]).astype(int)  # a multilabel target, as sim-phac's
    data = TaskData(toy.X, onehot, toy.classes, toy.groups, toy.trial_ids)
    record = run_exploration("sim-phac/adjectives", tmp_path / "run", data=data, n_boot=50)
    assert record["data"] == "simulated" and record["n_folds"] == 3
    assert {"met", "all_eps", "greedy_stop", "budget_1", "budget_2", "statement"} <= set(record["goal"])
    assert record["goal"]["budget_1"]["greedy"] > record["goal"]["budget_1"]["fixed"]  # noise comes first
    for name in ("results.json", "episodes.csv", "curve.png", "report.html"):
        assert (tmp_path / "run" / name).exists()
    assert "simulated" in (tmp_path / "run" / "report.html").read_text()
    with pytest.raises(FileExistsError):
        run_exploration("sim-phac/adjectives", tmp_path / "run", data=data)


def test_the_exploration_reproduction_writes_every_task_and_its_goal(tmp_path, monkeypatch):
    from hapticlearn.evaluation import TaskData
    from hapticlearn.exploration import _run
    from hapticlearn.reproductions._registry import get_reproduction

    toy = make_toy()
    onehot = (toy.y[:, None] == toy.classes[None, :]).astype(int)
    data = TaskData(toy.X, onehot, toy.classes, toy.groups, toy.trial_ids)
    spec = _run.EXPLORE_TASKS["sim-phac/adjectives"]
    monkeypatch.setitem(_run.EXPLORE_TASKS, "sim-phac/adjectives",
                        _run._ExploreTask(lambda *args: data, None, spec.protocol, spec.goal))
    record = get_reproduction("exploration").run(tmp_path / "rep", tasks=["sim-phac/adjectives"])
    assert list(record["tasks"]) == ["sim-phac/adjectives"]
    entry = record["tasks"]["sim-phac/adjectives"]
    assert entry["data"] == "simulated" and "met" in entry["goal"] and entry["folder"] == "sim-phac_adjectives"
    assert (tmp_path / "rep" / "sim-phac_adjectives" / "report.html").exists()
    assert json.loads((tmp_path / "rep" / "results.json").read_text())["reproduction"] == "exploration"
    with pytest.raises(FileExistsError):
        get_reproduction("exploration").run(tmp_path / "rep", tasks=["sim-phac/adjectives"])
