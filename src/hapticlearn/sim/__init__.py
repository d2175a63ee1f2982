"""Synthetic haptic corpora: seeded generators that return the real container.

:func:`simulate` builds whole corpora shaped like the papers' datasets (``"phac"``, ``"vhac"``,
``"nico"``, ``"vt"``) from a catalogue of objects with physical parameters (:func:`make_objects`)
and models of the sensors and the controllers that explored them; ``docs/simulation.md`` describes
each model and its limits. :func:`hapticlearn.evaluation.calibrate_simulator` measures the simulator
against the real corpora (the
``calibrated`` difficulty, the default, is set from it). :func:`make_demo_trials` is the
minimal generator kept for doctests.
"""

from ._demo import make_demo_trials
from ._labels import PHAC2_ADJECTIVES, VHAC_MATERIALS, rate_adjectives
from ._objects import COLOURS, DEFAULT_DIFFICULTY, DIFFICULTIES, FAMILIES, SHAPES, grade_properties, make_objects
from ._shards import iter_simulated_shards, simulate_corpus
from ._simulate import MAX_OBJECTS, MAX_TRIALS, MAX_TRIALS_PER_OBJECT, PRESETS, SIZES, check_corpus_size, simulate

__all__ = [
    "simulate",
    "simulate_corpus",
    "iter_simulated_shards",
    "check_corpus_size",
    "MAX_OBJECTS",
    "MAX_TRIALS_PER_OBJECT",
    "MAX_TRIALS",
    "make_objects",
    "rate_adjectives",
    "grade_properties",
    "make_demo_trials",
    "PRESETS",
    "SIZES",
    "FAMILIES",
    "SHAPES",
    "COLOURS",
    "DIFFICULTIES",
    "DEFAULT_DIFFICULTY",
    "PHAC2_ADJECTIVES",
    "VHAC_MATERIALS",
]
