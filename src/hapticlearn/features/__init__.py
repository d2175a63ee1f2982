"""Feature extractors: scikit-learn transformers from TrialSets (or 3-D arrays) to feature tables."""

from ._statistics import ChannelStatistics

__all__ = ["ChannelStatistics"]

# -- tactile features (issue 5) --
from ._phac_static import PENN_STATIC_NAMES, PHACStaticFeatures, penn_static_features
from ._rocket import RocketFeatures

__all__ += ["PENN_STATIC_NAMES", "PHACStaticFeatures", "RocketFeatures", "penn_static_features"]

# -- vision and optical-tactile features (issue 5) --
from ._bovw import BagOfVisualWords  # noqa: E402
from ._color import ColourHistogram  # noqa: E402
from ._pretrained import EfficientNetEmbedding  # noqa: E402
from ._zernike import ZernikeMoments, zernike_pca  # noqa: E402

__all__ += ["BagOfVisualWords", "ColourHistogram", "EfficientNetEmbedding", "ZernikeMoments", "zernike_pca"]
