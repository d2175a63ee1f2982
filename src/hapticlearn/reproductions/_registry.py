"""The registry behind ``hapticlearn reproduce NAME``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["REPRODUCTIONS", "Reproduction", "register", "get_reproduction", "check_out_dir"]

RunFunction = Callable[..., dict[str, Any]]


@dataclass(frozen=True)
class Reproduction:
    """A paper's experiment: ``run(out_dir, *, data=None, fast=False, seed=0)`` returns the results."""

    name: str
    paper: str
    description: str
    run: RunFunction
    default_data: str = "synthetic"

    def options(self) -> dict[str, Any]:
        """The reproduction's own keyword options beyond ``data``, ``fast`` and ``seed`` (``inspect.Parameter``)."""
        import inspect

        return {
            p.name: p
            for p in inspect.signature(self.run).parameters.values()
            if p.kind is p.KEYWORD_ONLY and p.name not in ("data", "fast", "seed")
        }


REPRODUCTIONS: dict[str, Reproduction] = {}


def register(name: str, *, paper: str, description: str, default_data: str = "synthetic"):
    """Decorator that registers a reproduction's ``run`` function under ``name``."""

    def decorator(func: RunFunction) -> RunFunction:
        if name in REPRODUCTIONS:
            raise ValueError(f"reproduction {name!r} is registered twice")
        run = _reporting(func, name, paper)
        REPRODUCTIONS[name] = Reproduction(name, paper, description, run, default_data)
        return run

    return decorator


def _reporting(func: RunFunction, name: str, paper: str) -> RunFunction:
    """``func`` that, once it has run, writes the ``report.html`` of every Results folder it saved (one template
    for every reproduction: :func:`~hapticlearn.reproductions._report.write_reproduction_report`)."""
    import functools
    import sys

    @functools.wraps(func)
    def run(out_dir, *args: Any, **kwargs: Any) -> dict[str, Any]:
        result = func(out_dir, *args, **kwargs)
        from ._report import write_reproduction_report

        module = sys.modules.get(func.__module__)
        write_reproduction_report(out_dir, name=name, paper=paper, published=getattr(module, "PUBLISHED", None),
                                  published_tasks=getattr(module, "PUBLISHED_TASKS", None),
                                  seed=kwargs.get("seed", 0))
        return result

    return run


def get_reproduction(name: str) -> Reproduction:
    from . import _load_all

    _load_all()
    if name not in REPRODUCTIONS:
        raise KeyError(f"unknown reproduction {name!r}; available: {sorted(REPRODUCTIONS)}")
    return REPRODUCTIONS[name]


def run_reproduction(name: str, out_dir: str | Path, **kwargs: Any) -> dict[str, Any]:
    """Run reproduction ``name`` into ``out_dir``."""
    return get_reproduction(name).run(Path(out_dir), **kwargs)


def check_out_dir(out_dir: str | Path, *, overwrite: bool = False) -> Path:
    """``out_dir`` as a Path, refusing one that holds ``results.json`` already (checked before any training)."""
    out_dir = Path(out_dir)
    if (out_dir / "results.json").exists() and not overwrite:
        raise FileExistsError(f"{out_dir / 'results.json'} exists; choose another --out or remove it")
    return out_dir
