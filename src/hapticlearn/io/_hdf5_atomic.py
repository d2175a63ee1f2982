"""Atomic, durable publication of a written file: temp file beside the target, ``fsync``, exclusive link or rename.

Temporary files are named ``.<target name>.<pid>.<random>.tmp``; a save removes the ones of earlier saves
whose process is gone (killed mid-write) or that are older than :data:`STALE_AFTER_S`.
"""

from __future__ import annotations

import errno
import os
import tempfile
import time
from pathlib import Path

from ..utils._logging import logger

__all__ = ["new_temp", "publish", "clean_stale_temps", "STALE_AFTER_S"]

STALE_AFTER_S = 7 * 24 * 3600.0


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def clean_stale_temps(path: Path) -> list[Path]:
    """Remove temp files of earlier saves to ``path`` whose writer died or that are older than a week."""
    removed = []
    now = time.time()
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        parts = tmp.name[len(path.name) + 2 :].split(".")
        try:
            pid = int(parts[0])
        except (ValueError, IndexError):
            continue  # not one of ours
        try:
            age = now - tmp.stat().st_mtime
        except FileNotFoundError:
            continue
        if pid == os.getpid() or (_pid_alive(pid) and age < STALE_AFTER_S):
            continue
        try:
            tmp.unlink()
            removed.append(tmp)
            logger.info("removed %s, left by an interrupted save", tmp)
        except OSError:
            pass
    return removed


def new_temp(path: Path) -> Path:
    """Create an empty temp file beside ``path`` (same file system, so the final rename is atomic)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def _fsync(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on directories
        if not directory:
            raise
    finally:
        os.close(fd)


def publish(tmp: Path, path: Path, *, overwrite: bool) -> None:
    """Move the finished ``tmp`` onto ``path``: fsync, then an exclusive hard link (or a rename if ``overwrite``).

    Without ``overwrite`` the link fails if ``path`` appeared meanwhile (another save won the race):
    ``FileExistsError``, and ``path`` is left as the other writer made it.
    """
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    _fsync(tmp)
    if overwrite:
        os.replace(tmp, path)
    else:
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise FileExistsError(f"{path} exists (written meanwhile by another save); pass overwrite=True") from None
        except OSError as err:  # no hard links here (some network/FAT file systems): exclusive create + rename
            if err.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV):
                raise
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666 & ~umask)
            os.close(fd)
            os.replace(tmp, path)
        else:
            tmp.unlink()
    _fsync(path.parent, directory=True)
