"""The ``report.html`` of every reproduction: one page per saved :class:`Results` folder under the run's folder
and, where there are several, one page at its top that puts their headlines side by side."""

from __future__ import annotations

import numbers
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from ..utils import logger

__all__ = ["published_figures", "write_reproduction_report"]


def published_figures(published: Any) -> dict[str, float]:
    """``{pipeline: figure}`` from a reproduction's ``PUBLISHED`` (``{name: number}`` or ``{name: {"": number}}``);
    entries of other shapes are left to the reproduction's own JSON."""
    out: dict[str, float] = {}
    for name, value in (published or {}).items() if isinstance(published, Mapping) else ():
        if isinstance(value, numbers.Real) and not isinstance(value, bool):
            out[str(name)] = float(value)
        elif isinstance(value, Mapping) and isinstance(value.get(""), numbers.Real):
            out[str(name)] = float(value[""])
    return out


def _folders(out: Path) -> list[Path]:
    return sorted({p.parent for p in out.rglob("results.csv") if (p.parent / "folds.json").is_file()
                   and (p.parent / "results.json").is_file()})


def write_reproduction_report(out_dir: str | os.PathLike, *, name: str, paper: str, published: Any = None,
                              published_tasks: Any = None, n_boot: int = 200, seed: int = 0) -> Path | None:
    """Write ``report.html`` into every Results folder under ``out_dir`` and, with several, a combined one at
    ``out_dir``; returns the top page (None where the run saved no Results).

    The headline of each page has the chance and majority baselines, the CI over test objects and, where the
    paper gives one, the published figure (for the tasks named in ``published_tasks``; without it, only where the
    run saved a single Results folder, so a figure is never set beside another task's number); the Results'
    warnings are on every page. ``n_boot`` resamples (200 by
    default: a report's CI, said on the page; the reproduction's own JSON keeps its own) keep the pages quick to
    write after a long run.
    """
    from ..evaluation import Results
    from ..evaluation._report import results_figures, write_results_report
    from ..report import headline_table, write_report

    out = Path(out_dir)
    folders = _folders(out)
    if not folders:
        return None
    figures_published = published_figures(published)
    heads, warnings, figures, pages = [], [], [], []
    data_kinds = set()
    for folder in folders:
        results = Results.load(folder)
        where = folder.relative_to(out).as_posix() if folder != out else "."
        task = results.record["task"]["name"]
        applies = task in published_tasks if published_tasks is not None else len(folders) == 1
        known = {p: v for p, v in figures_published.items() if applies and p in set(results.frame["pipeline"])}
        summary = results.summary(ci=n_boot > 0, n_boot=max(n_boot, 1), random_state=seed)
        figs = results_figures(results, folder, summary=summary, published=known or None)
        page = write_results_report(results, folder, title=f"{name}: {results.record['task']['name']} ({where})",
                                    summary=summary, published=known or None, figures=figs, n_boot=n_boot,
                                    notes=[f"Reproduction {name} of {paper}."])
        pages.append(page)
        data_kinds.add(results.record["task"]["data"])
        heads.append(headline_table(summary, published=known or None).assign(results=where))
        warnings.extend(f"{where}: {w}" for w in results.warnings)
        figures.extend((f"{where}: {f}", folder / f) for f in figs if f.startswith("scores"))
    if folders == [out]:
        return pages[0]
    head = pd.concat(heads, ignore_index=True)
    head = head[["results", *[c for c in head.columns if c != "results"]]]
    extra = sorted(p for p in out.glob("*.png"))
    logger.info("%s: reports in %d Results folders", name, len(folders))
    return write_report(
        out, title=f"{name}: {paper}", headline=head, warnings=warnings,
        figures=[*((p.stem.replace("_", " "), p) for p in extra), *figures],
        headline_note=f"value: mean over folds; CI: 95 % bootstrap over test objects ({n_boot} resamples); each "
                      "Results folder's own report.html has its fold tables, split manifest and confusion matrices.",
        notes=[f"Reproduction {name} of {paper}.", "Per-folder reports: "
               + ", ".join(p.relative_to(out).as_posix() for p in pages) + "."],
        data=data_kinds.pop() if len(data_kinds) == 1 else None,
        meta={"data": " and ".join(sorted(data_kinds))} if len(data_kinds) > 1 else None, overwrite=True,
    )
