"""Fusion of modalities: meta-estimators that combine probabilistic classifiers or feature sets."""

__all__: list[str] = []

# Posterior fusion of Corradi et al. 2017 and deep fusion modules (issue 9).
from ._posterior import (
    ConcatenationNNFusion,
    PosteriorProductFusion,
    SequencePrefix,
    WeightedAverageFusion,
    fractional_distance,
    posterior_product,
    weighted_average,
)

__all__ += [
    "ConcatenationNNFusion",
    "DeepFusionClassifier",
    "PosteriorProductFusion",
    "SequencePrefix",
    "WeightedAverageFusion",
    "fractional_distance",
    "make_fusion_module",
    "posterior_product",
    "weighted_average",
]


def __getattr__(name: str):
    """The deep fusion names need torch: imported on first use, so that ``import hapticlearn.fusion`` does not."""
    if name in ("DeepFusionClassifier", "make_fusion_module"):
        from . import _deep

        return getattr(_deep, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
