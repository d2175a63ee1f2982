"""`ReplayEnv`: exploration over recorded data, the robot's choices limited to what was recorded.

A case is one trial (PHAC-2: 4 EPs, one recording each) or one object (VT60: 11 touches and 10 photos); choosing a
source returns that case's next unused recording of it, in recorded order. Recordings are a mapping
``source -> (n_cases, n_recordings, n_features)`` (a :class:`~hapticlearn.MultimodalArrays`); a NaN row is a
recording that does not exist.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ._env import ExplorationEnv

__all__ = ["ReplayEnv"]


class ReplayEnv(ExplorationEnv):
    """Replay of recorded cases as a Gymnasium environment.

    Parameters
    ----------
    recordings : mapping of str to array of shape (n_cases, n_recordings, n_features)
        One array per source (2-D arrays are one recording per case).
    labels : array-like, optional
        Each case's label (a class, or a 0/1 row); needed for ``reward="accuracy"``.
    belief : EPBeliefModel, optional
        Fitted on *other* (training) objects; keeps the posterior and enables the information-gain reward.
    costs, max_actions, max_cost, reward, cost_weight
        See :class:`ExplorationEnv`.
    evidence : mapping of str to array of shape (n_cases, n_recordings, L, K), optional
        ``belief.observe`` of every recording, computed once (speeds up evaluating many policies).

    ``reset(options={"case": i})`` replays case ``i``; otherwise a case is drawn with the environment's seeded
    generator.
    """

    def __init__(self, recordings: Mapping[str, np.ndarray], labels=None, *, belief=None, costs=None,
                 max_actions: int | None = None, max_cost: float | None = None, reward: str = "cost",
                 cost_weight: float = 0.0, evidence=None):
        if not isinstance(recordings, Mapping) or not len(recordings):
            raise TypeError("recordings must map source names to (n_cases, n_recordings, n_features) arrays")
        arrays = {}
        for name, value in recordings.items():
            arr = np.asarray(value, dtype=float)
            arr = arr[:, None, :] if arr.ndim == 2 else arr
            if arr.ndim != 3:
                raise ValueError(f"recordings[{name!r}] has shape {arr.shape}; expected (n_cases, n_recordings, "
                                 "n_features)")
            arrays[str(name)] = arr
        n_cases = {len(a) for a in arrays.values()}
        if len(n_cases) != 1:
            raise ValueError(f"recordings: every source needs the same number of cases, got {sorted(n_cases)}")
        self.recordings = arrays
        self.n_cases = n_cases.pop()
        self.labels = None if labels is None else np.asarray(labels)
        if self.labels is not None and len(self.labels) != self.n_cases:
            raise ValueError(f"labels has {len(self.labels)} entries for {self.n_cases} cases")
        self.sources = tuple(arrays)
        self.n_features = max(a.shape[2] for a in arrays.values())
        self._present = {s: ~np.isnan(a).all(axis=2) for s, a in arrays.items()}
        self.case = 0
        self.evidence = evidence
        self._configure(belief=belief, costs=costs, max_actions=max_actions, max_cost=max_cost, reward=reward,
                        cost_weight=cost_weight, max_recordings=max(a.shape[1] for a in arrays.values()))

    def _start(self, rng, options) -> None:
        case = options.get("case")
        if case is None:
            case = int(rng.integers(self.n_cases))
        if not 0 <= int(case) < self.n_cases:
            raise IndexError(f"case {case} is out of range: the replay has {self.n_cases} cases")
        self.case = int(case)
        self._order = {s: np.flatnonzero(self._present[s][self.case]) for s in self.sources}

    def _remaining(self) -> np.ndarray:
        return np.array([len(self._order[s]) - u for s, u in zip(self.sources, self._used)])

    def _record(self, j: int) -> np.ndarray:
        s = self.sources[j]
        return self.recordings[s][self.case, self._order[s][self._used[j]]]

    def _evidence(self, j: int, features: np.ndarray) -> np.ndarray:
        if self.evidence is None:
            return super()._evidence(j, features)
        s = self.sources[j]
        return self.evidence[s][self.case, self._order[s][self._used[j] - 1]]

    def _target(self):
        return None if self.labels is None else self.labels[self.case]
