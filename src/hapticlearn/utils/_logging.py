"""One package logger and progress bars that obey it (MNE's habit).

Messages: the ``hapticlearn`` logger says WARNING and above by default (``set_log_level("INFO")`` or
``hapticlearn -v`` for more). It *propagates* to the root logger, so Hydra, Lightning or an application's own
``logging.basicConfig`` capture its records. So that nothing is printed twice, the package's own stderr handler
stands down while the root logger has handlers of its own: whoever configured logging then prints our records.

Progress bars (rich, on stderr) show by default whenever stderr is a terminal, also at the default WARNING level;
never when stderr is piped or redirected; not at ERROR level or above (``hapticlearn -q``); not with
``HAPTICLEARN_PROGRESS=off`` or ``verbose=False``. Bars nest: an inner loop (a simulation inside a fold) adds a line
to the bar already on screen instead of fighting it for the terminal.
"""

from __future__ import annotations

import atexit
import logging
import os
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from rich.console import Console
    from rich.progress import Progress

__all__ = ["logger", "progress", "progress_bar", "set_log_level", "status", "stop_bars"]

T = TypeVar("T")


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is at emit time (rich's live display swaps it to print above its bars)."""

    def __init__(self) -> None:
        super().__init__()
        self.addFilter(lambda record: not logging.getLogger().handlers)  # the root prints it: stand down

    @property  # type: ignore[override]
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:  # logging.StreamHandler.__init__ assigns it
        pass


logger = logging.getLogger("hapticlearn")
# by name, not by class: a second copy of this module (pytest's importlib mode) must not add a second handler
if not any(h.get_name() == "hapticlearn-stderr" for h in logger.handlers):
    _handler = _StderrHandler()
    _handler.set_name("hapticlearn-stderr")
    _handler.setFormatter(logging.Formatter("%(message)s"))
    logger.addHandler(_handler)
    logger.setLevel(logging.WARNING)
logger.propagate = True

_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL")


def set_log_level(level: str | int) -> None:
    """Set the hapticlearn log level (``"DEBUG"``, ``"INFO"``, ``"WARNING"``, ``"ERROR"``, ``"CRITICAL"``).

    ``"ERROR"`` and above also hide the progress bars.
    """
    if isinstance(level, str):
        if level.upper() not in _LEVELS:
            raise ValueError(f"log level must be one of {', '.join(_LEVELS)}, got {level!r}")
        level = level.upper()
    logger.setLevel(level)


_console: Console | None = None
_live: Progress | None = None


def stderr_console() -> Console:
    """The one rich console on stderr that bars, spinners and the CLI's errors share."""
    global _console
    if _console is None:
        from rich.console import Console

        _console = Console(stderr=True)
    return _console


def _show(verbose: bool | None) -> bool:
    if verbose is False or os.environ.get("HAPTICLEARN_PROGRESS", "").lower() in ("off", "0", "false", "no"):
        return False
    if not sys.stderr.isatty():
        return False
    return verbose is True or logger.getEffectiveLevel() < logging.ERROR


def _counts():
    """A rich column: ``12/20  60% eta 0:00:07`` for a counted loop, nothing for a spinner."""
    from datetime import timedelta

    from rich.progress import ProgressColumn
    from rich.text import Text

    class Counts(ProgressColumn):
        def render(self, task) -> Text:
            if task.total is None:
                return Text("")
            left = task.time_remaining
            eta = "-:--:--" if left is None else str(timedelta(seconds=int(left)))
            return Text(f"{task.completed:.0f}/{task.total:.0f} {task.percentage:>3.0f}% eta {eta}", style="cyan")

    return Counts()


@contextmanager
def _task(desc: str, total: float | None) -> Iterator[Any]:
    """A line on the shared live display (started here if none is on screen); yields ``advance()``."""
    global _live
    from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    own = _live is None
    if own:
        columns = (SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), _counts(), TimeElapsedColumn())
        _live = Progress(*columns, console=stderr_console(), transient=True)
        _live.start()
        atexit.register(stop_bars)  # never leave a hidden cursor behind, whatever happens (once per bar)
    bar = _live
    task = bar.add_task(desc, total=total)
    try:
        yield lambda: bar.advance(task)
    finally:
        if own:
            bar.stop()
            atexit.unregister(stop_bars)
            if _live is bar:  # an error may have cleared it already (stop_bars) and a new bar begun
                _live = None
        elif task in bar.task_ids:
            bar.remove_task(task)


def stop_bars() -> None:
    """Take any progress display off the screen now (before an error message: a loop that raised may not have
    closed its bar yet, its generator being kept alive by the traceback)."""
    global _live
    if _live is not None:
        _live.stop()
        _live = None


def progress(iterable: Iterable[T], *, desc: str, total: int | None = None, verbose: bool | None = None) -> Iterator[T]:
    """Iterate over ``iterable`` with a rich progress bar on stderr.

    ``verbose=None`` (default) shows it on a terminal unless the level is ERROR or above or
    ``HAPTICLEARN_PROGRESS=off``; ``True`` shows it on a terminal whatever the level; ``False`` never.
    """
    if not _show(verbose):
        yield from iterable
        return
    if total is None and hasattr(iterable, "__len__"):
        total = len(iterable)  # type: ignore[arg-type]
    with _task(desc, total) as advance:
        for item in iterable:
            yield item
            advance()


@contextmanager
def progress_bar(desc: str, *, total: int | None, verbose: bool | None = None) -> Iterator[Any]:
    """A bar advanced by hand: ``with progress_bar("training", total=50) as advance: ... advance()``.

    For loops that are not a Python ``for`` (a library's epoch callback); same rules as :func:`progress`.
    """
    if not _show(verbose):
        yield lambda: None
        return
    with _task(desc, total) as advance:
        yield advance


@contextmanager
def status(desc: str, *, verbose: bool | None = None) -> Iterator[None]:
    """A spinner saying ``desc`` while a step of unknown length runs (same rules as :func:`progress`)."""
    if not _show(verbose):
        yield
        return
    with _task(desc, None):
        yield
