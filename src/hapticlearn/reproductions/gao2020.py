"""Material and roughness on ``biotac-slide-20mat`` (Gao et al. 2020): static features and MiniRocket from raw slides.

One BioTac slid over 20 flat materials, 50 trials each. **There is one physical sample per material**, so an
object-disjoint split is impossible for the material task: every material has trials in training and test, and a
classifier may recognise that very sample (its wear, its position on the rig) rather than the material. Task
``slide20/material`` therefore uses a within-object trial split (1 test : 4 train per material, repeated); its rows
say ``object_overlap=True`` and answer "new touches of known samples". What *can* be held out is the material itself
for a coarser property: task ``slide20/roughness`` (smooth / middle rough / rough) is leave-one-material-out, which
asks whether the roughness of an unseen material is recognised; its majority baseline is scored beside it.

Pipelines: ``static`` = the PHAC-1 static features of paper 004 (:class:`~hapticlearn.features.PHACStaticFeatures`,
modern mode, one BioTac, no gripper) → random forest; ``minirocket`` = MiniRocket on the 22 DC channels resampled to
200 points (4000 kernels; 1000 in fast mode) → ridge. Both inputs are computed once, trial by trial and label-free,
and passed to :class:`~hapticlearn.evaluation.Evaluation`. Fast mode: 8 trials per material, one repeat.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..evaluation import Evaluation, Results, get_task
from ..features import PHACStaticFeatures
from ..model_selection import WithinObjectTrialSplit
from ..models import make_classifier
from ..utils import logger, run_record, write_json
from ._registry import check_out_dir, register

__all__ = ["PUBLISHED", "TASKS", "run"]

DATASET = "biotac-slide-20mat"
N_TIMEPOINTS = 200
#: The two tasks, by the sub-folder of ``out_dir`` that holds each one's :class:`Results`.
TASKS = {"material": "slide20/material", "roughness": "slide20/roughness"}
#: Accuracy only: a leave-one-material-out fold holds one class, so per-fold F1 says nothing, and the mean over folds
#: of a per-class F1 is not what its CI over pooled test objects measures; fold-mean and pooled accuracy agree.
SCORING = ("accuracy",)

#: Published figures set beside ours. None: the paper's text is not in this project's sources (the dataset's
#: PROVENANCE.md names the paper, "Supervised Autoencoder Joint Learning on Heterogeneous Tactile Sensory Data",
#: but quotes no result), so no number of ours is compared with one of theirs.
PUBLISHED: dict[str, dict[str, Any]] = {}

NOTE = (
    "One physical sample per material: an object-disjoint split is impossible for the material task. Material "
    "accuracy comes from a within-object trial split (1:4, objects straddle train and test: object_overlap=True) and "
    "describes new touches of known samples, not unseen materials. Roughness is leave-one-material-out "
    "(object-disjoint); compare it with its majority baseline."
)


def _load(data: str | Path | None, fast: bool):
    """The slides of every material (trials 1-8 in fast mode) from the data home ``data`` (default: the env's)."""
    return get_task(TASKS["material"]).load_trials(data, trials=range(1, 9) if fast else None)


def headline(results: Results) -> dict[str, dict[str, Any]]:
    """``{pipeline: {metric: mean, metric_ci95: [low, high], leaky, object_overlap}}`` over all labels (summary)."""
    out: dict[str, dict[str, Any]] = {}
    for row in results.summary().query("label == ''").itertuples():
        entry = out.setdefault(row.pipeline, {"leaky": bool(row.leaky), "object_overlap": bool(row.object_overlap)})
        entry[row.metric] = round(row.mean, 4)
        entry[f"{row.metric}_ci95"] = [round(row.ci_low, 4), round(row.ci_high, 4)]
    return out


@register(
    "gao2020",
    paper="Gao et al. 2020, BioTac sliding on 20 materials",
    description="material (within sample, flagged) and roughness (leave-one-material-out) from raw BioTac slides",
    default_data=DATASET,
)
def run(out_dir: str | Path, *, data: str | Path | None = None, fast: bool = False, seed: int = 0) -> dict[str, Any]:
    """Both tasks through :class:`Evaluation`, each one's :class:`Results` in ``out_dir/<task>/``; ``results.json``.

    ``data`` is the data home (default ``$HAPTICLEARN_DATA``).
    """
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    trials = _load(data, fast)
    X = {
        "static": PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit_transform(trials),
        "minirocket": trials.to_array(["slide"], ["biotac0"], n_timepoints=N_TIMEPOINTS, antialias=True),
    }
    pipelines = {
        "static": make_classifier("random_forest", random_state=seed, n_estimators=100 if fast else 300),
        "minirocket": make_classifier("minirocket", random_state=seed, n_kernels=1000 if fast else 4000),
    }
    # fast mode: one repeat of the within-sample split; full mode: the task's own (3 repeats)
    protocols = {"material": WithinObjectTrialSplit((1, 4), n_repeats=1, random_state=seed) if fast else None,
                 "roughness": None}
    config = {"reproduction": "gao2020", "dataset": DATASET, "data": data, "fast": fast, "n_trials": len(trials),
              "n_timepoints": N_TIMEPOINTS, "tasks": TASKS}
    out: dict[str, Any] = {**run_record(config, seed), "published": PUBLISHED, "note": NOTE, "tasks": {}}
    for folder, name in TASKS.items():
        task = get_task(name)
        evaluation = Evaluation(task, protocols[folder], SCORING, out=out_dir / folder, random_state=seed,
                                data=task.from_trials(trials))
        results = evaluation.run(pipelines, X=X)
        out["tasks"][folder] = {"task": name, "folder": folder, "protocol": results.record["protocol"],
                                "pipelines": headline(results)}
        for pipe, entry in out["tasks"][folder]["pipelines"].items():
            logger.info("gao2020 %s/%s: accuracy %.3f %s", folder, pipe, entry["accuracy"], entry["accuracy_ci95"])
    out["summary"] = {f"{folder}/{pipe}": entry["accuracy"]
                      for folder, t in out["tasks"].items() for pipe, entry in t["pipelines"].items()}
    write_json(out_dir / "results.json", out)
    return out
