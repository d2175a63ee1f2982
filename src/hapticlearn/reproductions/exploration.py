"""Active exploration (issue 19) on the real corpora: which EP next, and when to stop.

``hapticlearn reproduce exploration [--data-home DIR] [--fast] --out DIR``: paper 004 runs all EPs on every trial
and names adaptive choice as future work; paper 002 shows accuracy rising touch by touch. This run replays, on
held-out objects, the papers' fixed order, a random order and greedy expected information gain over a Bayesian
posterior (calibrated per-EP classifiers fitted on training objects), each also with a stopping rule, on

* ``phac2/adjectives`` (real, Penn features: squeeze, hold, slow and fast slide; 5-fold object-grouped CV),
* ``vt60/category`` (real: 11 touches and 10 photos per object; one instance per class held out per fold), and
* ``pr2-hold/adjectives`` (real: 10 Static Holds per object, hold again or stop; leave-one-object-out),

into ``out/<task>/`` (results.json, episodes.csv, curve.png, report.html) and ``out/results.json`` with the goal
checks. See :mod:`hapticlearn.exploration._run` for the protocols and ``docs/exploration.md`` for the method.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ._registry import check_out_dir, register

__all__ = ["TASKS", "run"]

TASKS = ("phac2/adjectives", "vt60/category", "pr2-hold/adjectives")


@register(
    "exploration",
    paper="004 (future work: adaptive EPs), 002 (accuracy touch by touch); issue 19",
    description="Fixed-order, random and greedy information-gain exploration with stopping rules, on held-out "
    "objects of PHAC-2 (Penn features, 4 EPs), VT60 (touch again or look) and the PR2 HOLD trials (hold again).",
    default_data="phac2-penn-bolt-features, vt60-visuotactile, pr2-biotac-hold-6obj",
)
def run(out_dir, *, data=None, fast: bool = False, seed: int = 0, overwrite: bool = False,
        tasks: list[str] | None = None, min_gain: float = 0.01, max_entropy: float = 0.2) -> dict[str, Any]:
    """Run every task of ``tasks`` (default all three) into ``out_dir/<task>``; ``data`` is the data home.

    ``fast``: PHAC-2 on 20 of its 60 objects only (VT60 is always whole: its features are the slow part).
    """
    from ..exploration._run import run_exploration
    from ..utils import run_record, write_json

    out_dir = check_out_dir(out_dir, overwrite=overwrite)
    chosen = list(TASKS if tasks is None else ([tasks] if isinstance(tasks, str) else tasks))
    record: dict[str, Any] = {"reproduction": "exploration", "tasks": {}}
    for task in chosen:
        folder = Path(out_dir) / task.replace("/", "_")
        res = run_exploration(task, folder, data_home=data, fast=fast, seed=seed, min_gain=min_gain,
                              max_entropy=max_entropy, overwrite=overwrite)
        record["tasks"][task] = {"folder": folder.name, "data": res["data"], "protocol": res["protocol_description"],
                                 "goal": res["goal"], "final": res["final"], "baselines": res["baselines"]}
    record |= run_record({"fast": fast, "tasks": chosen, "min_gain": min_gain, "max_entropy": max_entropy,
                          "data": None if data is None else str(data)}, seed)
    write_json(Path(out_dir) / "results.json", record, overwrite=overwrite)
    return record
