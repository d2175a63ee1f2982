"""The base layer of honest evaluation: object-aware splitters, inner CV, metrics and confidence intervals.

Nothing here imports a model, a dataset or the evaluation runner: models import this layer (for object-aware
tuning and early-stopping splits), and :mod:`hapticlearn.evaluation` builds ``Task``/``Evaluation`` on top.
"""

from ._draws import LeaveOneSetOutCases, WithinSetCases, balanced_counts
from ._inner_cv import fit_search, object_inner_cv
from ._metrics import (
    accuracy,
    bootstrap_ci,
    confusion,
    exact_match_accuracy,
    f1_summary,
    hamming_loss,
    per_label_auc,
    per_label_scores,
    score_multilabel,
    score_single,
)
from ._splits import (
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
    check_object_disjoint,
    check_split,
    object_train_test_split,
    split_manifest,
)

__all__ = [
    "AdjectiveStratifiedObjectSplit",
    "CategoryCoveringObjectSplit",
    "LeaveOneObjectOut",
    "LeaveOneSetOutCases",
    "ObjectGroupKFold",
    "ObjectOverlapError",
    "ObjectStratifiedGroupKFold",
    "PredefinedObjectSplit",
    "RepeatedObjectShuffleSplit",
    "TrainValTestObjectSplit",
    "WithinObjectKFold",
    "WithinObjectTrialSplit",
    "WithinSetCases",
    "accuracy",
    "balanced_counts",
    "bootstrap_ci",
    "check_object_disjoint",
    "check_split",
    "confusion",
    "exact_match_accuracy",
    "f1_summary",
    "fit_search",
    "hamming_loss",
    "object_inner_cv",
    "object_train_test_split",
    "per_label_auc",
    "per_label_scores",
    "score_multilabel",
    "score_single",
    "split_manifest",
]
