"""One package logger and progress bars that obey it (MNE's habit).

Progress bars show on a terminal at INFO level or below; ``HAPTICLEARN_PROGRESS=off`` or
``verbose=False`` silences them.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

__all__ = ["logger", "progress", "set_log_level"]

logger = logging.getLogger("hapticlearn")
if not logger.handlers:
    _handler = logging.StreamHandler(sys.stderr)
    _handler.setFormatter(logging.Formatter("%(message)s"))
    logger.addHandler(_handler)
    logger.setLevel(logging.WARNING)
    logger.propagate = False

T = TypeVar("T")


def set_log_level(level: str | int) -> None:
    """Set the hapticlearn log level (``"DEBUG"``, ``"INFO"``, ``"WARNING"``…)."""
    logger.setLevel(level.upper() if isinstance(level, str) else level)


def _show(verbose: bool | None) -> bool:
    if verbose is False or os.environ.get("HAPTICLEARN_PROGRESS", "").lower() == "off":
        return False
    if verbose is True:
        return True
    return logger.isEnabledFor(logging.INFO) and sys.stderr.isatty()


def progress(iterable: Iterable[T], *, desc: str, total: int | None = None, verbose: bool | None = None) -> Iterator[T]:
    """Iterate over ``iterable`` with a rich progress bar (shown only when ``verbose`` allows)."""
    if not _show(verbose):
        yield from iterable
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    if total is None and hasattr(iterable, "__len__"):
        total = len(iterable)  # type: ignore[arg-type]
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, transient=True) as bar:
        task = bar.add_task(desc, total=total)
        for item in iterable:
            yield item
            bar.advance(task)
