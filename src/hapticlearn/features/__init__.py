"""Feature extractors: scikit-learn transformers from TrialSets (or 3-D arrays) to feature tables.

Tactile: :class:`ChannelStatistics`, the PHAC-1 static features (:class:`PHACStaticFeatures`, paper 004),
MiniRocket/MultiRocket (:class:`RocketFeatures`). Optical-tactile and visual: Zernike moments (paper
002), bag of visual words (and :func:`keypoint_descriptors`, to compute an image's descriptors once), colour
histograms. EfficientNet-Lite0 embeddings need torch and live in :mod:`hapticlearn.models.torch`.
"""

from ._bovw import BagOfVisualWords, keypoint_descriptors
from ._color import ColourHistogram
from ._phac_static import PENN_STATIC_NAMES, PHACStaticFeatures, penn_static_features
from ._rocket import RocketFeatures
from ._statistics import ChannelStatistics
from ._zernike import ZernikeMoments, zernike_pca

__all__ = [
    "BagOfVisualWords",
    "ChannelStatistics",
    "ColourHistogram",
    "PENN_STATIC_NAMES",
    "PHACStaticFeatures",
    "RocketFeatures",
    "ZernikeMoments",
    "keypoint_descriptors",
    "penn_static_features",
    "zernike_pca",
]
