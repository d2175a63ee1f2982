"""``hapticlearn reproduce NAME``: run a paper's experiment and write its results."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated

import typer

from ._util import console, fail


def register(app: typer.Typer) -> None:
    @app.command("reproduce")
    def reproduce_cli(
        name: Annotated[str, typer.Argument(help="Reproduction name (hapticlearn reproduce --list).")] = "",
        out: Annotated[Path, typer.Option("--out", "-o", help="Results folder.")] = Path("results"),
        data: Annotated[Path | None, typer.Option(help="Dataset folder or file (default: the registry's).")] = None,
        fast: Annotated[bool, typer.Option("--fast", help="Tiny data, few epochs: for CI and a first look.")] = False,
        seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
        list_: Annotated[bool, typer.Option("--list", help="List the reproductions.")] = False,
        option: Annotated[
            list[str] | None,
            typer.Option("--option", "-O", help="A reproduction's own option as KEY=VALUE (YAML value); repeatable."),
        ] = None,
    ) -> None:
        """Reproduce a paper's experiment; writes OUT/results.json next to the published figures."""
        from ..reproductions import REPRODUCTIONS
        from ..reproductions._registry import get_reproduction

        if list_ or not name:
            from ..reproductions import _load_all

            _load_all()
            for rep in REPRODUCTIONS.values():
                console.print(f"[bold]{rep.name}[/] ({rep.paper}, data: {rep.default_data}): {rep.description}")
                for key, param in rep.options().items():
                    console.print(f"    -O {key}=...  (default {param.default!r})", highlight=False)
            return
        try:
            rep = get_reproduction(name)
        except KeyError as err:
            fail(str(err.args[0]))
        options = _parse_options(option or [], rep.options(), name)
        try:
            rep.run(out, data=data, fast=fast, seed=seed, **options)
        except (FileNotFoundError, FileExistsError, ValueError) as err:
            fail(str(err))
        _print_headlines(out)
        console.print(f"results written to {out / 'results.json'}")


def _print_headlines(out: Path) -> None:
    """One line per task and pipeline of every Results folder under ``out``: the headline metrics, with flags."""
    from rich.table import Table

    from ..evaluation import Results

    for folder in sorted({p.parent for p in out.rglob("results.csv")}):
        results = Results.load(folder)
        summary = results.summary(ci=False)
        summary = summary[summary["label"] == ""]
        title = f"{results.record['task']['name']} ({results.record['task']['data']} data): "
        title += results.record["protocol"]["description"]
        table = Table("pipeline", "metric", "mean ± std over folds", "flags", title=title)
        for r in summary.itertuples():
            flags = ", ".join(f for f, on in (("leaky", r.leaky), ("objects straddle", r.object_overlap)) if on)
            std = "" if r.std != r.std else f" ± {r.std:.3f}"  # NaN: a single fold
            table.add_row(r.pipeline, r.metric, f"{r.mean:.3f}{std}", flags)
        console.print(table)


def _parse_options(pairs: list[str], allowed: dict[str, inspect.Parameter], name: str) -> dict:
    """``["n_splits=5", "layouts=[32x32, 8x32]"]`` -> keyword arguments.

    Values are read as YAML and checked against the option's default: a bool option takes only true/false, an
    int option only an integer, a tuple option (by default or annotation) a list, or one item as a 1-tuple.
    """
    import yaml

    options = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            fail(f"--option {pair!r}: write it as KEY=VALUE")
        if key not in allowed:
            fail(f"--option {key!r}: {name} has no such option; it has {sorted(allowed) or 'none'}")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as err:
            fail(f"--option {key}: {text!r} is not a YAML value ({err.__class__.__name__})")
        default = allowed[key].default
        if isinstance(default, (tuple, list)) or "tuple" in str(allowed[key].annotation):
            value = tuple(value) if isinstance(value, list) else (value,)
        scalars = {"bool": bool, "int": int, "float": float, "str": str}
        expected = type(default) if isinstance(default, tuple(scalars.values())) else None
        if expected is None and default is None:  # e.g. "int | None": the first type named
            expected = scalars.get(str(allowed[key].annotation).split("|")[0].strip())
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if value is None or (expected is not None and type(value) is not expected):
            what = expected.__name__ if expected is not None else "a value"
            fail(f"--option {key} expects {what}, got {text!r}")
        options[key] = value
    return options
