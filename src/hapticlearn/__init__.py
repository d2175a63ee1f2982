"""hapticlearn: learn what objects are like from what a robot feels when it touches them.

The data container is :class:`TrialSet` (a collection of :class:`Trial`, one exploration of one
object each); files are read with :func:`read_trialset` and written with :meth:`TrialSet.save`.

The public names load on first use (a module-level ``__getattr__``, as SciPy and MNE do), so that
``import hapticlearn`` and ``hapticlearn --help`` do not pay for pandas, h5py and scikit-learn.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__

if TYPE_CHECKING:  # the eager imports, for type checkers and IDEs
    from ._multimodal import MultimodalArrays
    from ._trial import Signal, Trial
    from ._trialset import TrialSet
    from .io import read_trialset

__all__ = ["MultimodalArrays", "Signal", "Trial", "TrialSet", "read_trialset", "__version__"]

#: public name -> the module that defines it
_LAZY = {
    "MultimodalArrays": "._multimodal",
    "Signal": "._trial",
    "Trial": "._trial",
    "TrialSet": "._trialset",
    "read_trialset": ".io",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value  # cached: __getattr__ runs once per name
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
