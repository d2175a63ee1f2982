"""``hapticlearn evaluate CONFIG.yaml --out DIR``: compare configured pipelines on a task under its protocol."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._util import console, fail


def register(app: typer.Typer) -> None:
    @app.command("evaluate")
    def evaluate_cli(
        config: Annotated[Path, typer.Argument(help="YAML config: task, protocol, scoring, seed, pipelines.")],
        out: Annotated[Path, typer.Option("--out", "-o", help="Results folder.")] = Path("evaluation"),
        seed: Annotated[int | None, typer.Option(help="Seed (replaces the config's seed).")] = None,
        option: Annotated[
            list[str] | None,
            typer.Option("--option", "-O", help="Override as dotted.key=value (YAML value), e.g. "
                         "pipelines.rf.1.params.n_estimators=50; repeatable."),
        ] = None,
        overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace a finished run in OUT.")] = False,
    ) -> None:
        """Evaluate the config's pipelines beside chance and majority; writes OUT/results.*, plots, report.html.

        An interrupted run started again with the same config and OUT reuses its finished folds.
        """
        from ..evaluation import load_config, run_evaluation

        overrides = [*(option or []), *([f"seed={seed}"] if seed is not None else [])]
        try:
            results = run_evaluation(load_config(config, overrides=overrides), out, overwrite=overwrite)
        except (FileNotFoundError, FileExistsError, ValueError) as err:
            fail(str(err))
        record = results.record
        console.print(
            f"task {record['task']['name']} ({record['task']['data']} data), protocol: "
            f"{record['protocol']['description']} ({record['protocol']['n_folds']} folds), "
            f"objects straddle: {'yes' if record['protocol']['object_overlap'] else 'no'}",
            highlight=False,
        )
        summary = results.summary(ci=False)
        head = summary[summary["label"] == ""][["pipeline", "metric", "mean", "std", "n_folds"]]
        console.print(head.to_string(index=False, float_format=lambda v: f"{v:.3f}"), highlight=False)
        console.print(f"results written to {out}; CIs over test objects: {out / 'summary.csv'}; report: "
                      f"{out / 'report.html'}", highlight=False)
