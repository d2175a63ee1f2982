"""Preprocessing transformers: tactile signals (baseline, normalisation, PCA, PAC, resampling,
haptic images) and images (resizing, augmentation, blotting)."""

__all__: list[str] = []

# -- tactile (issue 5) --

# -- images (issue 5) --
