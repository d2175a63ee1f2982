"""``hapticlearn tasks``: the registered prediction problems that ``Evaluation`` and ``evaluate`` run on."""

from __future__ import annotations

from enum import Enum
from typing import Annotated

import typer

from ._util import AsJson, console, new_table, print_json


class DataKind(str, Enum):
    """Real recordings or simulated ones."""

    real = "real"
    simulated = "simulated"


def register(app: typer.Typer) -> None:
    @app.command("tasks")
    def tasks_cli(
        data: Annotated[DataKind | None, typer.Option("--data", help="Only real or only simulated tasks.")] = None,
        as_json: AsJson = False,
    ) -> None:
        """The registered tasks: dataset, target and kind, real or simulated, whether objects can be held out."""
        from ..evaluation import get_task, list_tasks

        rows = [get_task(name).to_dict() for name in list_tasks(None if data is None else data.value)]
        if as_json:
            print_json(rows)
            return
        table = new_table("task", "data", "dataset", "target", "kind", "objects held out", "description")
        for r in rows:
            target = ", ".join(r["target"]) if isinstance(r["target"], list) else r["target"]
            held = "yes" if r["objects_held_out"] else "[yellow]no (within object)[/]"
            table.add_row(r["name"], r["data"], r["dataset"], target, r["kind"], held, r["description"])
        console.print(table)
