"""Run records and atomic JSON writes: every result file says which config, versions and seed made it."""

from __future__ import annotations

import datetime as _dt
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ._sysinfo import sys_info

__all__ = ["run_record", "write_json", "to_jsonable", "publish_atomically"]


def publish_atomically(tmp: str | Path, path: str | Path) -> None:
    """Give a temporary file the usual permissions (mkstemp makes it 0600), then rename it onto ``path``."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, paths and sets so ``json.dumps`` accepts them."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())  # np.float64(nan) must become None too
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def run_record(config: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """The header every results file carries: config, seed, versions, time."""
    return {
        "config": to_jsonable(config),
        "seed": seed,
        "versions": sys_info(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


def write_json(path: str | Path, data: Any, *, overwrite: bool = False) -> Path:
    """Write ``data`` as JSON atomically (temporary file, then rename); refuse to overwrite unless asked."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(to_jsonable(data), f, indent=2)
        publish_atomically(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
