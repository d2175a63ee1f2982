"""The benchmark: every method on every real corpus in one leaderboard, on the evaluation spine.

``run_benchmark(out, tasks=..., pipelines=..., fast=...)`` puts each registered :class:`BenchmarkTask`'s pipelines
through :class:`~hapticlearn.evaluation.Evaluation` (objects held out wherever the corpus allows, chance and
majority beside every score) and writes the tidy results, the leaderboard (CSV, Markdown, HTML) and the per-task
details; ``hapticlearn benchmark`` is the same from the command line.
"""

from ._canary import run_canary
from ._leaderboard import LEADERBOARD_COLUMNS, leaderboard, to_markdown, write_leaderboard
from ._protocols import RepeatedObjectGroupKFold
from ._runner import BenchmarkResults, run_benchmark, slug
from ._spec import (
    FAMILIES,
    BenchmarkPipeline,
    BenchmarkSetup,
    BenchmarkTask,
    get_benchmark_task,
    list_benchmark_tasks,
    register_benchmark_task,
)
from ._threshold import ObjectSelectThresholdClassifier, ObjectThresholdClassifier

__all__ = [
    "FAMILIES",
    "LEADERBOARD_COLUMNS",
    "BenchmarkPipeline",
    "BenchmarkResults",
    "BenchmarkSetup",
    "BenchmarkTask",
    "ObjectSelectThresholdClassifier",
    "ObjectThresholdClassifier",
    "RepeatedObjectGroupKFold",
    "get_benchmark_task",
    "leaderboard",
    "list_benchmark_tasks",
    "register_benchmark_task",
    "run_benchmark",
    "run_canary",
    "slug",
    "to_markdown",
    "write_leaderboard",
]
