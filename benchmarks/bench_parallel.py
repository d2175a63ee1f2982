"""Parallel feature extraction and evaluation: equality across n_jobs and a Dask cluster, and speed with 1–2 workers.

Two workloads, the ones issue 20 names:

- penn-mode ``PHACStaticFeatures`` (budget-limited Nelder–Mead fits, ~0.2 s per trial on a free core) on simulated
  demo trials, batched :data:`~hapticlearn.features._phac_static.TRIALS_PER_TASK` trials per task;
- a 20-fold evaluation (``demo/material``, 20 repeated object shuffle splits, a random forest on channel
  statistics, beside the chance and majority baselines).

Each runs serially, on ``n_jobs`` loky processes and on a ``distributed.LocalCluster`` through
``joblib.parallel_config(backend="dask")``; the results must be equal (``np.array_equal`` / identical tidy tables).
Wall time and CPU time (this process and its worker processes, by psutil) are printed with the load average: a
shared machine inflates wall time, and this one gives about one core of throughput, so 2 workers are not expected
to be faster here. ``benchmarks/gpu_scaling.py`` measures 1–16 workers on a 16-core machine.

``--modern DATA_HOME`` adds the single-process figure of the vectorised TDC fit (modern static features of the real
biotac-slide-20mat corpus, paired against the scalar fit, beside the loading time).

``python benchmarks/bench_parallel.py [--trials 32] [--folds 20] [--workers 1 2] [--no-dask] [--modern DATA_HOME]``
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from collections.abc import Callable
from typing import Any

import joblib
import numpy as np
import pandas as pd
import psutil

warnings.filterwarnings("ignore", category=RuntimeWarning)  # NaN time constants of flat simulated TDC


def penn_features(n_trials: int):
    """A fitted penn-mode transformer and its trials (one finger, the 300-frame slide EP)."""
    from hapticlearn.features import PHACStaticFeatures
    from hapticlearn.sim import make_demo_trials

    trials = make_demo_trials(n_objects=n_trials, n_trials=1, random_state=0)
    fx = PHACStaticFeatures(mode="penn", eps=["slide"], fingers=("biotac0",), gripper=None).fit(trials)
    return fx, trials


def evaluation(n_folds: int, n_estimators: int = 100) -> Callable[[Any], pd.DataFrame]:
    """``run(n_jobs) -> frame``: a fresh Evaluation of ``n_folds`` object shuffle splits each time (no resume)."""
    from sklearn.ensemble import RandomForestClassifier
    from sklearn.pipeline import make_pipeline

    from hapticlearn.evaluation import Evaluation
    from hapticlearn.features import ChannelStatistics
    from hapticlearn.model_selection import RepeatedObjectShuffleSplit

    data = Evaluation("demo/material").load()

    def run(n_jobs):
        ev = Evaluation("demo/material", RepeatedObjectShuffleSplit(n_folds, random_state=0), data=data)
        pipe = make_pipeline(ChannelStatistics(), RandomForestClassifier(n_estimators, random_state=0))
        return ev.run({"rf": pipe}, n_jobs=n_jobs).frame

    return run


def _cpu_seconds() -> float:
    """CPU time of this process and every live child (loky and Dask workers stay alive between calls)."""
    me = psutil.Process()
    total = sum(me.cpu_times()[:2])
    for child in me.children(recursive=True):
        try:
            total += sum(child.cpu_times()[:2])
        except psutil.NoSuchProcess:
            pass
    return total


def timed(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    """``(result, wall s, cpu s)``; CPU of workers that exit during ``fn`` is not counted (loky's do not)."""
    cpu0, wall0 = _cpu_seconds(), time.perf_counter()
    out = fn()
    return out, time.perf_counter() - wall0, _cpu_seconds() - cpu0


def _equal(a, b) -> bool:
    if isinstance(a, pd.DataFrame):
        try:
            pd.testing.assert_frame_equal(a, b)
        except AssertionError:
            return False
        return True
    return bool(np.array_equal(a, b, equal_nan=True))


def measure(
    name: str, run: Callable[[Any], Any], workers: list[int], *, warm: Callable[[Any], Any] | None = None,
    client=None,
) -> list[dict]:
    """Time ``run(n_jobs)`` serially, on each worker count (loky) and on ``client``'s cluster; check equality."""
    rows = []
    reference = None
    for w in workers:
        if warm is not None and w > 1:
            warm(w)  # start the worker processes and import hapticlearn there, outside the timing
        out, wall, cpu = timed(lambda w=w: run(w))
        reference = out if reference is None else reference
        rows.append({"workload": name, "backend": "serial" if w == 1 else "loky", "workers": w, "wall_s": wall,
                     "cpu_s": cpu, "equal_to_serial": _equal(out, reference)})
    if client is not None:
        n = len(client.scheduler_info()["workers"])
        with joblib.parallel_config(backend="dask"):
            if warm is not None:
                warm(None)
            out, wall, cpu = timed(lambda: run(None))
        rows.append({"workload": name, "backend": "dask LocalCluster", "workers": n, "wall_s": wall, "cpu_s": cpu,
                     "equal_to_serial": _equal(out, reference)})
    base = rows[0]["wall_s"]
    for r in rows:
        r["speed_up"] = base / r["wall_s"]
    return rows


def modern_speed(data_home: str, repeats: int = 3) -> None:
    """Modern static features of the real biotac-slide-20mat corpus: vectorised TDC fit vs the scalar one, paired.

    The scalar run puts :func:`modern_tdc_time_constant` (Brent per finger-EP) back in place of the batch fit;
    the two alternate ``repeats`` times in one process and the best of each is printed beside the loading time.
    """
    from hapticlearn.datasets import load_biotac_slide
    from hapticlearn.features import PHACStaticFeatures
    from hapticlearn.features import _phac_math as pm

    trials, load_wall, load_cpu = timed(lambda: load_biotac_slide(data_home=data_home, verbose=False))
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(trials)
    vectorised = pm.modern_tdc_time_constants

    def scalar(ys, sfreq):
        rates = np.broadcast_to(np.asarray(sfreq, dtype=float), (len(ys),))
        return np.array([pm.modern_tdc_time_constant(y, fs) for y, fs in zip(ys, rates)])

    best = {"vectorised": (np.inf, np.inf), "scalar": (np.inf, np.inf)}
    out = {}
    for _ in range(repeats):
        for name, fit in (("scalar", scalar), ("vectorised", vectorised)):
            pm.modern_tdc_time_constants = fit
            try:
                out[name], wall, cpu = timed(lambda: fx.transform(trials))
            finally:
                pm.modern_tdc_time_constants = vectorised
            best[name] = min(best[name], (wall, cpu))
    tau = fx.get_feature_names_out() == "slide__biotac0__TDC__time_constant"
    same = np.array_equal(out["scalar"][:, ~tau], out["vectorised"][:, ~tau], equal_nan=True)
    rel = np.nanmax(np.abs(out["scalar"][:, tau] - out["vectorised"][:, tau]) / np.abs(out["scalar"][:, tau]))
    print(f"\nmodern static features, {len(trials)} real biotac-slide-20mat trials (best of {repeats}, paired)")
    print(f"  loading (load_biotac_slide)   wall {load_wall:7.2f} s   cpu {load_cpu:7.2f} s")
    for name, (wall, cpu) in best.items():
        print(f"  features, {name:<10} TDC   wall {wall:7.2f} s   cpu {cpu:7.2f} s   "
              f"cpu / loading cpu {cpu / load_cpu:5.2f}")
    print(f"  other columns identical: {same}; TDC time constants max relative difference {rel:.1e}")


def print_table(rows: list[dict]) -> None:
    print(f"{'workload':<28}{'backend':<20}{'workers':>8}{'wall s':>9}{'cpu s':>9}{'speed-up':>10}  equal")
    for r in rows:
        print(f"{r['workload']:<28}{r['backend']:<20}{r['workers']:>8}{r['wall_s']:>9.2f}{r['cpu_s']:>9.2f}"
              f"{r['speed_up']:>10.2f}  {r['equal_to_serial']}")


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=32, help="penn-mode trials (8 per task)")
    parser.add_argument("--folds", type=int, default=20)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--modern", metavar="DATA_HOME", help="also time modern features on biotac-slide-20mat")
    args = parser.parse_args(argv)
    if args.workers[0] != 1:
        args.workers = [1, *args.workers]
    print(f"{os.cpu_count()} CPUs, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} at the start")

    fx, trials = penn_features(args.trials)
    small = trials[: max(args.workers)]

    def features(n_jobs):
        return fx.set_params(n_jobs=n_jobs).transform(trials)

    def warm_features(n_jobs):
        return fx.set_params(n_jobs=n_jobs).transform(small)

    run_eval = evaluation(args.folds)
    client = cluster = None
    if not args.no_dask:
        import distributed

        cluster = distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                                           dashboard_address=None)
        client = distributed.Client(cluster)
    try:
        rows = measure(f"penn features ({args.trials} trials)", features, args.workers, warm=warm_features,
                       client=client)
        rows += measure(f"evaluation ({args.folds} folds)", run_eval, args.workers, client=client)
    finally:
        if client is not None:
            client.close()
            cluster.close()
    print_table(rows)
    if args.modern:
        modern_speed(args.modern)
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} at the end")
    return rows


if __name__ == "__main__":
    main()
