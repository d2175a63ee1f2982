"""``hapticlearn explore TASK``: exploration policies on held-out objects, score against EPs/touches used."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._util import AsJson, DataHome, Overwrite, console, fail, print_json


def register(app: typer.Typer) -> None:
    @app.command("explore")
    def explore_cli(
        task: Annotated[str, typer.Argument(help="phac2/adjectives, vt60/category or sim-phac/adjectives.")] = "",
        out: Annotated[Path, typer.Option("--out", "-o", help="Results folder.")] = Path("exploration"),
        policy: Annotated[
            list[str] | None,
            typer.Option("--policy", "-p", help="Policies to show (fixed, fixed_stop, random, greedy, greedy_stop); "
                         "all are evaluated. Repeatable."),
        ] = None,
        min_gain: Annotated[float, typer.Option(help="greedy_stop: stop below this expected gain (bits/label).")
                            ] = 0.01,
        max_entropy: Annotated[float, typer.Option(help="*_stop: stop at this posterior entropy (bits/label).")
                               ] = 0.2,
        fast: Annotated[bool, typer.Option("--fast", help="Fewer objects: a first look, not a result.")] = False,
        seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
        list_: Annotated[bool, typer.Option("--list", help="List the tasks set up for exploration.")] = False,
        data_home: DataHome = None,
        overwrite: Overwrite = False,
        as_json: AsJson = False,
    ) -> None:
        """Replay fixed-order, random and greedy information-gain policies on held-out objects; writes
        OUT/results.json, episodes.csv, curve.png and report.html."""
        from ..exploration._run import EXPLORE_TASKS, run_exploration

        if list_ or not task:
            for name, spec in EXPLORE_TASKS.items():
                console.print(f"[bold]{name}[/]: goal: {spec.goal}", highlight=False)
            return
        known = ("fixed", "fixed_stop", "random", "greedy", "greedy_stop")
        unknown = [p for p in policy or () if p not in known]
        if unknown:
            fail(f"unknown policy {unknown[0]!r}; choose from {', '.join(known)}")
        try:
            record = run_exploration(task, out, data_home=data_home, fast=fast, seed=seed, min_gain=min_gain,
                                     max_entropy=max_entropy, overwrite=overwrite)
        except (FileNotFoundError, FileExistsError, ValueError, KeyError) as err:
            fail(str(err).replace("pass overwrite=True", "pass --overwrite"))
        if as_json:
            print_json(record)
            return
        shown = set(policy or known)
        metric = record["scoring"][0]
        base = {b["baseline"]: b["value"] for b in record["baselines"] if b["metric"] == metric}
        console.print(f"{task} ({record['data']} data), {record['protocol_description']}, {record['n_folds']} folds; "
                      f"{metric}: chance {base['chance']:.3f}, majority {base['majority']:.3f}", highlight=False)
        for row in record["final"]:
            if row["metric"] == metric and row["policy"] in shown:
                console.print(f"  {row['policy']:<12} {metric} {row['value']:.3f} [{row['ci_low']:.3f}, "
                              f"{row['ci_high']:.3f}] with {row['mean_actions']:.2f} actions on average",
                              highlight=False)
        console.print(f"goal met: {record['goal']['met']}; results in {out} (report.html, curve.png)",
                      highlight=False)
