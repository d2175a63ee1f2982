"""Synthetic haptic corpora: seeded generators that return the real container."""

from ._demo import make_demo_trials

__all__ = ["make_demo_trials"]
