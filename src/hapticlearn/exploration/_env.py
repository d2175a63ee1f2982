"""`ExplorationEnv`: the Gymnasium environment shared by the live simulator and the recorded replays.

Action ``j < n_sources`` performs source ``j`` (an EP, a touch, a look); action ``n_sources`` stops. The
observation is the new recording's features (zero-padded to the widest source), which source it came from
(``n_sources`` before the first) and how often each source was used. With a fitted :class:`EPBeliefModel` the
environment also keeps the Bayesian posterior (``info["posterior"]``) and can reward information gain or the final
accuracy; without one the reward is minus the cost.

Budgets: at most ``max_actions`` actions and ``max_cost`` in total (``costs``: one number per source, e.g. an
energy or a duration in seconds). An action that is not available (its recordings used up, or over budget) ends the
episode without observing (``info["refused"]``). The episode terminates on "stop" or when nothing is left to record,
and is truncated when the budget allows no further action.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._belief import entropy_bits

__all__ = ["REWARDS", "ExplorationEnv"]

#: Reward choices: information gain (bits per step, minus ``cost_weight`` x cost), final accuracy (at the end, the
#: fraction of factors the posterior gets right, minus ``cost_weight`` x cost per step), or minus the cost.
REWARDS = ("information_gain", "accuracy", "cost")
#: Features are clipped to +-1e12 (finite bounds: Gymnasium's checker distrusts infinite ones).
FEATURE_BOUND = 1e12


class ExplorationEnv(gym.Env):
    """Base of the exploration environments; subclasses say what a case is and how a recording is made.

    Subclasses set ``sources`` (names) and ``n_features`` (widest recording) before calling
    ``_setup_spaces`` and implement ``_start(rng, options)``, ``_record(j)`` (features of the next recording of
    source ``j``), ``_remaining()`` (recordings left per source, int array) and ``_target()`` (the case's label,
    ``None`` where unknown).
    """

    metadata: dict[str, Any] = {"render_modes": []}
    sources: tuple[str, ...]
    n_features: int

    def _configure(
        self,
        *,
        belief=None,
        costs: Mapping[str, float] | Sequence[float] | None = None,
        max_actions: int | None = None,
        max_cost: float | None = None,
        reward: str = "information_gain",
        cost_weight: float = 0.0,
        max_recordings: int = 1,
    ) -> None:
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        if reward != "cost" and belief is None:
            raise ValueError(f"reward {reward!r} needs a fitted belief model (EPBeliefModel); or use reward='cost'")
        if belief is not None:
            missing = [s for s in self.sources if s not in belief.sources_]
            if missing:
                raise ValueError(f"the belief model has no classifier for sources {missing} (it has "
                                 f"{belief.sources_})")
        self.belief = belief
        self.costs = self._check_costs(costs)
        if max_actions is not None and max_actions < 0:
            raise ValueError(f"max_actions must be >= 0, got {max_actions}")
        if max_cost is not None and max_cost < 0:
            raise ValueError(f"max_cost must be >= 0, got {max_cost}")
        self.max_actions, self.max_cost = max_actions, max_cost
        self.reward_kind, self.cost_weight = reward, float(cost_weight)
        n = len(self.sources)
        self.action_space = spaces.Discrete(n + 1)
        self.observation_space = spaces.Dict(
            {
                "features": spaces.Box(-FEATURE_BOUND, FEATURE_BOUND, (self.n_features,), dtype=np.float64),
                "source": spaces.Discrete(n + 1),
                "used": spaces.Box(0.0, float(max_recordings), (n,), dtype=np.float64),
            }
        )
        self.stop_action = n
        self._used = np.zeros(n, dtype=int)
        self._spent = 0.0
        self._posterior = None

    def _check_costs(self, costs) -> np.ndarray:
        n = len(self.sources)
        if costs is None:
            return np.ones(n)
        if isinstance(costs, Mapping):
            unknown = set(costs) - set(self.sources)
            missing = [s for s in self.sources if s not in costs]
            if unknown or missing:
                raise ValueError(f"costs: unknown sources {sorted(unknown)}, missing {missing}; sources are "
                                 f"{list(self.sources)}")
            values = np.array([float(costs[s]) for s in self.sources])
        else:
            values = np.asarray(costs, dtype=float)
            if values.shape != (n,):
                raise ValueError(f"costs must give {n} values (one per source {list(self.sources)}), got {values}")
        if (values < 0).any() or not np.isfinite(values).all():
            raise ValueError(f"costs must be finite and >= 0, got {values.tolist()}")
        return values

    # -- subclass hooks --------------------------------------------------------------------------------------
    def _start(self, rng: np.random.Generator, options: dict) -> None:
        raise NotImplementedError

    def _record(self, j: int) -> np.ndarray:
        raise NotImplementedError

    def _remaining(self) -> np.ndarray:
        raise NotImplementedError

    def _target(self):
        return None

    def _evidence(self, j: int, features: np.ndarray) -> np.ndarray:
        """Calibrated probabilities ``(L, K)`` of the recording just made of source ``j``."""
        return self.belief.observe(self.sources[j], features[None, :])[0]

    # -- Gymnasium API ---------------------------------------------------------------------------------------
    def available(self) -> np.ndarray:
        """Which sources can be used now: recordings left, within the action and cost budgets."""
        ok = self._remaining() > 0
        if self.max_actions is not None and self._used.sum() >= self.max_actions:
            ok[:] = False
        if self.max_cost is not None:
            ok &= self._spent + self.costs <= self.max_cost + 1e-9
        return ok

    def _obs(self, features: np.ndarray | None, source: int) -> dict[str, Any]:
        padded = np.zeros(self.n_features)
        if features is not None:
            padded[: len(features)] = np.clip(features, -FEATURE_BOUND, FEATURE_BOUND)
        return {"features": padded, "source": int(source), "used": self._used.astype(np.float64)}

    def _info(self, **extra) -> dict[str, Any]:
        info = {
            "available": self.available(),
            "used": self._used.copy(),
            "cost": self._spent,
            "n_actions": int(self._used.sum()),
            "posterior": None if self._posterior is None else self._posterior.copy(),
        }
        info.update(extra)
        return info

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._used = np.zeros(len(self.sources), dtype=int)
        self._spent = 0.0
        self._start(self.np_random, dict(options or {}))
        self._posterior = self.belief.prior() if self.belief is not None else None
        return self._obs(None, len(self.sources)), self._info()

    def _final_reward(self) -> float:
        if self.reward_kind != "accuracy":
            return 0.0
        target = self._target()
        if target is None:
            raise RuntimeError("reward='accuracy' needs the case's label; this case has none")
        codes = self.belief.target_codes(target)
        return float(np.mean(np.argmax(self._posterior, axis=-1) == codes))

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        a = int(action)
        if a == self.stop_action:
            return self._obs(None, self.stop_action), self._final_reward(), True, False, self._info(stopped=True)
        if not self.available()[a]:
            why = "its recordings are used up" if self._remaining()[a] <= 0 else "it is over budget"
            return (self._obs(None, self.stop_action), self._final_reward(), False, True,
                    self._info(refused=f"source {self.sources[a]!r} is not available: {why}"))
        features = np.asarray(self._record(a), dtype=float)
        self._used[a] += 1
        self._spent += float(self.costs[a])
        reward = -self.cost_weight * float(self.costs[a]) if self.reward_kind != "cost" else -float(self.costs[a])
        if self._posterior is not None:
            before = float(entropy_bits(self._posterior).sum())
            q = self._evidence(a, features)
            self._posterior = self.belief.update(self._posterior, q)
            if self.reward_kind == "information_gain":
                reward += before - float(entropy_bits(self._posterior).sum())
        left = self.available()
        terminated = bool((self._remaining() <= 0).all())
        truncated = bool(not terminated and not left.any())
        if terminated or truncated:
            reward += self._final_reward()
        return self._obs(features, a), reward, terminated, truncated, self._info(source=self.sources[a])
