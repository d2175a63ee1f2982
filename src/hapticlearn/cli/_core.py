"""Core commands: ``--version``, ``sys-info``, ``info`` and ``demo``."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from ..utils._logging import set_log_level
from ._util import AsJson, Overwrite, console, fail, headline_table, new_table, print_json, set_debug


class LogLevel(str, Enum):
    """The levels ``--log-level`` takes."""

    DEBUG = "DEBUG"
    INFO = "INFO"
    WARNING = "WARNING"
    ERROR = "ERROR"
    CRITICAL = "CRITICAL"


def _version_callback(value: bool) -> None:
    if value:
        from .._version import __version__

        typer.echo(f"hapticlearn {__version__}")
        raise typer.Exit()


def register(app: typer.Typer) -> None:
    @app.callback()
    def root(
        version: Annotated[
            bool | None,
            typer.Option("--version", callback=_version_callback, is_eager=True, help="Print the version."),
        ] = None,
        verbose: Annotated[
            int,
            typer.Option(
                "--verbose", "-v", count=True, show_default=False, help="Say more: -v each step, -vv debugging."
            ),
        ] = 0,
        quiet: Annotated[
            bool, typer.Option("--quiet", "-q", help="Errors only: no progress bars, no messages.")
        ] = False,
        log_level: Annotated[
            LogLevel | None, typer.Option("--log-level", help="Log level (overrides -v and -q).", case_sensitive=False)
        ] = None,
        debug: Annotated[
            bool, typer.Option("--debug", help="Show the traceback of an error (also HAPTICLEARN_DEBUG=1).")
        ] = False,
    ) -> None:
        """hapticlearn: learn what objects are like from what a robot feels when it touches them."""
        set_debug(debug)
        if verbose and quiet:
            fail("--verbose and --quiet contradict each other; pass one")
        level = "ERROR" if quiet else {0: "WARNING", 1: "INFO"}.get(verbose, "DEBUG")
        set_log_level(log_level.value if log_level is not None else level)

    @app.command("sys-info")
    def sys_info_cli(as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False) -> None:
        """Versions of Python, hapticlearn and the optional extras found."""
        from ..utils import sys_info

        info = sys_info()
        if as_json:
            print_json(info)
            return
        table = new_table(title=f"hapticlearn {info['hapticlearn']} on Python {info['python']}")
        table.add_column("extra")
        table.add_column("package")
        table.add_column("version")
        for pkg, ver in info["core"].items():
            table.add_row("core", pkg, ver or "[red]missing[/]")
        for extra, pkgs in info["extras"].items():
            for pkg, ver in pkgs.items():
                table.add_row(extra, pkg, ver or "[dim]not installed[/]")
        console.print(table)

    @app.command("info")
    def info_cli(
        file: Annotated[Path, typer.Argument(help="A hapticlearn HDF5 file.")],
        as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
    ) -> None:
        """Trials, objects, EPs, modalities with rates and channel counts, and label tasks of FILE."""
        from ..io import FormatError, read_trialset

        try:
            info = read_trialset(file, preload=False).info()
        except (FileNotFoundError, FormatError) as err:
            fail(str(err))
        info["file"] = str(file)
        if as_json:
            print_json(info)
            return
        console.print(f"[bold]{file}[/]: {info['n_trials']} trials of {info['n_objects']} objects")
        console.print(f"EPs: {', '.join(info['eps'])}")
        table = new_table("modality", "sfreq (Hz)", "channels", "EPs")
        for mod, m in info["modalities"].items():
            table.add_row(mod, f"{m['sfreq']:g}", str(m["n_channels"]), ", ".join(m["eps"]))
        console.print(table)
        tasks = ", ".join(f"{t} ({k})" for t, k in info["tasks"].items()) or "none"
        console.print(f"label tasks: {tasks}")
        console.print(f"images: {info['n_trial_images']} per-trial, {info['n_object_images']} per-object")

    @app.command("demo")
    def demo_cli(
        out: Annotated[Path, typer.Option("--out", "-o", help="Folder for report.json and the figure.")] = Path(
            "demo_out"
        ),
        seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
        overwrite: Overwrite = False,
        as_json: AsJson = False,
    ) -> None:
        """Run the end-to-end demo: synthetic corpus → features → classifier → objects held out."""
        from ..demo import run_demo
        from ..utils import status

        if (out / "report.json").exists() and not overwrite:
            fail(f"{out / 'report.json'} exists; pass --overwrite to replace it")
        with status("running the demo: simulating, extracting features, training"):
            report = run_demo(out, seed=seed, overwrite=overwrite)
        if as_json:
            print_json(report)
            return
        table = new_table(title=f"Task: {report['task']} — {report['split']}")
        for col in ("class", "precision", "recall", "f1", "support"):
            table.add_column(col)
        for cls, m in report["per_class"].items():
            table.add_row(cls, f"{m['precision']:.2f}", f"{m['recall']:.2f}", f"{m['f1']:.2f}", str(m["support"]))
        console.print(table)
        row = {
            "pipeline": " → ".join(report["config"]["pipeline"]),
            "metric": "accuracy",
            "mean": report["accuracy"],
            "chance": report["chance"],  # uniform guessing
            "majority": report["majority"],  # the most frequent test class's share
            "leaky": report["leaky"],
        }
        caption = (f"simulated data ({report['data']}); trained on {report['n_train_objects']} objects, "
                   f"tested on {report['n_test_objects']} unfelt objects, one split")
        console.print(headline_table([row], title="Headline", caption=caption))
        console.print(f"report written to {out / 'report.json'}")
