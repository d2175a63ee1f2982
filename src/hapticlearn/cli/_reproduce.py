"""``hapticlearn reproduce NAME``: run a paper's experiment and write its results."""

from __future__ import annotations

import json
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
                for key, default in rep.options().items():
                    console.print(f"    -O {key}=...  (default {default!r})", highlight=False)
            return
        try:
            rep = get_reproduction(name)
        except KeyError as err:
            fail(str(err.args[0]))
        options = _parse_options(option or [], rep.options(), name)
        try:
            results = rep.run(out, data=data, fast=fast, seed=seed, **options)
        except (FileNotFoundError, FileExistsError, ValueError) as err:
            fail(str(err))
        summary = results.get("summary")
        if summary is not None:
            console.print(json.dumps(summary, indent=2, default=str))
        console.print(f"results written to {out / 'results.json'}")


def _parse_options(pairs: list[str], allowed: dict, name: str) -> dict:
    """``["n_splits=5", "layouts=[32x32, 8x32]"]`` -> keyword arguments, values read as YAML."""
    import yaml

    options = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            fail(f"--option {pair!r}: write it as KEY=VALUE")
        if key not in allowed:
            fail(f"--option {key!r}: {name} has no such option; it has {sorted(allowed) or 'none'}")
        value = yaml.safe_load(text)
        options[key] = tuple(value) if isinstance(value, list) else value
    return options
