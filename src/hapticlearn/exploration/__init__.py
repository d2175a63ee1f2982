"""Active exploration: which exploratory procedure (or touch, or look) next, and when to stop.

Gymnasium environments over the simulator (:class:`SimulatedPHACEnv`, a new object every episode) and over
recorded corpora (:class:`ReplayEnv`: the robot's choices limited to what was recorded); a Bayesian posterior from
calibrated per-EP classifiers fitted on training objects (:class:`EPBeliefModel`); policies (the papers' fixed
order, random, greedy expected information gain, each with a stopping rule); and their evaluation on held-out
objects (:func:`evaluate_exploration`: score against EPs used, cost to reach a confidence, chance and majority).
"""

from ._belief import EPBeliefModel, entropy_bits
from ._data import phac2_recordings, pr2_hold_recordings, simulated_phac_recordings, vt60_recordings
from ._env import REWARDS, ExplorationEnv
from ._episodes import Episode, run_episode
from ._evaluate import ExplorationClassifier, ExplorationResults, evaluate_exploration
from ._live import ENERGY_COSTS, PHAC_EPS, TIME_COSTS, SimulatedPHACEnv, ep_features, simulated_recordings
from ._plot import plot_exploration
from ._policies import POLICIES, FixedOrderPolicy, GreedyInfoGainPolicy, Policy, RandomPolicy, make_policy
from ._replay import ReplayEnv

__all__ = [
    "ENERGY_COSTS",
    "EPBeliefModel",
    "Episode",
    "ExplorationClassifier",
    "ExplorationEnv",
    "ExplorationResults",
    "FixedOrderPolicy",
    "GreedyInfoGainPolicy",
    "PHAC_EPS",
    "POLICIES",
    "Policy",
    "REWARDS",
    "RandomPolicy",
    "ReplayEnv",
    "SimulatedPHACEnv",
    "TIME_COSTS",
    "entropy_bits",
    "ep_features",
    "evaluate_exploration",
    "make_policy",
    "phac2_recordings",
    "pr2_hold_recordings",
    "plot_exploration",
    "run_episode",
    "simulated_phac_recordings",
    "simulated_recordings",
    "vt60_recordings",
]
