"""The leakage canary on a benchmark row: the same pipeline, protocol and inputs with labels permuted across objects.

A score that beats a goal by a wide margin is checked before it is reported: with every object given another
object's labels, an honest pipeline must score inside the permutation null interval
(:func:`~hapticlearn.evaluation.permutation_interval`); a score above it means something leaked.
"""

from __future__ import annotations

import os
from typing import Any

from ..evaluation import Evaluation, permutation_interval, permute_labels_across_objects
from ._runner import on_device, slug
from ._spec import get_benchmark_task

__all__ = ["run_canary"]


def run_canary(task: str, pipeline: str, out: str | os.PathLike, *, fast: bool = False, seed: int = 0,
               data_home=None, memory=None, device: str | None = None) -> dict[str, Any]:
    """``{"observed", "low", "high", "passed", ...}`` of ``pipeline`` on ``task`` with labels permuted across
    objects (seeded); the permuted run's :class:`Results` go to ``out/<task>/<pipeline>``."""
    bt = get_benchmark_task(task)
    if pipeline not in bt.pipelines:
        raise KeyError(f"task {task!r} has no pipeline {pipeline!r}; choose from {list(bt.pipelines)}")
    spec = bt.pipelines[pipeline]
    setup = bt.setup(data_home, fast, seed, memory)
    permuted = permute_labels_across_objects(setup.data, random_state=seed)
    evaluation = Evaluation(bt.task, setup.protocol, bt.scorers(), out=os.path.join(out, slug(task), slug(pipeline)),
                            random_state=seed, baselines=False, data=permuted, overwrite=True)
    X = {pipeline: setup.inputs[spec.input]} if spec.input is not None else {}
    results = evaluation.run({pipeline: on_device(spec.make(seed, fast), device)}, X=X)
    observed, low, high = permutation_interval(results, pipeline, bt.metric, random_state=seed)
    return {"task": task, "pipeline": pipeline, "metric": bt.metric, "observed": observed, "low": low, "high": high,
            "passed": bool(observed <= high), "level": 0.99, "seed": seed}
