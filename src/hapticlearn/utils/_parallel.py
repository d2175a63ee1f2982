"""Ordered joblib parallelism shared by the transformers that split their work into batches."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from joblib import Parallel, delayed, effective_n_jobs

from ._logging import progress

__all__ = ["run_batches"]


def run_batches(func: Callable, args: Sequence[tuple], *, n_jobs: int | None = None, desc: str = "") -> list:
    """``[func(*a) for a in args]``, on ``n_jobs`` joblib workers when that is more than one.

    The order of the results is the order of ``args`` whatever the backend (loky processes, threads,
    or a Dask cluster through ``joblib.parallel_config(backend="dask")``). ``n_jobs=None`` follows
    the active ``joblib.parallel_config`` (1 outside one).
    """
    if effective_n_jobs(n_jobs) == 1:
        return [func(*a) for a in progress(args, desc=desc, total=len(args))]
    tasks = Parallel(n_jobs=n_jobs, return_as="generator")(delayed(func)(*a) for a in args)
    return list(progress(tasks, desc=f"{desc} ({effective_n_jobs(n_jobs)} workers)", total=len(args)))
