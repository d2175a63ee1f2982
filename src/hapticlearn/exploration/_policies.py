"""Exploration policies: the papers' fixed order, random, and greedy expected information gain.

A policy maps what the episode knows (``info`` from the environment: the posterior, which sources are available,
how often each was used) to the next action, or to stop. Every policy can stop when the posterior is confident
(``max_entropy``: mean entropy per factor, in bits); the greedy policy can also stop when no source is expected to
teach it enough (``min_gain``: expected entropy drop per factor, in bits).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._belief import entropy_bits

__all__ = ["FixedOrderPolicy", "GreedyInfoGainPolicy", "Policy", "RandomPolicy", "make_policy", "POLICIES"]


class Policy:
    """Base: ``choose(info, env) -> action``; ``env.stop_action`` stops.

    Parameters
    ----------
    max_entropy : float, optional
        Stop once the posterior's mean entropy per factor (bits) is at most this (needs a belief model).
    """

    name = "policy"

    def __init__(self, *, max_entropy: float | None = None):
        self.max_entropy = max_entropy

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new episode (``rng`` is the episode's generator)."""
        self._rng = rng

    def confident(self, info: dict) -> bool:
        if self.max_entropy is None:
            return False
        posterior = info.get("posterior")
        if posterior is None:
            raise ValueError(f"{type(self).__name__}(max_entropy=...) needs an environment with a belief model")
        return float(entropy_bits(posterior).mean()) <= self.max_entropy

    def choose(self, info: dict, env) -> int:
        available = np.asarray(info["available"])
        if not available.any() or self.confident(info):
            return env.stop_action
        return self._pick(info, env, available)

    def _pick(self, info: dict, env, available: np.ndarray) -> int:
        raise NotImplementedError

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if not k.startswith("_") and v is not None)
        return f"{type(self).__name__}({params})"


class FixedOrderPolicy(Policy):
    """The papers' fixed order: the sources in ``order`` (default: the environment's), cycling, skipping used-up ones.

    PHAC (paper 004): tap, squeeze, hold, slow slide, fast slide; VT60 (paper 002): ``order=("touch",)`` touches
    one after another.
    """

    name = "fixed"

    def __init__(self, order: Sequence[str] | None = None, *, max_entropy: float | None = None):
        super().__init__(max_entropy=max_entropy)
        self.order = order

    def _pick(self, info, env, available) -> int:
        order = list(env.sources) if self.order is None else list(self.order)
        unknown = [s for s in order if s not in env.sources]
        if unknown:
            raise ValueError(f"FixedOrderPolicy: order names {unknown}, not sources of the environment {env.sources}")
        used = int(np.asarray(info["used"]).sum())
        for k in range(len(order)):
            j = env.sources.index(order[(used + k) % len(order)])
            if available[j]:
                return j
        return env.stop_action


class RandomPolicy(Policy):
    """A uniformly random available source at every step (seeded by the episode's generator)."""

    name = "random"

    def _pick(self, info, env, available) -> int:
        return int(self._rng.choice(np.flatnonzero(available)))


class GreedyInfoGainPolicy(Policy):
    """The source with the largest expected information gain about the target (optionally per unit cost).

    Parameters
    ----------
    per_cost : bool, default=False
        Rank sources by expected gain divided by their cost.
    min_gain : float, optional
        Stop when the best expected gain per factor (bits) is below this.
    max_entropy : float, optional
        See :class:`Policy`.
    """

    name = "greedy"

    def __init__(self, *, per_cost: bool = False, min_gain: float | None = None, max_entropy: float | None = None):
        super().__init__(max_entropy=max_entropy)
        self.per_cost = per_cost
        self.min_gain = min_gain

    def _pick(self, info, env, available) -> int:
        belief, posterior = env.belief, info.get("posterior")
        if belief is None or posterior is None:
            raise ValueError("GreedyInfoGainPolicy needs an environment with a fitted belief model")
        gains = np.full(len(env.sources), -np.inf)
        for j in np.flatnonzero(available):
            gains[j] = belief.expected_gain(posterior, env.sources[j])
        best = int(np.argmax(gains))
        if self.min_gain is not None and gains[best] / posterior.shape[0] < self.min_gain:
            return env.stop_action
        if self.per_cost:
            ratio = np.where(available, gains / np.maximum(env.costs, 1e-12), -np.inf)
            best = int(np.argmax(ratio))
        return best


POLICIES = {"fixed": FixedOrderPolicy, "random": RandomPolicy, "greedy": GreedyInfoGainPolicy}


def make_policy(name: str, **params) -> Policy:
    """A policy by name (``fixed``, ``random``, ``greedy``) with its parameters."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; choose from {sorted(POLICIES)}")
    return POLICIES[name](**params)
