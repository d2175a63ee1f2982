"""`run_benchmark`: every selected pipeline of every selected task through :class:`Evaluation`, one tidy table.

No loop of its own over folds: per task, the chance and majority baselines are one :class:`Evaluation` and every
pipeline another (so each pipeline's CPU and wall time is measured on its own, and a rerun with one new pipeline
costs only that pipeline: finished pipelines are read back from ``out``). The label-free inputs are computed once
per task and cached with :class:`joblib.Memory` under ``out/cache``.

Layout of ``out``::

    results.csv            the tidy table of every task (Results.frame + benchmark columns)
    leaderboard.{csv,md}   one row per task x pipeline (headline metric, CI, chance, majority, times)
    index.html             the leaderboard page, one plot per task
    benchmark.json         run record: tasks, pipelines, seeds, skipped tasks and why, wall and CPU time
    tasks/<task>/<pipeline>/   each Evaluation's Results (results.csv, results.json, folds.json)
    tasks/<task>/summary.csv   Results.summary of every pipeline of the task, with CIs over objects
    cache/                 the cached inputs
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..evaluation import BASELINES, Evaluation, Results, get_task
from ..utils import logger, run_record, write_json
from ._spec import BenchmarkTask, get_benchmark_task, list_benchmark_tasks

__all__ = ["BenchmarkResults", "on_device", "run_benchmark", "slug"]

#: Columns added to Results.frame in the benchmark's tidy table.
EXTRA_COLUMNS = ("benchmark_task", "protocol", "family", "cpu_s", "wall_s")


def slug(name: str) -> str:
    """A folder name for a task or pipeline name (``phac2/adjectives@penn`` -> ``phac2_adjectives-penn``)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name.replace("@", "-")).strip("_")


@dataclass
class BenchmarkResults:
    """What :func:`run_benchmark` returns: the tidy table, every task's :class:`Results` and the run record."""

    frame: pd.DataFrame
    results: dict[str, dict[str, Results]] = field(default_factory=dict)
    timings: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    record: dict[str, Any] = field(default_factory=dict)
    summaries: dict[str, dict[str, pd.DataFrame]] = field(default_factory=dict)

    def leaderboard(self) -> pd.DataFrame:
        """One row per task and pipeline; see :func:`hapticlearn.benchmark.leaderboard`."""
        from ._leaderboard import leaderboard

        return leaderboard(self)


def _data_missing(task: BenchmarkTask, data_home) -> str | None:
    """Why a real task cannot run here (its dataset folder is absent), or None."""
    if not task.real:
        return None
    from ..datasets import get_data_home

    dataset = get_task(task.task).dataset
    home = Path(data_home) if data_home is not None else Path(get_data_home())
    if not (home / dataset).is_dir():
        return f"dataset {dataset!r} not found under {home} (set --data-home or $HAPTICLEARN_DATA)"
    return None


def on_device(estimator, device: str | None):
    """``estimator`` with every ``device`` parameter (its own or a nested step's) set to ``device``."""
    if device is None:
        return estimator
    keys = [k for k in estimator.get_params(deep=True) if k == "device" or k.endswith("__device")]
    return estimator.set_params(**dict.fromkeys(keys, device)) if keys else estimator


