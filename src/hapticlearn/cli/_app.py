"""The typer app. Each command group lives in its own module (``cli/_<name>.py``) and registers itself here."""

from __future__ import annotations

import importlib
import sys

import typer

from ._errors import EXIT_USER, GuardedGroup, report

HELP = "hapticlearn: learn what objects are like from what a robot feels when it touches them."

#: The command modules, in the order their commands appear in ``--help``; each has ``register(app)``.
COMMAND_MODULES = (
    "_core",
    "_reproduce",
    "_datasets",
    "_import",
    "_export",
    "_evaluate",
    "_tasks",
    "_neural",
    "_simulate",
    "_segment",
    "_plot",
    "_benchmark",
    "_explore",
)

# Plain (click) help and usage errors, not rich panels: typer's rich help imports rich.markdown and markdown-it,
# about 40 % of the start-up of ``hapticlearn --help`` (benchmarks/bench_cli.py); usage errors stay one line.
app = typer.Typer(
    name="hapticlearn", help=HELP, no_args_is_help=True, add_completion=True, cls=GuardedGroup, rich_markup_mode=None
)

for _name in COMMAND_MODULES:
    importlib.import_module(f".{_name}", __package__).register(app)


def main() -> None:
    """Entry point of the ``hapticlearn`` script: every error is one line on stderr and an exit code >= 1.

    Commands' errors are caught by :class:`~hapticlearn.cli._errors.GuardedGroup` (also under typer's CliRunner);
    this catches whatever escapes it. ``--debug`` or ``HAPTICLEARN_DEBUG=1`` shows tracebacks instead.
    """
    from ._util import debug_enabled

    try:
        app()
    except Exception as err:
        if debug_enabled():
            raise
        sys.exit(max(report(err), EXIT_USER))
