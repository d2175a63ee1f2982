"""hapticlearn: learn what objects are like from what a robot feels when it touches them.

The data container is :class:`TrialSet` (a collection of :class:`Trial`, one exploration of one
object each); files are read with :func:`read_trialset` and written with :meth:`TrialSet.save`.
"""

from ._multimodal import MultimodalArrays
from ._trial import Signal, Trial
from ._trialset import TrialSet
from ._version import __version__
from .io import read_trialset

__all__ = ["MultimodalArrays", "Signal", "Trial", "TrialSet", "read_trialset", "__version__"]
