"""``hapticlearn benchmark [--tasks ...] [--pipelines ...] [--fast] --out DIR``: every method on every corpus."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ._util import AsJson, DataHome, Overwrite, console, fail, headline_table, print_json


def register(app: typer.Typer) -> None:
    @app.command("benchmark")
    def benchmark_cli(
        out: Annotated[Path, typer.Option("--out", "-o", help="Benchmark folder (results, leaderboard, cache).")],
        tasks: Annotated[
            list[str] | None, typer.Option("--tasks", "-t", help="Benchmark task; repeatable (default: all).")
        ] = None,
        pipelines: Annotated[
            list[str] | None, typer.Option("--pipelines", "-p", help="Pipeline name; repeatable (default: all).")
        ] = None,
        fast: Annotated[bool, typer.Option("--fast", help="A few objects per task, small models (CI).")] = False,
        seed: Annotated[int, typer.Option(help="Seed of protocols, models and baselines.")] = 0,
        threads: Annotated[
            int | None, typer.Option("--threads", help="Cap on BLAS/OpenMP threads (1 on a shared machine).")
        ] = None,
        device: Annotated[
            str | None, typer.Option("--device", help="Torch device of the neural pipelines (e.g. cuda).")
        ] = None,
        only_finished: Annotated[
            bool, typer.Option("--only-finished", help="Compute nothing: gather the pipelines finished under OUT.")
        ] = False,
        list_only: Annotated[bool, typer.Option("--list", help="List the tasks and their pipelines; run nothing.")]
        = False,
        data_home: DataHome = None,
        overwrite: Overwrite = False,
        as_json: AsJson = False,
    ) -> None:
        """Run the benchmark: tidy results, a leaderboard (CSV, Markdown, HTML) and per-task details under OUT.

        Finished pipelines are read back from OUT (a rerun with one new pipeline costs only that pipeline) unless
        --overwrite; inputs are cached under OUT/cache. Real tasks whose dataset is absent are skipped and listed.
        """
        from ..benchmark import get_benchmark_task, list_benchmark_tasks, run_benchmark

        if list_only:
            names = tasks or list_benchmark_tasks()
            try:
                listing = {n: {p: s.description for p, s in get_benchmark_task(n).pipelines.items()} for n in names}
            except KeyError as err:
                fail(str(err.args[0]))
            if as_json:
                print_json(listing)
                return
            for name, pipes in listing.items():
                console.print(f"[bold]{name}[/] ({get_benchmark_task(name).protocol})", highlight=False)
                for p, desc in pipes.items():
                    console.print(f"  {p}: {desc}", highlight=False)
            return
        try:
            bench = run_benchmark(out, tasks=tasks, pipelines=pipelines, fast=fast, seed=seed, data_home=data_home,
                                  overwrite=overwrite, n_threads=threads, device=device,
                                  only_finished=only_finished)
        except KeyError as err:
            fail(str(err.args[0]))
        except (FileNotFoundError, FileExistsError, ValueError) as err:
            fail(str(err).replace("pass overwrite=True", "pass --overwrite"))
        board = bench.leaderboard()
        if as_json:
            print_json(json.loads(board.to_json(orient="records")))
            return
        for task, rows in board.groupby("task", sort=False):
            first = rows.iloc[0]
            table_rows = [{"pipeline": r.pipeline, "metric": r.metric, "mean": r.score, "ci_low": r.ci_low,
                           "ci_high": r.ci_high, "chance": r.chance, "majority": r.majority, "leaky": r.leaky,
                           "object_overlap": r.object_overlap} for r in rows.itertuples()]
            console.print(headline_table(table_rows, title=f"{task} ({first['data']} data)",
                                         caption=first["protocol"]))
        for task, why in bench.record["skipped"].items():
            console.print(f"skipped {task}: {why}", highlight=False)
        console.print(f"leaderboard: {out / 'leaderboard.md'}, {out / 'index.html'}; tidy results: "
                      f"{out / 'results.csv'}", highlight=False)
