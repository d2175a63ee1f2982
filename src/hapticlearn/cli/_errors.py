"""Every error a command meets becomes one line on stderr and an exit code, never a traceback (unless ``--debug``).

Exit codes: 0 success; 1 a user error (bad input, a file that cannot be read or written, a refused config or
model: our error types, ``ValueError``, ``OSError``, YAML and text-decoding errors); 2 a usage error (typer's own);
3 an internal error (anything else: a bug, reported with "run with --debug for the traceback"). ``--debug`` or
``HAPTICLEARN_DEBUG=1`` lets the exception through with its traceback.
"""

from __future__ import annotations

import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

from typer.core import TyperGroup
from typer.exceptions import Abort, Exit, TyperException

__all__ = ["EXIT_INTERNAL", "EXIT_USER", "GuardedGroup", "check_output_path", "describe", "report"]

EXIT_USER = 1
EXIT_INTERNAL = 3


def _one_line(text: str) -> str:
    return " ".join(text.split())


def describe(err: BaseException) -> tuple[str, int]:
    """The one-line message and exit code for ``err``."""
    import yaml

    if isinstance(err, UnicodeDecodeError):
        where = f"byte {err.start}" + (f" (0x{err.object[err.start]:02x})" if err.start < len(err.object) else "")
        return _one_line(f"cannot decode {err.encoding} text at {where}: {err.reason}"), EXIT_USER
    if isinstance(err, OSError):
        if err.filename is not None and err.strerror:
            target = f"{err.filename} -> {err.filename2}" if err.filename2 is not None else f"{err.filename}"
            return _one_line(f"{target}: {err.strerror}"), EXIT_USER
        number = err.args[0] if len(err.args) == 1 and isinstance(err.args[0], int) else err.errno
        if number is not None and not err.strerror:  # a bare OSError(2) would print as "2"
            return f"{os.strerror(number)} (errno {number})", EXIT_USER
        return _one_line(str(err) or type(err).__name__), EXIT_USER
    if isinstance(err, yaml.MarkedYAMLError):
        mark = err.problem_mark or err.context_mark
        where = f"{mark.name}:{mark.line + 1}:{mark.column + 1}: " if mark is not None else ""
        return _one_line(f"{where}not valid YAML: {err.context or ''} {err.problem or ''}"), EXIT_USER
    if isinstance(err, yaml.YAMLError):
        return _one_line(f"not valid YAML: {err}"), EXIT_USER
    if isinstance(err, ImportError):
        return _one_line(f"{err} (an optional extra is not installed?)"), EXIT_USER
    if isinstance(err, MemoryError):
        return "out of memory: the input asks for more than this machine has", EXIT_USER
    if isinstance(err, (ValueError, pickle.UnpicklingError)):  # our error types (FormatError, ConfigError,
        # ModelFileError, ImportValidationError...) derive from ValueError; UnsafePickleError from UnpicklingError
        return _one_line(str(err) or type(err).__name__), EXIT_USER
    message = _one_line(f"{type(err).__name__}: {err}") if str(err) else type(err).__name__
    return f"internal error: {message} (run with --debug for the traceback)", EXIT_INTERNAL


def report(err: BaseException) -> int:
    """Print ``err`` as one line on stderr; returns its exit code."""
    from ..utils._logging import stop_bars
    from ._util import err_console

    stop_bars()  # the error on a clean line, not under a bar whose loop raised
    message, code = describe(err)
    err_console.print(f"[bold red]error:[/] {message}", highlight=False, soft_wrap=True, markup=True)
    return code


class GuardedGroup(TyperGroup):
    """The app's root group: runs the command and turns any exception it raises into :func:`report`."""

    def invoke(self, ctx: Any) -> Any:
        from ._util import debug_enabled

        try:
            return super().invoke(ctx)
        except (Exit, Abort, TyperException):
            raise
        except Exception as err:
            if debug_enabled():
                raise
            raise Exit(report(err)) from None


def check_output_path(path: Path, *, overwrite: bool, suffixes: tuple[str, ...] = ()) -> None:
    """Refuse, before any work, an output file that exists (unless ``overwrite``), is a folder, has the wrong
    suffix, or lies in a folder that does not exist or cannot be written."""
    from ._util import fail

    if suffixes and path.suffix.lower() not in suffixes:
        fail(f"{path}: the output file must end in {' or '.join(suffixes)}")
    if path.is_dir():
        fail(f"{path} is a folder; give a file name")
    if path.exists() and not overwrite:
        fail(f"{path} exists; pass --overwrite to replace it")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        fail(f"cannot write {path}: {parent} is not a folder" if parent.exists() else
             f"cannot write {path}: folder {parent} does not exist")
    try:  # a real probe: permissions alone do not tell (root, /proc, read-only mounts)
        with tempfile.NamedTemporaryFile(dir=parent, prefix=f".{path.name}.", suffix=".probe"):
            pass
    except OSError as err:
        fail(f"cannot write {path}: {err.strerror or err}")
