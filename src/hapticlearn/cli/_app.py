"""The typer app. Each command group lives in its own module and registers itself here."""

from __future__ import annotations

import typer

from . import _core, _datasets, _evaluate, _import, _neural, _reproduce, _simulate, _tasks

HELP = "hapticlearn: learn what objects are like from what a robot feels when it touches them."

app = typer.Typer(name="hapticlearn", help=HELP, no_args_is_help=True, add_completion=False)

for _module in (_core, _reproduce, _datasets, _import, _evaluate, _tasks, _neural, _simulate):
    _module.register(app)


def main() -> None:
    """Entry point of the ``hapticlearn`` script."""
    app()