def _fingerprint(pipes: dict, protocol, data) -> str:
    """What a stored pipeline result must match to be reused: the estimators, the protocol and the trials."""
    from sklearn import config_context

    with config_context(print_changed_only=False):
        text = json.dumps([{n: repr(p) for n, p in pipes.items()}, repr(protocol), data.trial_ids.tolist()],
                          default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _run_one(evaluation: Evaluation, folder: Path, pipes: dict, X: dict, leaky: Iterable[str], overwrite: bool):
    """Results of one Evaluation with its CPU and wall seconds; read back from ``folder`` when the same estimators
    finished there earlier on the same trials and protocol (else recomputed)."""
    timing_file = folder / "timing.json"
    digest = _fingerprint(pipes, evaluation.protocol, evaluation.data)
    if (folder / "results.json").exists() and not overwrite and timing_file.exists():
        timing = json.loads(timing_file.read_text())
        if timing.get("fingerprint") == digest:
            logger.info("benchmark: %s finished earlier, reading it back", folder)
            return Results.load(folder), {**timing, "reused": True}
    evaluation.overwrite = True  # a stale result of other estimators (or an unfinished run) is replaced
    cpu0, wall0 = time.process_time(), time.perf_counter()
    results = evaluation.run(pipes, X=X, leaky=leaky)
    timing = {"cpu_s": time.process_time() - cpu0, "wall_s": time.perf_counter() - wall0, "fingerprint": digest}
    write_json(timing_file, timing, overwrite=True)
    return results, {**timing, "reused": False}


def run_benchmark(
    out: str | os.PathLike,
    *,
    tasks: Iterable[str] | None = None,
    pipelines: Iterable[str] | None = None,
    fast: bool = False,
    seed: int = 0,
    data_home: str | os.PathLike | None = None,
    overwrite: bool = False,
    n_threads: int | None = None,
    device: str | None = None,
    only_finished: bool = False,
) -> BenchmarkResults:
    """Run the benchmark into ``out`` and write the tidy results, the leaderboard and the per-task details.

    ``tasks``: benchmark task names (default: all; real tasks whose dataset is absent are skipped, and the
    reason recorded). ``pipelines``: pipeline names to keep (default: all; ``--fast`` leaves the slow ones out).
    ``overwrite``: recompute pipelines that finished earlier (default: read them back). ``n_threads``: cap on the
    BLAS/OpenMP threads (1 on a shared machine: oversubscribed OpenMP ran gradient boosting many times slower).
    ``only_finished``: compute nothing new, only gather the pipelines that finished under ``out`` (the leaderboard
    of what ran, e.g. after runs of one task at a time). ``device``: torch device of the neural pipelines
    (``"cuda"``; default each pipeline's, the CPU). Same seed, same numbers.
    """
    if n_threads is not None:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(n_threads):
            return run_benchmark(out, tasks=tasks, pipelines=pipelines, fast=fast, seed=seed, data_home=data_home,
                                 overwrite=overwrite, device=device, only_finished=only_finished)
    out = Path(out)
    names = list(tasks) if tasks is not None else list_benchmark_tasks()
    selected = [get_benchmark_task(n) for n in names]  # unknown names fail before anything runs
    wanted = set(pipelines) if pipelines is not None else None
    if wanted is not None:
        known = {p for t in selected for p in t.pipelines}
        unknown = sorted(wanted - known - set(BASELINES))
        if unknown:
            raise ValueError(f"unknown pipelines {unknown}; the selected tasks have {sorted(known)}")
    out.mkdir(parents=True, exist_ok=True)
    from joblib import Memory

    memory = Memory(out / "cache", verbose=0)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    frames, all_results, timings, skipped, summaries = [], {}, {}, {}, {}
    for task in selected:
        reason = _data_missing(task, data_home)
        if reason is not None:
            logger.warning("benchmark: skipping %s: %s", task.name, reason)
            skipped[task.name] = reason
            continue
        pipes = {n: p for n, p in task.pipelines.items()
                 if (wanted is None or n in wanted) and not (fast and p.slow)}
        if not pipes:
            skipped[task.name] = "no selected pipeline"
            continue
        folder = out / "tasks" / slug(task.name)
        if only_finished:
            pipes = {n: p for n, p in pipes.items() if (folder / slug(n) / "results.json").exists()}
            if not pipes:
                skipped[task.name] = "no finished pipeline under out"
                continue
        task_results: dict[str, Results] = {}
        if only_finished:  # read back what finished, as it was stored: no data, no inputs, no fits
            timings[task.name] = {}
            for name in ("baselines", *pipes):
                task_results[name] = Results.load(folder / slug(name))
                stored = folder / slug(name) / "timing.json"
                timings[task.name][name] = {**(json.loads(stored.read_text()) if stored.exists() else
                                               {"cpu_s": float("nan"), "wall_s": float("nan")}), "reused": True}
        else:
            t_cpu, t_wall = time.process_time(), time.perf_counter()
            setup = task.setup(data_home, fast, seed, memory)
            timings[task.name] = {"inputs": {"cpu_s": time.process_time() - t_cpu,
                                             "wall_s": time.perf_counter() - t_wall}}
            logger.info("benchmark %s: %d rows, %d objects, %s", task.name, len(setup.data.groups),
                        len(set(setup.data.groups.tolist())), task.protocol)

            def evaluation(sub: str, task=task, setup=setup, folder=folder) -> Evaluation:
                return Evaluation(task.task, setup.protocol, task.scorers(), out=folder / sub, random_state=seed,
                                  baselines=False, data=setup.data, overwrite=overwrite)

            base = {n: make(seed) for n, make in BASELINES.items()}
            res, timing = _run_one(evaluation("baselines"), folder / "baselines", base, {}, (), overwrite)
            task_results["baselines"], timings[task.name]["baselines"] = res, timing
            for name, spec in pipes.items():
                X = {name: setup.inputs[spec.input]} if spec.input is not None else {}
                estimator = on_device(spec.make(seed, fast), device)
                res, timing = _run_one(evaluation(slug(name)), folder / slug(name), {name: estimator}, X,
                                       [name] if spec.leaky else [], overwrite)
                task_results[name], timings[task.name][name] = res, timing
                logger.info("benchmark %s %s: %.1f s CPU, %.1f s wall", task.name, name, timing["cpu_s"],
                            timing["wall_s"])
        families = {n: p.family for n, p in pipes.items()} | dict.fromkeys(BASELINES, "baseline")
        for name, res in task_results.items():
            f = res.frame.copy()
            f["benchmark_task"], f["protocol"] = task.name, task.protocol
            f["family"] = f["pipeline"].map(families)
            f["cpu_s"], f["wall_s"] = timings[task.name][name]["cpu_s"], timings[task.name][name]["wall_s"]
            frames.append(f)
        summaries[task.name] = {n: _summary(r, task.metric) for n, r in task_results.items()}  # CIs: once
        _write_csv(pd.concat(summaries[task.name].values(), ignore_index=True), folder / "summary.csv")
        all_results[task.name] = task_results
    frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(EXTRA_COLUMNS))
    record = run_record({"tasks": names, "pipelines": sorted(wanted) if wanted else None, "fast": fast,
                         "data_home": None if data_home is None else str(data_home)}, seed)
    record.update(skipped=skipped, timings=timings,
                  total={"cpu_s": time.process_time() - cpu0, "wall_s": time.perf_counter() - wall0},
                  note="cpu_s is time.process_time of this process (all its threads); wall_s is elapsed time")
    bench = BenchmarkResults(frame, all_results, timings, record, summaries)
    _write_csv(frame, out / "results.csv")
    write_json(out / "benchmark.json", record, overwrite=True)
    from ._leaderboard import write_leaderboard

    write_leaderboard(bench, out)
    return bench


def _summary(results: Results, metric: str, n_boot: int = 1000) -> pd.DataFrame:
    """``Results.summary`` with its bootstrap CI over test objects on the headline rows (``metric``, all labels)
    only: the per-label CIs of 24 adjectives x 3 metrics took longer than the models on a loaded machine."""
    out = results.summary(ci=False)
    out["ci_low"], out["ci_high"] = np.nan, np.nan
    for i in out.index[(out["metric"] == metric) & (out["label"] == "")]:
        out.loc[i, ["ci_low", "ci_high"]] = results._ci(out.at[i, "pipeline"], metric, "", n_boot, 0.95, 0)[:2]
    return out


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` atomically (a temporary file renamed over the target)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    frame.to_csv(tmp, index=False)
    os.replace(tmp, path)
