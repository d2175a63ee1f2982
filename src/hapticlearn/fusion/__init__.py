"""Fusion of modalities: meta-estimators that combine probabilistic classifiers or feature sets."""

__all__: list[str] = []
