"""What the benchmark runs: a registry of benchmark tasks, each a registered task, its protocol and named pipelines.

A :class:`BenchmarkTask` is the MOABB split made small: ``setup(data_home, fast, seed, memory)`` loads the task's
data (a few objects in fast mode), picks its protocol and computes the label-free inputs its pipelines share (cached
by ``memory``); every :class:`BenchmarkPipeline` is a factory returning a fresh estimator and the name of the input
it takes. :func:`~hapticlearn.benchmark.run_benchmark` puts them through
:class:`~hapticlearn.evaluation.Evaluation`; nothing here fits or scores.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..evaluation import TaskData

__all__ = [
    "FAMILIES",
    "BenchmarkPipeline",
    "BenchmarkSetup",
    "BenchmarkTask",
    "get_benchmark_task",
    "list_benchmark_tasks",
    "register_benchmark_task",
]

#: What kind of method a row is: a paper's method as its reproduction builds it, a modern classical baseline, a
#: neural network trained on this task's data, or a fusion of two modalities.
FAMILIES = ("paper", "classical", "neural", "fusion")


@dataclass(frozen=True)
class BenchmarkPipeline:
    """One named method of a task: ``make(seed, fast)`` returns a fresh estimator fed the input ``input``.

    ``input`` names an entry of :attr:`BenchmarkSetup.inputs` (``None``: the task's own ``X``); ``leaky`` marks a
    pipeline that sees test labels by design (reported beside, never ranked with, the honest ones); ``slow`` ones
    are left out of ``--fast`` runs.
    """

    make: Callable[[int, bool], Any]
    input: str | None = None
    family: str = "classical"
    leaky: bool = False
    slow: bool = False
    description: str = ""

    def __post_init__(self) -> None:
        if self.family not in FAMILIES:
            raise ValueError(f"BenchmarkPipeline: family must be one of {FAMILIES}, got {self.family!r}")


@dataclass
class BenchmarkSetup:
    """What :meth:`BenchmarkTask.setup` returns: the data, the protocol and the shared, label-free inputs."""

    data: TaskData
    protocol: Any
    inputs: Mapping[str, Any] = field(default_factory=dict)
    note: str = ""


@dataclass(frozen=True)
class BenchmarkTask:
    """A row group of the leaderboard: a registered task under one protocol, with its pipelines.

    Parameters
    ----------
    name : str
        Leaderboard name, e.g. ``"phac2/adjectives@penn"``.
    task : str
        The registered task (:func:`hapticlearn.evaluation.get_task`) whose name, target and data kind are recorded.
    setup : callable
        ``setup(data_home, fast, seed, memory) -> BenchmarkSetup``.
    pipelines : mapping of str to BenchmarkPipeline
    metric : str
        The leaderboard's headline metric (a scorer of the task's kind).
    scoring : tuple of str
        Every metric scored (default: the headline metric only).
    protocol : str
        One line saying how objects are split (printed beside every number).
    real : bool
        Real data (needs the shared datasets) or simulated.
    """

    name: str
    task: str
    setup: Callable[..., BenchmarkSetup]
    pipelines: Mapping[str, BenchmarkPipeline]
    metric: str
    protocol: str
    scoring: tuple[str, ...] = ()
    real: bool = True
    description: str = ""

    def scorers(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys((self.metric, *self.scoring)))


BENCHMARK_TASKS: dict[str, BenchmarkTask] = {}


def register_benchmark_task(task: BenchmarkTask, *, overwrite: bool = False) -> BenchmarkTask:
    """Add ``task`` to the benchmark; refuses to replace a name unless ``overwrite=True``."""
    if task.name in BENCHMARK_TASKS and not overwrite:
        raise ValueError(f"benchmark task {task.name!r} is already registered; pass overwrite=True to replace it")
    BENCHMARK_TASKS[task.name] = task
    return task


def _load_builtin() -> None:
    from . import _tactile, _visuotactile  # noqa: F401  (register the built-in benchmark tasks)


def list_benchmark_tasks(real: bool | None = None) -> list[str]:
    """Names of the benchmark tasks, in registration order; ``real=True`` or ``False`` filters."""
    _load_builtin()
    return [n for n, t in BENCHMARK_TASKS.items() if real is None or t.real == real]


def get_benchmark_task(name: str | BenchmarkTask) -> BenchmarkTask:
    """A benchmark task by name (a :class:`BenchmarkTask` is returned as it is)."""
    if isinstance(name, BenchmarkTask):
        return name
    _load_builtin()
    try:
        return BENCHMARK_TASKS[name]
    except KeyError:
        raise KeyError(f"unknown benchmark task {name!r}; choose from {list(BENCHMARK_TASKS)}") from None
