"""Policies: the fixed order, seeded random choices, greedy information gain and the stopping rules."""

from __future__ import annotations

import numpy as np
import pytest

from hapticlearn.exploration import (
    EPBeliefModel,
    FixedOrderPolicy,
    GreedyInfoGainPolicy,
    RandomPolicy,
    ReplayEnv,
    make_policy,
    run_episode,
)


@pytest.fixture
def env(toy):
    belief = EPBeliefModel().fit(toy.X, toy.y, toy.groups)
    return ReplayEnv(toy.X, toy.y, belief=belief, reward="information_gain")


def test_fixed_order_follows_the_sources_then_cycles(env):
    ep = run_episode(env, FixedOrderPolicy(), seed=0, options={"case": 0})
    assert ep.actions == ["noise", "weak", "strong", "strong"]  # strong has two recordings
    ep = run_episode(env, FixedOrderPolicy(order=("strong",)), seed=0, options={"case": 0})
    assert ep.actions == ["strong", "strong"] and ep.stopped  # the order has nothing left: it stops
    with pytest.raises(ValueError, match="not sources of the environment"):
        run_episode(env, FixedOrderPolicy(order=("tap",)), seed=0)


def test_random_policy_is_seeded(env):
    a = [run_episode(env, RandomPolicy(), seed=s, options={"case": 0}).actions for s in range(6)]
    b = [run_episode(env, RandomPolicy(), seed=s, options={"case": 0}).actions for s in range(6)]
    assert a == b
    assert len({tuple(x) for x in a}) > 1  # different seeds, different orders
    assert all(sorted(x) == ["noise", "strong", "strong", "weak"] for x in a)


def test_greedy_picks_the_informative_source_first(env):
    ep = run_episode(env, GreedyInfoGainPolicy(), seed=0, options={"case": 0})
    assert ep.actions[0] == "strong"
    assert ep.entropies[1] < ep.entropies[0]


def test_greedy_per_cost_prefers_cheap_information(toy, env):
    costly = ReplayEnv(toy.X, toy.y, belief=env.belief, costs={"noise": 1, "weak": 1, "strong": 100})
    assert run_episode(costly, GreedyInfoGainPolicy(per_cost=True), seed=0, options={"case": 0}).actions[0] == "weak"


def test_stopping_rules(env):
    ep = run_episode(env, GreedyInfoGainPolicy(min_gain=10.0), seed=0, options={"case": 0})
    assert ep.n_actions == 0 and ep.stopped  # nothing is worth 10 bits
    ep = run_episode(env, GreedyInfoGainPolicy(max_entropy=0.5), seed=0, options={"case": 0})
    assert ep.stopped and ep.entropies[-1] <= 0.5 and ep.n_actions < 4
    ep = run_episode(env, FixedOrderPolicy(max_entropy=2.0), seed=0, options={"case": 0})
    assert ep.n_actions == 0  # the uniform prior over 3 classes has 1.58 bits


def test_policies_without_belief_refuse_to_guess(toy):
    plain = ReplayEnv(toy.X)
    with pytest.raises(ValueError, match="needs an environment with a fitted belief"):
        run_episode(plain, GreedyInfoGainPolicy(), seed=0)
    assert run_episode(plain, FixedOrderPolicy(), seed=0).actions == ["noise", "weak", "strong", "strong"]
    with pytest.raises(ValueError, match="unknown policy 'bandit'"):
        make_policy("bandit")
    assert isinstance(make_policy("greedy", min_gain=0.1), GreedyInfoGainPolicy)
    assert np.isclose(make_policy("greedy", min_gain=0.1).min_gain, 0.1)
