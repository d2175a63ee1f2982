"""Distributed hyperparameter search: the same small study with 1 and 2 worker processes, timed, counts checked.

The study: ``NicoLSTMClassifier`` (a few epochs, no early stopping) on a tiny simulated array corpus, a two-parameter
space, ``--trials`` trials, TPE with a fixed study seed; each run is a fresh study in a temporary SQLite file (the
default storage) or, with ``--storage postgresql://...``, a fresh study name on that server. ``n_workers=1`` runs
in this process; ``n_workers=2`` starts two worker processes (from a fork server that imports torch once; an
untimed 2-trial warm-up starts it before the timed runs). Every run must end with exactly ``--trials`` finished
trials, each trial number once, nothing running or waiting; a failed trial may only be a surplus that a race
created and gave up before drawing parameters (their count is printed).

Printed beside wall time: CPU time of this process and of the workers (each reports its own), and the load
average. This machine gives about one core of throughput to the whole team, so 2 workers are not expected to be
faster here; on a free multi-core machine the search itself parallelises, the per-trial storage round trips and
the first fit of each process (importing torch._dynamo) are the fixed costs.

``python benchmarks/bench_tune.py [--trials 12] [--epochs 5] [--workers 1 2] [--storage URL]``
"""

from __future__ import annotations

import argparse
import logging
import os
import re
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np


class _WorkerCPU(logging.Handler):
    """Collects the CPU seconds each worker process reports when it ends."""

    def __init__(self):
        super().__init__(logging.INFO)
        self.seconds: list[float] = []

    def emit(self, record):
        match = re.search(r"in ([0-9.]+) s of CPU", record.getMessage())
        if match:
            self.seconds.append(float(match.group(1)))


def _data(n_objects=8, per_object=4, shape=(4, 30), seed=0):
    rng = np.random.default_rng(seed)
    groups = np.repeat([f"obj{k}" for k in range(n_objects)], per_object)
    y = np.repeat(np.array(["soft", "hard"] * (n_objects // 2)), per_object)
    X = rng.normal(size=(len(y), *shape)).astype(np.float32)
    X[y == "hard", 0] += 1.0
    return X, y, groups


def _check(study, n_trials: int) -> int:
    """Assert the counts of a finished study; returns its number of surplus (failed, unrun) trials."""
    states = [t.state.name for t in study.trials]
    done = sum(s in ("COMPLETE", "PRUNED") for s in states)
    assert done == n_trials, f"{done} finished trials, expected {n_trials}"
    assert "RUNNING" not in states and "WAITING" not in states, states
    assert sorted(t.number for t in study.trials) == list(range(len(study.trials)))
    failed = [t for t in study.trials if t.state.name == "FAIL"]
    assert all("surplus" in t.user_attrs and not t.params for t in failed), failed
    return len(failed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--epochs", type=int, default=5)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--storage", default=None, help="an RDB URL (default: a temporary SQLite file per run)")
    args = parser.parse_args()

    import torch

    from hapticlearn.models.torch import NicoLSTMClassifier, tune

    torch.set_num_threads(1)
    logger = logging.getLogger("hapticlearn")
    cpu = _WorkerCPU()
    logger.addHandler(cpu)
    logger.setLevel(logging.INFO)
    X, y, groups = _data()
    template = NicoLSTMClassifier(max_epochs=args.epochs, patience=None, validation_fraction=0.25, random_state=0)
    space = {"batch_size": ("int", 4, 16), "n_units": ("int", 4, 16)}

    with tempfile.TemporaryDirectory() as tmp:
        def run(n_workers: int, n_trials: int):
            name = f"bench-{n_workers}-{uuid.uuid4().hex[:8]}"
            storage = args.storage or str(Path(tmp) / f"{name}.db")
            cpu.seconds.clear()
            wall, own = time.perf_counter(), time.process_time()
            study = tune(template, X, y, groups=groups, space=space, n_trials=n_trials, storage=storage,
                         study_name=name, random_state=0, n_workers=n_workers, heartbeat_interval=5)
            return study, time.perf_counter() - wall, time.process_time() - own, sum(cpu.seconds)

        run(1, 1)  # warm-up: the first fit of this process imports torch._dynamo
        if max(args.workers) > 1:
            run(2, 2)  # warm-up: starts the fork server
        print(f"{args.trials} trials, {args.epochs} epochs each, storage "
              f"{'SQLite (temporary file)' if args.storage is None else args.storage.split('@')[-1]}; "
              f"load average before {os.getloadavg()[0]:.2f}")
        print(f"{'workers':>7}  {'wall s':>7}  {'CPU here s':>10}  {'CPU workers s':>13}  {'trials/s':>8}  "
              f"{'surplus':>7}  {'best':>8}")
        base = None
        for n_workers in args.workers:
            study, wall, own, workers = run(n_workers, args.trials)
            surplus = _check(study, args.trials)
            base = base or wall
            print(f"{n_workers:>7}  {wall:>7.2f}  {own:>10.2f}  {workers:>13.2f}  {args.trials / wall:>8.2f}  "
                  f"{surplus:>7}  {study.best_value:>8.4f}   speed-up {base / wall:.2f}x")
        print(f"load average after {os.getloadavg()[0]:.2f}; 'CPU workers' is what the worker processes report "
              "(0 for the in-process single worker)")


if __name__ == "__main__":
    main()
