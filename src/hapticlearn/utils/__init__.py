"""Shared helpers: logging and progress bars, run records and atomic JSON writes, system information.

The logging helpers load at once (they are light); the rest on first use, so that the command line's ``--help``
does not import numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._logging import logger, progress, set_log_level, status

if TYPE_CHECKING:
    from ._records import run_record, to_jsonable, write_json
    from ._sysinfo import sys_info

__all__ = ["logger", "progress", "set_log_level", "status", "run_record", "sys_info", "to_jsonable", "write_json"]

_LAZY = {"run_record": "._records", "to_jsonable": "._records", "write_json": "._records", "sys_info": "._sysinfo"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
