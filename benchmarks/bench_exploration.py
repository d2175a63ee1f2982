"""CPU time of one live exploration episode (issue 19's goal: under 0.5 s), beside the simulator alone.

Episodes of :class:`~hapticlearn.exploration.SimulatedPHACEnv` (a new simulated object each, all five EPs allowed):
the fixed order without a belief model, and greedy information gain with one (fitted first, untimed, on a small
simulated corpus). Reference measured in the same run: ``simulate("phac", n_objects=1, n_trials=1)``, the
simulator's cost of the one trial every episode needs. CPU time is ``time.process_time`` (this process only, so
load from other processes does not count); median and maximum over ``--episodes`` episodes.
Usage: ``python benchmarks/bench_exploration.py [--episodes N]`` (default 20).
"""

from __future__ import annotations

import argparse
import statistics
import time

from threadpoolctl import threadpool_limits


def cpu(fn, *args, **kwargs) -> float:
    start = time.process_time()
    fn(*args, **kwargs)
    return time.process_time() - start


def main() -> None:
    from hapticlearn.exploration import (
        EPBeliefModel,
        FixedOrderPolicy,
        GreedyInfoGainPolicy,
        SimulatedPHACEnv,
        run_episode,
        simulated_recordings,
    )
    from hapticlearn.sim import simulate

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    args = parser.parse_args()
    X, y, groups, _ = simulated_recordings(12, 2, random_state=0)
    belief = EPBeliefModel().fit(X, y, groups)
    plain, informed = SimulatedPHACEnv(), SimulatedPHACEnv(belief)
    simulate("phac", n_objects=1, n_trials=1, random_state=10**6)  # warm caches, untimed
    times: dict[str, list[float]] = {"simulate one trial (reference)": [], "episode, fixed order, no belief": [],
                                     "episode, greedy + belief": []}
    with threadpool_limits(1):
        for k in range(args.episodes):  # interleaved, so a burst of load hits all alike
            times["simulate one trial (reference)"].append(
                cpu(simulate, "phac", n_objects=1, n_trials=1, random_state=1000 + k))
            times["episode, fixed order, no belief"].append(cpu(run_episode, plain, FixedOrderPolicy(), seed=1000 + k))
            times["episode, greedy + belief"].append(cpu(run_episode, informed, GreedyInfoGainPolicy(), seed=1000 + k))
    ref = statistics.median(times["simulate one trial (reference)"])
    print(f"{'what':<34} {'median CPU s':>12} {'max CPU s':>10} {'median / simulate':>18}  ({args.episodes} each)")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"{name:<34} {median:>12.3f} {max(values):>10.3f} {median / ref:>18.2f}")
    worst = statistics.median(times["episode, greedy + belief"])
    print(f"goal (< 0.5 s of CPU per episode): {'met' if worst < 0.5 else 'NOT met'} (greedy median {worst:.3f} s)")


if __name__ == "__main__":
    main()
