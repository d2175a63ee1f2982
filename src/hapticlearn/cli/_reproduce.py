"""``hapticlearn reproduce NAME``: run a paper's experiment and write its results."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated

import typer

from ..utils._logging import logger, status
from ._util import AsJson, Overwrite, console, fail, print_json, print_results, results_folders


def register(app: typer.Typer) -> None:
    @app.command("reproduce")
    def reproduce_cli(
        name: Annotated[str, typer.Argument(help="Reproduction name (hapticlearn reproduce --list).")] = "",
        out: Annotated[Path, typer.Option("--out", "-o", help="Results folder.")] = Path("results"),
        data_home: Annotated[
            Path | None,
            typer.Option("--data-home", help="Data home of the real datasets (default: $HAPTICLEARN_DATA or "
                         "~/hapticlearn_data); a reproduction on simulated data takes a TrialSet file here."),
        ] = None,
        data: Annotated[
            Path | None, typer.Option("--data", hidden=True, help="Deprecated alias of --data-home.")
        ] = None,
        fast: Annotated[bool, typer.Option("--fast", help="Tiny data, few epochs: for CI and a first look.")] = False,
        seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
        list_: Annotated[bool, typer.Option("--list", help="List the reproductions.")] = False,
        option: Annotated[
            list[str] | None,
            typer.Option("--option", "-O", help="A reproduction's own option as KEY=VALUE (YAML value); repeatable."),
        ] = None,
        overwrite: Overwrite = False,
        as_json: AsJson = False,
    ) -> None:
        """Reproduce a paper's experiment; writes OUT/results.json next to the published figures."""
        from ..reproductions import REPRODUCTIONS
        from ..reproductions._registry import get_reproduction

        if list_ or not name:
            from ..reproductions import _load_all

            _load_all()
            if as_json:
                print_json([
                    {"name": r.name, "paper": r.paper, "data": r.default_data, "description": r.description,
                     "options": {k: p.default for k, p in r.options().items()}}
                    for r in REPRODUCTIONS.values()
                ])
                return
            for rep in REPRODUCTIONS.values():
                console.print(f"[bold]{rep.name}[/] ({rep.paper}, data: {rep.default_data}): {rep.description}")
                for key, param in rep.options().items():
                    if key == "overwrite":  # the --overwrite flag
                        continue
                    console.print(f"    -O {key}=...  (default {param.default!r})", highlight=False)
            return
        if data is not None:
            if data_home is not None:
                fail("--data is the old name of --data-home; pass only --data-home")
            logger.warning("--data is deprecated and will be removed; use --data-home")
            data_home = data
        try:
            rep = get_reproduction(name)
        except KeyError as err:
            fail(str(err.args[0]))
        allowed = rep.options()
        options = _parse_options(option or [], {k: p for k, p in allowed.items() if k != "overwrite"}, name)
        if "overwrite" in allowed:
            options["overwrite"] = overwrite
        elif overwrite and (out / "results.json").exists():
            fail(f"{name} cannot replace an earlier run in place; remove {out} or choose another --out")
        try:
            with status(f"reproducing {name}" + (" (fast)" if fast else "")):  # the bars of its steps show below
                result = rep.run(out, data=data_home, fast=fast, seed=seed, **options)
        except (FileNotFoundError, FileExistsError, ValueError) as err:
            fail(str(err))
        if as_json:
            print_json(result)
            return
        for folder in results_folders(out):
            print_results(folder, root=out)
        console.print(f"{name}: results written to {out / 'results.json'}; every number above is on "
                      f"{_data_kind(out)} data", highlight=False)


def _data_kind(out: Path) -> str:
    """'real', 'simulated' or 'real and simulated': what the Results folders under ``out`` were computed on."""
    import json

    kinds = sorted({json.loads((f / "results.json").read_text())["task"]["data"] for f in results_folders(out)})
    return " and ".join(kinds) or "unknown"


def _parse_options(pairs: list[str], allowed: dict[str, inspect.Parameter], name: str) -> dict:
    """``["n_splits=5", "layouts=[32x32, 8x32]"]`` -> keyword arguments.

    Values are read as YAML and checked against the option's default: a bool option takes only true/false, an
    int option only an integer, a tuple option (by default or annotation) a list, or one item as a 1-tuple.
    """
    from ..utils._yaml import ConfigError, load_yaml

    options = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            fail(f"--option {pair!r}: write it as KEY=VALUE")
        if key not in allowed:
            fail(f"--option {key!r}: {name} has no such option; it has {sorted(allowed) or 'none'}")
        try:
            value = load_yaml(f"--option {key}", text=text)
        except ConfigError as err:
            fail(f"--option {key}: {text!r} is not a plain YAML value ({err})")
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
