"""`write_report`: render the one report template into a self-contained ``report.html``."""

from __future__ import annotations

import base64
import io
import numbers
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["write_report"]

_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml",
         ".gif": "image/gif"}
_FLAGS = ("leaky", "object_overlap")
_COLLAPSE_ROWS = 30


def _cell(value: Any, digits: int, column: str = "") -> dict[str, Any]:
    """What a person reads in a table cell: rounded numbers, yes/no flags, nothing for a missing value."""
    if isinstance(value, (bool, np.bool_)):
        flag = bool(value) and column in _FLAGS
        return {"text": "yes" if value else "no", "num": False, "flag": flag}
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return {"text": "", "num": True, "flag": False}
    if isinstance(value, numbers.Integral):
        return {"text": str(int(value)), "num": True, "flag": False}
    if isinstance(value, numbers.Real):
        return {"text": f"{float(value):.{digits}f}", "num": True, "flag": False}
    if isinstance(value, (list, tuple)):
        return {"text": ", ".join(str(v) for v in value), "num": False, "flag": False}
    return {"text": str(value), "num": False, "flag": False}


def _as_frame(table: Any, what: str) -> pd.DataFrame:
    if isinstance(table, pd.DataFrame):
        return table
    if isinstance(table, Sequence) and all(isinstance(r, Mapping) for r in table):
        return pd.DataFrame(list(table))
    raise TypeError(f"{what} must be a DataFrame or a list of dicts, got {type(table).__name__}")


def _rows(frame: pd.DataFrame, digits: int) -> list[list[dict[str, Any]]]:
    cols = [str(c) for c in frame.columns]
    return [[_cell(v, digits, c) for c, v in zip(cols, row, strict=True)] for row in frame.itertuples(index=False)]


def _figure(item: Any, out: Path, embed: bool) -> dict[str, str]:
    """``{"src", "caption"}`` of a figure: a path (relative to ``out``), a matplotlib Figure, or (caption, either)."""
    caption = ""
    if isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str):
        caption, item = item
    if hasattr(item, "savefig"):  # a matplotlib Figure: always embedded
        buf = io.BytesIO()
        item.savefig(buf, format="png", dpi=100, bbox_inches="tight")
        return {"src": "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode(), "caption": caption}
    if not isinstance(item, (str, os.PathLike)):
        raise TypeError(f"a figure must be a path, a matplotlib Figure or (caption, one of them); got {item!r}")
    path = Path(item)
    full = path if path.is_absolute() else out / path
    if not full.is_file():
        raise FileNotFoundError(f"report figure {full} does not exist")
    mime = _MIME.get(full.suffix.lower())
    if mime is None:
        raise ValueError(f"report figure {full}: unsupported type {full.suffix!r}; use one of {sorted(_MIME)}")
    caption = caption or full.stem.replace("_", " ")
    if embed:
        return {"src": f"data:{mime};base64," + base64.b64encode(full.read_bytes()).decode(), "caption": caption}
    try:
        src = full.resolve().relative_to(out.resolve()).as_posix()
    except ValueError:
        raise ValueError(f"report figure {full} is outside {out}; embed it (embed=True) or move it there") from None
    return {"src": src, "caption": caption}


def write_report(
    out_dir: str | os.PathLike,
    *,
    title: str,
    headline: pd.DataFrame | Sequence[Mapping[str, Any]],
    warnings: Sequence[str] = (),
    tables: Mapping[str, Any] | Sequence[tuple[str, Any]] = (),
    figures: Sequence[Any] = (),
    notes: str | Sequence[str] = (),
    data: str | None = None,
    protocol: str | None = None,
    meta: Mapping[str, Any] | None = None,
    headline_note: str = "",
    digits: int = 3,
    embed: bool = True,
    filename: str = "report.html",
    overwrite: bool = False,
) -> Path:
    """Render a run's report into ``out_dir/filename`` (atomically) and return its path.

    Parameters
    ----------
    out_dir : path
        Folder of the run (created if needed); relative figure paths are read from it.
    title : str
        The page's title and heading.
    headline : DataFrame or list of dict
        The headline table, ideally :func:`headline_table`'s (:data:`HEADLINE_COLUMNS`); rows of pipelines
        ``chance`` and ``majority`` are shaded as baselines, ``leaky`` / ``object_overlap`` flags that are true are
        shown in red.
    warnings : sequence of str
        Shown as a list; the page says "None" when empty, so an absent warning is a statement, not an omission.
    tables : mapping of caption to table, or sequence of (caption, table)
        Further tables (fold scores, per-label scores); long ones are collapsed.
    figures : sequence
        Paths to PNG/JPEG/SVG files (relative to ``out_dir`` or absolute), matplotlib Figures, or
        ``(caption, path_or_figure)``. Embedded as data URIs (``embed=True``: one self-contained file) or linked by
        relative path (``embed=False``; the files must be inside ``out_dir``). A missing file is an error.
    notes : str or sequence of str
        Paragraphs at the end (what the numbers mean, the source of the published figures).
    data : {"real", "simulated"}, optional
        Shown as a badge under the title: every published number says which it is.
    protocol : str, optional
        The evaluation protocol, in words.
    meta : mapping, optional
        Further run facts (task, seed, objects, trials, versions) as a two-column table.
    headline_note : str
        A sentence above the headline table (what the CI is over, how many resamples).
    digits : int, default=3
        Decimals shown for numbers.
    embed : bool, default=True
        Embed figure files in the page.
    filename : str, default="report.html"
        Name of the page inside ``out_dir``.
    overwrite : bool, default=False
        Replace an existing page; otherwise an existing one is an error.

    Returns
    -------
    Path
        The written page.
    """
    import jinja2

    from .._version import __version__

    if data not in (None, "real", "simulated"):
        raise ValueError(f"data must be 'real' or 'simulated' (or None), got {data!r}")
    out = Path(out_dir)
    page = out / filename
    if page.exists() and not overwrite:
        raise FileExistsError(f"{page} exists; pass overwrite=True to replace it")
    head = _as_frame(headline, "headline")
    baseline_rows = (head["pipeline"].isin(("chance", "majority")).tolist() if "pipeline" in head.columns
                     else [False] * len(head))
    head_rows = [{"cells": cells, "baseline": b} for cells, b in zip(_rows(head, digits), baseline_rows, strict=True)]
    items = list(tables.items()) if isinstance(tables, Mapping) else list(tables)
    rendered_tables = []
    for caption, table in items:
        frame = _as_frame(table, f"table {caption!r}")
        rendered_tables.append({"caption": str(caption), "columns": [str(c) for c in frame.columns],
                                "rows": _rows(frame, digits), "n_rows": len(frame),
                                "collapsed": len(frame) > _COLLAPSE_ROWS})
    figs = [_figure(f, out, embed) for f in figures]
    notes = [notes] if isinstance(notes, str) else list(notes)
    env = jinja2.Environment(loader=jinja2.PackageLoader("hapticlearn.report", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    html = env.get_template("report.html.j2").render(
        title=title,
        data=data,
        protocol=protocol,
        meta=[(str(k), _cell(v, digits)["text"]) for k, v in (meta or {}).items()],
        headline={"columns": [str(c) for c in head.columns], "rows": head_rows},
        headline_note=headline_note,
        warnings=[str(w) for w in warnings],
        tables=rendered_tables,
        figures=figs,
        notes=[str(n) for n in notes if str(n).strip()],
        digits=digits,
        version=__version__,
    )
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / f".{filename}.tmp"
    tmp.write_text(html, encoding="utf-8")
    os.replace(tmp, page)
    return page
