import json

from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation import list_tasks


def test_tasks_lists_every_registered_task_as_json():
    result = CliRunner().invoke(app, ["tasks", "--json"])
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)
    assert [r["name"] for r in rows] == list_tasks()
    by_name = {r["name"]: r for r in rows}
    assert by_name["slide20/material"]["objects_held_out"] is False
    assert by_name["phac2/adjectives"] == {**by_name["phac2/adjectives"], "data": "real", "kind": "multilabel"}


def test_tasks_filters_by_data_kind_and_refuses_others():
    result = CliRunner().invoke(app, ["tasks", "--data", "simulated", "--json"])
    assert {r["data"] for r in json.loads(result.output)} == {"simulated"}
    bad = CliRunner().invoke(app, ["tasks", "--data", "fake"])
    assert bad.exit_code == 2 and "'fake' is not one of 'real', 'simulated'" in bad.output
    table = CliRunner().invoke(app, ["tasks"])  # a rich table, wrapped to the terminal's width
    assert table.exit_code == 0 and "┃" in table.output
