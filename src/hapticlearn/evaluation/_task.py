"""`Task`: a named prediction problem on a dataset, with its target, its data and its default protocol.

A task answers what :class:`~hapticlearn.evaluation.Evaluation` needs to know before any pipeline runs: how
to load the data (a registered dataset, a simulated preset, a TrialSet file, or a loader of its own), which
label column(s) to predict and of which kind, whether the data are real or simulated, whether whole objects
can be held out at all, and the protocol used when none is given. Tasks are registered by name
(:func:`register_task`), as MOABB registers paradigms and datasets.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["KINDS", "Task", "TaskData", "get_task", "list_tasks", "register_task"]

#: Target kinds: one class per trial, a 0/1 indicator matrix, one class per output column, ordered classes.
KINDS = ("single", "multilabel", "multioutput", "graded")


@dataclass
class TaskData:
    """What a pipeline is evaluated on: inputs ``X`` (anything indexable by trial), targets and object ids.

    ``y`` is 1-D (single, graded), a 0/1 matrix (multilabel) or a 2-D array of class labels with one column
    per output (multioutput); ``classes`` lists the label or class names (for multioutput: the output names);
    ``groups`` is the object id of every trial and ``trial_ids`` its id; ``source`` is what they were taken from
    (the TrialSet, or a dataset's feature tables), for protocols that read shipped splits from it.
    """

    X: Any
    y: np.ndarray
    classes: np.ndarray
    groups: np.ndarray
    trial_ids: np.ndarray
    source: Any = None

    def __post_init__(self) -> None:
        self.y = np.asarray(self.y)
        self.groups = np.asarray(self.groups, dtype=object)
        self.trial_ids = np.asarray(self.trial_ids, dtype=object)
        n = len(self.groups)
        for what, value in (("y", self.y), ("trial_ids", self.trial_ids), ("X", self.X)):
            if len(value) != n:
                raise ValueError(f"TaskData: {what} has {len(value)} entries but there are {n} trials (groups)")
        if len(set(self.trial_ids.tolist())) != n:
            raise ValueError("TaskData: trial ids are not unique")


@dataclass(frozen=True)
class Task:
    """A named prediction problem.

    Parameters
    ----------
    name : str
        Registry name, e.g. ``"slide20/roughness"``.
    dataset : str
        A registered dataset name (:func:`hapticlearn.datasets.list_datasets`), ``"sim:<preset>"`` for a
        simulated preset (:func:`hapticlearn.sim.simulate`), ``"demo"``, or a path to a hapticlearn ``.h5`` file.
    target : str or tuple of str
        The label column passed to :meth:`TrialSet.labels` (``"object_id"``: the object itself); several
        columns make a multioutput target.
    kind : {"single", "multilabel", "multioutput", "graded"}
    data : {"real", "simulated"}
        Printed beside every number, so a simulated result never passes for a real one.
    protocol : callable, optional
        ``protocol(data, random_state) -> splitter`` (``data`` the loaded :class:`TaskData`): the default
        protocol. Default: 5-fold object-grouped CV.
    objects_held_out : bool, default=True
        ``False`` where whole objects cannot be held out for this target (one physical sample per class, as the
        20 sliding materials): the default protocol is then within-object and results carry ``object_overlap``.
    load_options : mapping
        Keyword arguments of the dataset loader or of ``simulate``.
    loader : callable, optional
        ``loader(data_home=None, **load_options) -> TaskData`` for data that are not a TrialSet (feature tables).
    description : str
    """

    name: str
    dataset: str
    target: str | tuple[str, ...]
    kind: str = "single"
    data: str = "real"
    protocol: Callable[[Any], Any] | None = field(default=None, compare=False)
    objects_held_out: bool = True
    load_options: Mapping[str, Any] = field(default_factory=dict, compare=False)
    loader: Callable[..., TaskData] | None = field(default=None, compare=False)
    description: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Task {self.name!r}: kind must be one of {KINDS}, got {self.kind!r}")
        if self.data not in ("real", "simulated"):
            raise ValueError(f"Task {self.name!r}: data must be 'real' or 'simulated', got {self.data!r}")
        if (self.kind == "multioutput") != (isinstance(self.target, tuple) and len(self.target) > 1):
            raise ValueError(f"Task {self.name!r}: a multioutput task needs several target columns, and only it")

    # -- loading ---------------------------------------------------------------------------------------------
    def load_trials(self, data_home: str | os.PathLike | None = None, **options: Any):
        """The TrialSet behind this task (not for tasks with their own ``loader``)."""
        from .._trialset import TrialSet

        opts = {**self.load_options, **options}
        if self.dataset == "demo":
            from ..sim import make_demo_trials

            trials = make_demo_trials(**opts)
        elif self.dataset.startswith("sim:"):
            from ..sim import simulate

            trials = simulate(self.dataset[4:], **opts)
        elif self.dataset.endswith((".h5", ".hdf5")):
            from ..io import read_trialset

            trials = read_trialset(Path(self.dataset), **opts)
        else:
            from ..datasets import load_dataset

            trials = load_dataset(self.dataset, data_home=data_home, **opts)
        if not isinstance(trials, TrialSet):
            raise TypeError(
                f"Task {self.name!r}: dataset {self.dataset!r} loads as a {type(trials).__name__}, not a TrialSet; "
                "give the task a loader that returns TaskData"
            )
        return trials

    def load(self, data_home: str | os.PathLike | None = None, **options: Any) -> TaskData:
        """Inputs, targets and object ids: :class:`TaskData` (``X`` is the TrialSet itself by default)."""
        if self.loader is not None:
            data = self.loader(data_home=data_home, **{**self.load_options, **options})
            if not isinstance(data, TaskData):
                raise TypeError(f"Task {self.name!r}: its loader returned {type(data).__name__}, not TaskData")
            return data
        return self.from_trials(self.load_trials(data_home, **options))

    def from_trials(self, trials) -> TaskData:
        """:class:`TaskData` of this task's target on ``trials`` (a TrialSet)."""
        if self.kind == "multioutput":
            columns = [trials.labels(t)[0] for t in self.target]
            y = np.stack([np.asarray(c).astype(str) for c in columns], axis=1)
            classes = np.asarray(self.target, dtype=object)
        elif self.target == "object_id":
            y = trials.groups
            classes = np.unique(y)
        else:
            y, classes = trials.labels(self.target)
            if (y.ndim == 2) != (self.kind == "multilabel"):
                raise ValueError(f"Task {self.name!r}: target {self.target!r} is not a {self.kind} target")
        return TaskData(trials, y, classes, trials.groups, trials.trial_ids, source=trials)

    def default_protocol(self, data: TaskData, random_state=0):
        """The protocol used when an :class:`Evaluation` names none."""
        from ..model_selection import ObjectGroupKFold, WithinObjectTrialSplit

        if self.protocol is not None:
            return self.protocol(data, random_state)
        if not self.objects_held_out:
            return WithinObjectTrialSplit((1, 4), n_repeats=3, random_state=random_state)
        return ObjectGroupKFold(5, random_state=random_state)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (recorded in every result)."""
        return {
            "name": self.name,
            "dataset": self.dataset,
            "target": list(self.target) if isinstance(self.target, tuple) else self.target,
            "kind": self.kind,
            "data": self.data,
            "objects_held_out": self.objects_held_out,
            "load_options": dict(self.load_options),
            "description": self.description,
        }


TASKS: dict[str, Task] = {}


def register_task(task: Task, *, overwrite: bool = False) -> Task:
    """Add ``task`` to the registry; refuses to replace a name unless ``overwrite=True``."""
    if task.name in TASKS and not overwrite:
        raise ValueError(f"task {task.name!r} is already registered; pass overwrite=True to replace it")
    TASKS[task.name] = task
    return task


def _load_builtin() -> None:
    from . import _tasks  # noqa: F401  (registers the built-in tasks)


def list_tasks(data: str | None = None) -> list[str]:
    """Registered task names, sorted; ``data="real"`` or ``"simulated"`` filters."""
    _load_builtin()
    return sorted(n for n, t in TASKS.items() if data is None or t.data == data)


def get_task(task: str | Task) -> Task:
    """A registered task by name (a :class:`Task` is returned as it is)."""
    if isinstance(task, Task):
        return task
    _load_builtin()
    try:
        return TASKS[task]
    except KeyError:
        raise KeyError(f"unknown task {task!r}; registered tasks: {sorted(TASKS)}") from None
