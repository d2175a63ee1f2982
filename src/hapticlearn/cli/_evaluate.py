"""``hapticlearn evaluate CONFIG.yaml --out DIR``: run a configured experiment under a stated split protocol."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ._util import console, fail


def register(app: typer.Typer) -> None:
    @app.command("evaluate")
    def evaluate_cli(
        config: Annotated[Path, typer.Argument(help="YAML config: dataset, task, pipeline, split, metrics.")],
        out: Annotated[Path, typer.Option("--out", "-o", help="Results folder.")] = Path("evaluation"),
        overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace a finished run in OUT.")] = False,
    ) -> None:
        """Evaluate a pipeline; writes OUT/results.json, per-fold CSVs, plots and OUT/report.html.

        An interrupted run started again with the same config and OUT resumes from its finished folds.
        """
        from ..evaluation import load_config, run_evaluation

        try:
            cfg = load_config(config)
            results = run_evaluation(cfg, out, overwrite=overwrite)
        except (FileNotFoundError, FileExistsError, ValueError, KeyError) as err:
            fail(str(err.args[0]) if err.args else str(err))
        console.print(json.dumps({"protocol": results["protocol"], "summary": results["summary"]}, indent=2))
        console.print(f"results written to {out / 'results.json'}; report: {out / 'report.html'}")
