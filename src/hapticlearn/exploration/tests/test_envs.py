"""The Gymnasium environments: the API contract (check_env), budgets, rewards, seeding."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hapticlearn.exploration import PHAC_EPS, EPBeliefModel, ReplayEnv, SimulatedPHACEnv, entropy_bits


@pytest.fixture
def belief(toy):
    return EPBeliefModel().fit(toy.X, toy.y, toy.groups)


def _check(env):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning of the checker fails the test
        check_env(env, skip_render_check=True)


def test_replay_env_passes_check_env(toy, belief):
    _check(ReplayEnv(toy.X, toy.y))
    _check(ReplayEnv(toy.X, toy.y, belief=belief, reward="information_gain"))
    _check(ReplayEnv(toy.X, toy.y, belief=belief, reward="accuracy", max_actions=2))


def test_live_simulator_env_passes_check_env():
    _check(SimulatedPHACEnv(max_actions=2))


def test_replay_serves_the_recorded_order_and_runs_out(toy):
    env = ReplayEnv(toy.X, toy.y)
    obs, info = env.reset(seed=0, options={"case": 5})
    assert obs["source"] == 3 and not obs["features"].any()
    strong = env.sources.index("strong")
    for k in range(2):
        obs, reward, terminated, truncated, info = env.step(strong)
        np.testing.assert_array_equal(obs["features"][:3], toy.X["strong"][5, k])
        assert reward == -1.0 and not terminated
    assert not info["available"][strong]
    obs, reward, terminated, truncated, info = env.step(strong)  # used up: refused, episode ends
    assert truncated and "used up" in info["refused"] and info["n_actions"] == 2


def test_budget_in_actions_and_in_cost(toy):
    env = ReplayEnv(toy.X, costs={"noise": 1, "weak": 2, "strong": 5}, max_cost=6)
    env.reset(seed=0, options={"case": 0})
    _, r, term, trunc, info = env.step(env.sources.index("strong"))
    assert r == -5 and info["cost"] == 5 and info["available"].tolist() == [True, False, False]
    _, r, term, trunc, info = env.step(0)
    assert trunc and not term and info["cost"] == 6  # nothing more is affordable: truncated
    env = ReplayEnv(toy.X, max_actions=1)
    env.reset(seed=0)
    *_, trunc, info = env.step(0)
    assert trunc and info["n_actions"] == 1


def test_information_gain_reward_is_the_entropy_drop(toy, belief):
    env = ReplayEnv(toy.X, toy.y, belief=belief, reward="information_gain")
    _, info = env.reset(seed=0, options={"case": 0})
    before = entropy_bits(info["posterior"]).sum()
    _, reward, *_, info = env.step(env.sources.index("strong"))
    assert reward == pytest.approx(before - entropy_bits(info["posterior"]).sum())
    assert reward > 0.5  # a strong touch of a class-0 object


def test_accuracy_reward_at_the_end(toy, belief):
    env = ReplayEnv(toy.X, toy.y, belief=belief, reward="accuracy")
    env.reset(seed=0, options={"case": 0})
    env.step(env.sources.index("strong"))
    _, reward, terminated, _, info = env.step(env.stop_action)
    assert terminated and info["stopped"]
    assert reward == float(belief.predict(info["posterior"]) == toy.y[0])


def test_same_seed_same_case_and_errors(toy, belief):
    a, b = ReplayEnv(toy.X), ReplayEnv(toy.X)
    a.reset(seed=3)
    b.reset(seed=3)
    assert a.case == b.case
    with pytest.raises(ValueError, match="needs a fitted belief"):
        ReplayEnv(toy.X, reward="information_gain")
    with pytest.raises(ValueError, match="missing \\['strong'\\]"):
        ReplayEnv(toy.X, costs={"noise": 1, "weak": 1})
    with pytest.raises(IndexError, match="24 cases"):
        ReplayEnv(toy.X).reset(options={"case": 24})
    with pytest.raises(ValueError, match="every source needs the same number of cases"):
        ReplayEnv({"a": np.zeros((3, 2)), "b": np.zeros((4, 2))})


def test_live_env_is_a_new_object_each_episode_and_seeded():
    env = SimulatedPHACEnv()
    assert env.sources == PHAC_EPS and env.action_space.n == 6
    obs1, _ = env.reset(seed=1)
    f1 = env.step(1)[0]["features"]
    labels1 = env.labels.copy()
    env.reset(seed=1)
    np.testing.assert_array_equal(env.step(1)[0]["features"], f1)  # same seed, same object, same squeeze
    np.testing.assert_array_equal(env.labels, labels1)
    env.reset(seed=2)
    assert not np.array_equal(env.step(1)[0]["features"], f1)
    assert labels1.shape == (24,) and f1.shape == (192,)
