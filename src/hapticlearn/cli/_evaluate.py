"""``hapticlearn evaluate CONFIG.yaml --out DIR``: compare configured pipelines on a task under its protocol."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ._util import AsJson, DataHome, Overwrite, console, fail, print_json, print_results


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
        n_jobs: Annotated[
            int | None,
            typer.Option("--n-jobs", "-j", help="Folds fitted in parallel (joblib workers; -1: all cores). "
                         "Results do not depend on it."),
        ] = None,
        data_home: DataHome = None,
        overwrite: Overwrite = False,
        as_json: AsJson = False,
    ) -> None:
        """Evaluate the config's pipelines beside chance and majority; writes OUT/results.*, plots, report.html.

        An interrupted run started again with the same config and OUT reuses its finished folds.
        """
        from ..evaluation import load_config, run_evaluation
        from ..utils import status

        overrides = [*(option or []), *([f"seed={seed}"] if seed is not None else [])]
        if data_home is not None:
            overrides.append(f"data_home={json.dumps(str(data_home.resolve()))}")  # from here, not the config
        try:
            with status(f"evaluating {config}"):  # one bar per pipeline over its folds shows below
                results = run_evaluation(load_config(config, overrides=overrides), out, overwrite=overwrite,
                                         n_jobs=n_jobs)
        except (FileNotFoundError, FileExistsError, ValueError) as err:
            fail(str(err).replace("pass overwrite=True", "pass --overwrite"))
        if as_json:
            print_json(json.loads((out / "results.json").read_text()))
            return
        record = results.record
        console.print(
            f"task {record['task']['name']} ({record['task']['data']} data), protocol: "
            f"{record['protocol']['description']} ({record['protocol']['n_folds']} folds), "
            f"objects straddle: {'yes' if record['protocol']['object_overlap'] else 'no'}",
            highlight=False,
        )
        print_results(out)
        console.print(f"results written to {out}; per label and CIs over test objects: {out / 'summary.csv'}; "
                      f"report: {out / 'report.html'}", highlight=False)
