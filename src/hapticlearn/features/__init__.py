"""Feature extractors: scikit-learn transformers from TrialSets (or 3-D arrays) to feature tables."""

from ._statistics import ChannelStatistics

__all__ = ["ChannelStatistics"]

# -- tactile features (issue 5) --

# -- vision and optical-tactile features (issue 5) --
