"""Helpers shared by the commands: one-line user errors, JSON output, the headline table, shared option types."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer

from ..utils._logging import stderr_console, stop_bars

if TYPE_CHECKING:
    import pandas as pd
    from rich.console import Console
    from rich.table import Table

    from ..evaluation import Results



class _LazyConsole:
    """A rich console made on first use: ``hapticlearn --help`` never imports rich."""

    def __init__(self, make: Callable[[], Console]) -> None:
        self._make = make
        self._console: Console | None = None

    def __getattr__(self, name: str) -> Any:
        if self._console is None:
            self._console = self._make()
        return getattr(self._console, name)


def _stdout_console() -> Console:
    from rich.console import Console

    return Console()


console = _LazyConsole(_stdout_console)  #: results, on stdout
err_console = _LazyConsole(stderr_console)  #: errors, on stderr (the console the progress bars use)


def new_table(*columns: str, **options: Any) -> Table:
    """A rich ``Table`` (imported on first use)."""
    from rich.table import Table

    return Table(*columns, **options)

#: The one ``--data-home`` option of every command that reads registered datasets.
DataHome = Annotated[
    Path | None,
    typer.Option(
        "--data-home",
        help="Folder that holds the dataset folders (default: $HAPTICLEARN_DATA or ~/hapticlearn_data).",
    ),
]
#: The one ``--overwrite`` option of every command that writes.
Overwrite = Annotated[bool, typer.Option("--overwrite", help="Replace existing output instead of refusing.")]
#: ``--json`` on every command that prints results.
AsJson = Annotated[bool, typer.Option("--json", help="Print JSON (for machines) instead of the table.")]


class Compression(str, Enum):
    """HDF5 compression of the arrays of a written file (``default``: the format's measured default)."""

    default = "default"
    lzf = "lzf"
    gzip = "gzip"
    none = "none"


CompressionOpt = Annotated[
    Compression, typer.Option("--compression", help="HDF5 compression of the arrays; default: the format's (lzf).")
]


def compression_filter(choice: Compression) -> str:
    """The filter name ``write_trialset`` takes for a ``--compression`` choice."""
    from ..io import DEFAULT_COMPRESSION

    return DEFAULT_COMPRESSION if choice is Compression.default else choice.value


_debug = False


def set_debug(enabled: bool) -> None:
    """``--debug``: let exceptions through with their traceback instead of one line (see ``cli/_errors.py``)."""
    global _debug
    _debug = bool(enabled)


def debug_enabled() -> bool:
    """Whether ``--debug`` was given or ``HAPTICLEARN_DEBUG`` is set to 1 (true, yes)."""
    import os

    return _debug or os.environ.get("HAPTICLEARN_DEBUG", "").strip().lower() in ("1", "true", "yes")


def fail(message: str) -> NoReturn:
    """Print ``message`` to stderr and exit with code 1."""
    stop_bars()  # the error on a clean line, not under a bar whose loop raised
    message = " ".join(str(message).split())  # one line, whatever the exception's text held
    err_console.print(f"[bold red]error:[/] {message}", highlight=False, soft_wrap=True, markup=True)
    raise typer.Exit(code=1)


def print_json(data: Any) -> None:
    """``data`` as indented JSON on stdout (numpy scalars and paths as their text)."""
    typer.echo(json.dumps(data, indent=2, default=str))


def _num(value: Any) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(value) else value


def _fmt(value: Any) -> str:
    number = _num(value)
    return "" if number is None else f"{number:.3f}"


def headline_table(rows: Iterable[Mapping[str, Any]], *, title: str | None = None, caption: str | None = None) -> Table:
    """The headline numbers as one rich table: the one table every command that scores something prints.

    Each row maps ``pipeline``, ``metric``, ``mean`` and optionally ``std`` (over folds), ``ci_low``/``ci_high``,
    ``chance``, ``majority``, ``n_folds``, ``leaky`` and ``object_overlap``. Empty columns are left out.
    """
    from rich import box
    from rich.table import Table

    rows = list(rows)
    has = {key: any(_num(r.get(key)) is not None for r in rows) for key in ("std", "ci_low", "chance", "majority")}
    has["n_folds"] = len({_num(r.get("n_folds")) for r in rows} - {None}) > 1  # one count: say it in the caption
    has["flags"] = any(r.get("leaky") or r.get("object_overlap") for r in rows)
    notes = [text for key, text in (("std", "sd over folds"), ("ci_low", "CI: bootstrap over test objects"))
             if has[key]]
    caption = "; ".join([*([caption] if caption else []), *notes]) or None
    table = Table(title=title, caption=caption, title_justify="left", caption_justify="left", box=box.SIMPLE_HEAD)
    for key in ("pipeline", "metric"):  # names stay whole up to 24 characters; the numbers never wrap
        width = max([len(key), *(len(str(r[key])) for r in rows)])
        table.add_column(key, overflow="fold", min_width=min(24, width))
    table.add_column("mean ± sd" if has["std"] else "value", justify="right", no_wrap=True)
    for key, head in (("ci_low", "95% CI"), ("chance", "chance"), ("majority", "majority"), ("n_folds", "folds")):
        if has[key]:
            table.add_column(head, justify="right", no_wrap=True)
    if has["flags"]:
        table.add_column("flags")
    for r in rows:
        std = _fmt(r.get("std"))
        cells = [str(r["pipeline"]), str(r["metric"]), _fmt(r["mean"]) + (f" ± {std}" if std else "")]
        if has["ci_low"]:
            low, high = _fmt(r.get("ci_low")), _fmt(r.get("ci_high"))
            cells.append(f"[{low}, {high}]" if low and high else "")
        cells += [_fmt(r.get(key)) for key in ("chance", "majority") if has[key]]
        if has["n_folds"]:
            n = _num(r.get("n_folds"))
            cells.append("" if n is None else str(int(n)))
        if has["flags"]:
            flags = (("leaky", "[red]leaky[/]"), ("object_overlap", "[yellow]objects straddle[/]"))
            cells.append(", ".join(text for key, text in flags if r.get(key)))
        table.add_row(*cells)
    return table


def results_rows(results: Results, summary: pd.DataFrame | None = None) -> list[dict[str, Any]]:
    """The headline rows of :class:`~hapticlearn.evaluation.Results` for :func:`headline_table`.

    One row per pipeline and metric (the ``label == ""`` rows of ``summary``, default ``results.summary(ci=False)``),
    the chance and majority baselines of the same metric beside it instead of as rows of their own.
    """
    from ..evaluation import BASELINES

    summary = results.summary(ci=False) if summary is None else summary
    head = summary[summary["label"].fillna("").astype(str) == ""]
    base = {(r.pipeline, r.metric): r.mean for r in head.itertuples() if r.pipeline in BASELINES}
    rows = []
    for r in head.itertuples():
        if r.pipeline in BASELINES:
            continue
        rows.append({
            "pipeline": r.pipeline,
            "metric": r.metric,
            "mean": r.mean,
            "std": r.std,
            "ci_low": getattr(r, "ci_low", None),
            "ci_high": getattr(r, "ci_high", None),
            "chance": base.get(("chance", r.metric)),
            "majority": base.get(("majority", r.metric)),
            "n_folds": r.n_folds,
            "leaky": bool(r.leaky),
            "object_overlap": bool(r.object_overlap),
        })
    return rows


def print_results(folder: Path, *, root: Path | None = None) -> None:
    """Print the headline table of the saved Results ``folder`` (its ``summary.csv`` gives CIs where present)."""
    import pandas as pd

    from ..evaluation import Results

    results = Results.load(folder)
    summary = None
    if (folder / "summary.csv").is_file():
        summary = pd.read_csv(folder / "summary.csv", keep_default_na=False, na_values={"mean": ["", "nan"]},
                              dtype={"label": str, "pipeline": str, "metric": str})
        for col in ("mean", "std", "ci_low", "ci_high", "n_folds"):
            if col in summary:
                summary[col] = pd.to_numeric(summary[col], errors="coerce")
        for col in ("leaky", "object_overlap"):
            summary[col] = summary[col].astype(str).str.lower() == "true"
    record = results.record
    where = folder.relative_to(root) if root is not None and folder != root else None
    title = f"{record['task']['name']} ({record['task']['data']} data)" + (f" — {where}" if where else "")
    protocol = record["protocol"]
    caption = f"{protocol['description']}, {protocol['n_folds']} folds, {record['n_objects']} objects"
    console.print(headline_table(results_rows(results, summary), title=title, caption=caption))


def results_folders(out: Path) -> list[Path]:
    """The saved Results folders under ``out`` (``out`` itself included), sorted."""
    return sorted({p.parent for p in out.rglob("results.csv") if (p.parent / "folds.json").is_file()})
