"""Reproductions of the papers' experiments, one module per paper named ``<author><year>``.

Each module registers a function ``run(out_dir, *, data=None, fast=False, seed=0) -> dict`` with
:func:`register`; ``hapticlearn reproduce NAME`` calls it. The function writes
``out_dir/results.json`` (with :func:`hapticlearn.utils.run_record` as its header) and returns
the same dict.
"""

from ._registry import REPRODUCTIONS, Reproduction, get_reproduction, register

__all__ = ["REPRODUCTIONS", "Reproduction", "get_reproduction", "register"]

# Importing a reproduction module registers it; add new ones here.
_MODULES: tuple[str, ...] = ("chu2013", "gao2020", "corradi2017", "kerzel2019", "haptic_images", "mmm",
                            "exploration")


def _load_all() -> None:
    import importlib

    for name in _MODULES:
        importlib.import_module(f"{__name__}.{name}")
