"""Honest evaluation: tasks, the evaluation of pipelines on them, tidy results, the config runner.

The splitters, metrics and CIs live in :mod:`hapticlearn.model_selection` and are re-exported here.
"""

from ..model_selection import (
    AdjectiveStratifiedObjectSplit,
    CategoryCoveringObjectSplit,
    LeaveOneObjectOut,
    ObjectGroupKFold,
    ObjectOverlapError,
    ObjectStratifiedGroupKFold,
    PredefinedObjectSplit,
    RepeatedObjectShuffleSplit,
    TrainValTestObjectSplit,
    WithinObjectKFold,
    WithinObjectTrialSplit,
    accuracy,
    bootstrap_ci,
    check_object_disjoint,
    check_split,
    confusion,
    exact_match_accuracy,
    f1_summary,
    hamming_loss,
    object_train_test_split,
    per_label_auc,
    per_label_scores,
    score_multilabel,
    score_single,
    split_manifest,
)
from ._calibration import CalibrationReport, calibrate_simulator, sim_to_real
from ._canary import permutation_interval, permute_labels_across_objects
from ._evaluation import BASELINES, Evaluation, take
from ._report import results_figures, write_results_report
from ._results import Results
from ._runner import PROTOCOLS, load_config, run_evaluation, validate_config
from ._scoring import DEFAULT_SCORING, SCORERS
from ._task import KINDS, Task, TaskData, get_task, list_tasks, register_task

__all__ = [
    "BASELINES",
    "CalibrationReport",
    "calibrate_simulator",
    "sim_to_real",
    "DEFAULT_SCORING",
    "Evaluation",
    "KINDS",
    "Results",
    "SCORERS",
    "Task",
    "TaskData",
    "get_task",
    "permutation_interval",
    "permute_labels_across_objects",
    "list_tasks",
    "register_task",
    "take",
    "PROTOCOLS",
    "load_config",
    "run_evaluation",
    "validate_config",
    "results_figures",
    "write_results_report",
    "AdjectiveStratifiedObjectSplit",
    "CategoryCoveringObjectSplit",
    "LeaveOneObjectOut",
    "ObjectGroupKFold",
    "ObjectOverlapError",
    "ObjectStratifiedGroupKFold",
    "PredefinedObjectSplit",
    "RepeatedObjectShuffleSplit",
    "TrainValTestObjectSplit",
    "WithinObjectKFold",
    "WithinObjectTrialSplit",
    "accuracy",
    "bootstrap_ci",
    "check_object_disjoint",
    "check_split",
    "confusion",
    "exact_match_accuracy",
    "f1_summary",
    "hamming_loss",
    "object_train_test_split",
    "per_label_auc",
    "per_label_scores",
    "score_multilabel",
    "score_single",
    "split_manifest",
]
