"""Classical learners of the papers as scikit-learn estimators; neural models live in ``models.torch``."""

from ._baselines import CLASSIFIERS, LinearSVMCV, make_classifier, make_rocket
from ._dynamic import DynamicHMMClassifier, HMMLikelihoods, channel_groups_from_names
from ._multilabel import AdjectiveChainClassifier, PerLabelClassifier, SafeBinaryClassifier, positive_scores
from ._static import DEFAULT_BOOSTING_GRID, StaticAllEPsClassifier, StaticBestEPClassifier, ep_columns_from_names

__all__ = [
    "CLASSIFIERS",
    "DEFAULT_BOOSTING_GRID",
    "AdjectiveChainClassifier",
    "DynamicHMMClassifier",
    "HMMLikelihoods",
    "LinearSVMCV",
    "PerLabelClassifier",
    "SafeBinaryClassifier",
    "StaticAllEPsClassifier",
    "StaticBestEPClassifier",
    "channel_groups_from_names",
    "ep_columns_from_names",
    "make_classifier",
    "make_rocket",
    "positive_scores",
]

# Corradi et al. 2017: touch and vision models (issue 9).
from ._corradi import CorradiTouchClassifier, CorradiVisionClassifier, platt_scaling

__all__ += ["CorradiTouchClassifier", "CorradiVisionClassifier", "platt_scaling"]
