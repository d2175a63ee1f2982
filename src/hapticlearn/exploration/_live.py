"""`SimulatedPHACEnv`: live exploration of a new simulated object with the PR2 + BioTac simulator.

Every episode is a brand-new object (``simulate("phac", n_objects=1, ...)`` seeded by the episode's generator),
so a belief model fitted on a simulated training corpus is always evaluated on objects it never felt. The action is
one of the five EPs (tap, squeeze, hold, slow/fast slide) or stop; the observation is :func:`ep_features` of the
chosen EP's recording. The simulator's hold and slides start from the contact point its squeeze found, so the trial
is simulated whole at the first action (about 0.1 s of CPU) and each EP's recording is revealed only when chosen.
"""

from __future__ import annotations

import numpy as np

from .._multimodal import MultimodalArrays
from ._env import ExplorationEnv

__all__ = ["ENERGY_COSTS", "PHAC_EPS", "TIME_COSTS", "SimulatedPHACEnv", "ep_features", "simulated_recordings"]

#: The simulated PR2's EPs, in the papers' fixed order (paper 004).
PHAC_EPS = ("tap", "squeeze", "hold", "slow_slide", "fast_slide")
#: Nominal durations (s) of the simulated EPs (signal lengths of one simulated medium object, rounded).
TIME_COSTS = {"tap": 1.3, "squeeze": 5.9, "hold": 12.5, "slow_slide": 7.5, "fast_slide": 4.3}
#: Assumed relative energy of each EP (a modelling choice, not measured): slides drive the arm as well as the
#: gripper, so they cost more than a tap.
ENERGY_COSTS = {"tap": 1.0, "squeeze": 2.0, "hold": 2.0, "slow_slide": 4.0, "fast_slide": 3.0}
_MODALITIES = ("biotac0", "biotac0_pac", "biotac1", "biotac1_pac", "gripper")
_N_CHANNELS = 22 + 1 + 22 + 1 + 2


def ep_features(trial, ep: str) -> np.ndarray:
    """Mean, standard deviation, minimum and maximum of every channel of one EP (192 values)."""
    parts = []
    for modality in _MODALITIES:
        x = trial.signal(ep, modality).data.astype(float)
        parts.append(np.stack([x.mean(axis=1), x.std(axis=1), x.min(axis=1), x.max(axis=1)], axis=1).ravel())
    return np.concatenate(parts)


def simulated_recordings(n_objects: int = 16, n_trials: int = 3, *, difficulty: str = "medium",
                         random_state: int = 0, eps=PHAC_EPS):
    """A simulated training corpus as recordings: ``(MultimodalArrays, adjectives 0/1, object ids, names)``.

    One case per trial; each EP is a source with one recording (:func:`ep_features`).
    """
    from ..sim import simulate

    trials = simulate("phac", n_objects=n_objects, n_trials=n_trials, difficulty=difficulty,
                      random_state=random_state)
    X = MultimodalArrays({ep: np.stack([ep_features(t, ep) for t in trials])[:, None, :] for ep in eps})
    y, names = trials.labels("adjectives")
    return X, np.asarray(y, dtype=int), np.asarray(trials.groups), np.asarray(names)


class SimulatedPHACEnv(ExplorationEnv):
    """The live environment: choose EPs on a new simulated object until you stop or the budget is spent.

    Parameters
    ----------
    belief : EPBeliefModel, optional
        Fitted on simulated recordings (:func:`simulated_recordings`) of the same ``eps``; keeps the posterior
        over the 24 adjectives and enables the information-gain and accuracy rewards.
    eps : tuple of str, default=PHAC_EPS
    costs : mapping, optional
        Cost of each EP (default 1: the budget counts EPs); :data:`TIME_COSTS` or :data:`ENERGY_COSTS`.
    max_actions, max_cost, reward, cost_weight
        See :class:`ExplorationEnv`; the default reward is information gain with a belief, minus the cost without.
    difficulty : {"easy", "medium", "hard"}
    """

    def __init__(self, belief=None, *, eps=PHAC_EPS, costs=None, max_actions: int | None = None,
                 max_cost: float | None = None, reward: str | None = None, cost_weight: float = 0.0,
                 difficulty: str = "medium"):
        unknown = [e for e in eps if e not in PHAC_EPS]
        if unknown or not eps:
            raise ValueError(f"eps must be a non-empty subset of {PHAC_EPS}, got {eps}")
        self.sources = tuple(eps)
        self.n_features = 4 * _N_CHANNELS
        self.difficulty = difficulty
        if reward is None:
            reward = "cost" if belief is None else "information_gain"
        self._configure(belief=belief, costs=costs, max_actions=max_actions, max_cost=max_cost, reward=reward,
                        cost_weight=cost_weight, max_recordings=1)
        self.trial = None
        self.labels = None

    def _start(self, rng, options) -> None:
        self._seed = int(options.get("object_seed", rng.integers(2**31 - 1)))
        self.trial = None
        self.labels = None

    def _simulate(self):
        from ..sim import simulate

        trials = simulate("phac", n_objects=1, n_trials=1, difficulty=self.difficulty, random_state=self._seed)
        self.trial = trials[0]
        self.labels = np.asarray(trials.labels("adjectives")[0][0], dtype=int)
        self.object = trials.objects.iloc[0].to_dict()

    def _remaining(self) -> np.ndarray:
        return 1 - self._used

    def _record(self, j: int) -> np.ndarray:
        if self.trial is None:
            self._simulate()
        return ep_features(self.trial, self.sources[j])

    def _target(self):
        if self.trial is None:
            self._simulate()
        return self.labels
