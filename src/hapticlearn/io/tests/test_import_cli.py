"""``hapticlearn import csv|npz|table|rosbag`` in-process: files written, reports, one-line errors."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from hapticlearn import read_trialset
from hapticlearn.cli import app
from hapticlearn.io import import_csv

runner = CliRunner()


def _recordings(folder, bad: bool = False):
    folder.mkdir()
    for name in ("cork_1", "cork_2", "steel_1"):
        pd.DataFrame({"t": np.arange(8) / 10, "pdc": np.arange(8.0), "tac": -np.arange(8.0)}).to_csv(
            folder / f"{name}.csv", index=False
        )
    if bad:
        (folder / "steel_2.csv").write_text("t,pdc,tac\n0,1,2\n0.1,1,oops\n")
    (folder / "mapping.yaml").write_text(
        yaml.safe_dump(
            {
                "files": "*_*.csv",
                "pattern": r"(?P<object>[a-z]+)_\d\.csv",
                "time": "t",
                "ep": "press",
                "modalities": {"biotac0": ["pdc", "tac"]},
            }
        )
    )
    (folder / "labels.csv").write_text("object_id,material\ncork,cork\nsteel,metal\n")


def test_import_csv_writes_the_same_file_as_python(tmp_path):
    folder = tmp_path / "rec"
    _recordings(folder)
    out = tmp_path / "out.h5"
    args = ["import", "csv", str(folder), "-m", str(folder / "mapping.yaml"), "--labels", str(folder / "labels.csv")]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "3 trials of 2 objects" in " ".join(result.output.split())
    expected, _ = import_csv(folder, folder / "mapping.yaml", labels=folder / "labels.csv")
    assert read_trialset(out) == expected
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 1 and "exists" in result.output
    assert runner.invoke(app, [*args, "--out", str(out), "--overwrite"]).exit_code == 0


def test_import_csv_skip_writes_the_report(tmp_path):
    folder = tmp_path / "rec"
    _recordings(folder, bad=True)
    out = tmp_path / "out.h5"
    base = ["import", "csv", str(folder), "-m", str(folder / "mapping.yaml"), "--out", str(out)]
    result = runner.invoke(app, base)
    assert result.exit_code == 1 and "steel_2.csv, row 3, field 'tac': not a number: 'oops'" in " ".join(
        result.output.split()
    )
    assert not out.exists()
    result = runner.invoke(app, [*base, "--on-error", "skip"])
    assert result.exit_code == 0, result.output
    report = pd.read_csv(tmp_path / "out.skipped.csv")
    assert report["trial_id"].tolist() == ["steel_2"] and report["row"].tolist() == [3]
    assert len(read_trialset(out)) == 3
    assert runner.invoke(app, [*base, "--on-error", "maybe"]).exit_code == 1


def test_the_mapping_may_set_on_error_and_the_option_overrides_it(tmp_path):
    folder = tmp_path / "rec"
    _recordings(folder, bad=True)
    mapping = yaml.safe_load((folder / "mapping.yaml").read_text())
    (folder / "mapping.yaml").write_text(yaml.safe_dump({**mapping, "on_error": "skip"}))
    base = ["import", "csv", str(folder), "-m", str(folder / "mapping.yaml"), "--out", str(tmp_path / "out.h5")]
    result = runner.invoke(app, base)
    assert result.exit_code == 0, result.output
    assert pd.read_csv(tmp_path / "out.skipped.csv")["trial_id"].tolist() == ["steel_2"]
    result = runner.invoke(app, [*base, "--on-error", "raise", "--overwrite"])
    assert result.exit_code == 1 and "not a number: 'oops'" in result.output
    result = runner.invoke(app, [*base, "--time-unit", "hours", "--overwrite"])
    assert result.exit_code == 1 and "field 'time_unit'" in " ".join(result.output.split())


def test_import_csv_from_options_only(tmp_path):
    folder = tmp_path / "rec"
    _recordings(folder)
    out = tmp_path / "o.h5"
    result = runner.invoke(
        app,
        [
            "import",
            "csv",
            str(folder),
            "--files",
            "*_*.csv",
            "--modality",
            "b=pdc",
            "--sfreq",
            "10",
            "--ep",
            "tap",
            "--object",
            "thing",
            "--ignore",
            "t",
            "--ignore",
            "tac",
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    trials = read_trialset(out)
    assert trials.groups.tolist() == ["thing"] * 3 and trials[0].signal("tap", "b").ch_names == ("pdc",)
    result = runner.invoke(app, ["import", "csv", str(folder), "--modality", "nonsense", "--out", str(out)])
    assert result.exit_code == 1 and "NAME=COL1" in result.output
    result = runner.invoke(app, ["import", "csv", str(folder), "--modality", "b=pdc", "--out", str(tmp_path / "x.txt")])
    assert result.exit_code == 1 and ".h5" in result.output


def test_import_npz_and_table_commands(tmp_path):
    np.savez(tmp_path / "a.npz", x=np.arange(10.0).reshape(2, 5))
    pd.DataFrame({"file": ["a.npz"], "trial": ["t"], "object": ["o"]}).to_csv(tmp_path / "m.csv", index=False)
    (tmp_path / "npz.yaml").write_text("modalities: {x: {sfreq: 5}}\nep: tap\n")
    result = runner.invoke(
        app, ["import", "npz", str(tmp_path / "m.csv"), "-m", str(tmp_path / "npz.yaml"), "-o", str(tmp_path / "n.h5")]
    )
    assert result.exit_code == 0, result.output
    np.testing.assert_array_equal(
        read_trialset(tmp_path / "n.h5")[0].signal("tap", "x").data, np.arange(10.0).reshape(2, 5)
    )

    pd.DataFrame({"trial": "t", "ep": "tap", "object": "o", "time": np.arange(4) / 2, "fx": [1.0, 2, 3, 4]}).to_parquet(
        tmp_path / "long.parquet"
    )
    result = runner.invoke(
        app,
        [
            "import",
            "table",
            str(tmp_path / "long.parquet"),
            "--modality",
            "ft=fx",
            "--time",
            "time",
            "-o",
            str(tmp_path / "t.h5"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert read_trialset(tmp_path / "t.h5")[0].signal("tap", "ft").sfreq == 2.0


def test_import_rosbag_command(tmp_path):
    pytest.importorskip("rosbags")
    spec = importlib.util.spec_from_file_location("_bags", Path(__file__).with_name("test_import_rosbag.py"))
    bags = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bags)
    TOPICS, write_bag = bags.TOPICS, bags.write_bag
    write_bag(tmp_path / "cup_1.bag", ros1=True)
    (tmp_path / "bag.yaml").write_text(yaml.safe_dump({"topics": TOPICS, "ep_topic": "/ep"}))
    result = runner.invoke(
        app,
        [
            "import",
            "rosbag",
            str(tmp_path / "cup_1.bag"),
            "-m",
            str(tmp_path / "bag.yaml"),
            "--object",
            "cup",
            "-o",
            str(tmp_path / "b.h5"),
        ],
    )
    assert result.exit_code == 0, result.output
    trials = read_trialset(tmp_path / "b.h5")
    assert trials.eps == ["squeeze", "hold"] and trials.groups.tolist() == ["cup"]


def test_nothing_imported_writes_the_report_but_no_file(tmp_path):
    (tmp_path / "rec").mkdir()
    (tmp_path / "rec" / "a_1.csv").write_text("t,pdc\n0,x\n")
    out = tmp_path / "none.h5"
    result = runner.invoke(
        app,
        [
            "import",
            "csv",
            str(tmp_path / "rec"),
            "--modality",
            "b=pdc",
            "--time",
            "t",
            "--ep",
            "tap",
            "--object",
            "o",
            "--on-error",
            "skip",
            "-o",
            str(out),
        ],
    )
    assert result.exit_code == 1 and "no trials imported" in result.output
    assert not out.exists()
    assert pd.read_csv(tmp_path / "none.skipped.csv")["reason"].tolist() == ["not a number: 'x'"]


def _lerobot_table(path: Path, n: int = 50) -> np.ndarray:
    import pyarrow as pa
    import pyarrow.parquet as pq

    state = np.random.default_rng(3).normal(size=(n, 6))
    pq.write_table(
        pa.table(
            {
                "observation.state": pa.array(list(state), type=pa.list_(pa.float64())),
                "timestamp": np.tile(np.arange(n // 2) / 10, 2),
                "frame_index": np.tile(np.arange(n // 2), 2),
                "episode_index": np.repeat([0, 1], n // 2),
                "index": np.arange(n),
            }
        ),
        path,
    )
    return state


def test_import_table_reads_a_lerobot_style_table_with_ep_and_object(tmp_path):
    state = _lerobot_table(tmp_path / "ep.parquet")
    out = tmp_path / "t.h5"
    args = ["import", "table", str(tmp_path / "ep.parquet"), "--out", str(out), "--modality", "arm=observation.state"]
    args += ["--trial-column", "episode_index", "--time", "timestamp", "--ep", "reach", "--object", "cup"]
    result = runner.invoke(app, [*args, "--ignore", "frame_index", "--ignore", "index", "--compression", "gzip"])
    assert result.exit_code == 0, result.output
    trials = read_trialset(out)
    assert list(trials.trial_ids) == ["0", "1"] and trials.eps == ["reach"]
    np.testing.assert_array_equal(trials[1].signal("reach", "arm").data, state[25:].T)
    import h5py

    with h5py.File(out) as f:
        compressions = set()
        f.visititems(lambda _, obj: compressions.add(obj.compression) if isinstance(obj, h5py.Dataset) else None)
    assert "gzip" in compressions
    result = runner.invoke(app, [*args[:-4], "--out", str(tmp_path / "u.h5")])  # no --ep/--object: one-line error
    assert result.exit_code == 1 and "field 'object': no 'object' column: give object" in result.output


def test_import_lerobot_command(tmp_path):
    state = _lerobot_table(tmp_path / "ep.parquet")
    out = tmp_path / "t.h5"
    result = runner.invoke(
        app, ["import", "lerobot", str(tmp_path / "ep.parquet"), "--out", str(out), "--object", "cup"]
    )
    assert result.exit_code == 0, result.output
    trials = read_trialset(out)
    assert trials.eps == ["episode"] and trials[0].signal("episode", "state").sfreq == 10.0
    np.testing.assert_array_equal(trials[0].signal("episode", "state").data, state[:25].T)
    result = runner.invoke(app, ["import", "lerobot", str(tmp_path / "ep.parquet"), "--out", str(tmp_path / "v.h5")])
    assert result.exit_code == 1 and "no 'object' column" in result.output


def test_export_lerobot_command_round_trips(tmp_path):
    from hapticlearn.sim import make_demo_trials

    trials = make_demo_trials(2, 2, random_state=1)
    trials.save(tmp_path / "t.h5")
    result = runner.invoke(app, ["export-lerobot", str(tmp_path / "t.h5"), "--out", str(tmp_path / "t.parquet")])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["import", "lerobot", str(tmp_path / "t.parquet"), "--out", str(tmp_path / "back.h5")])
    assert result.exit_code == 0, result.output
    assert list(read_trialset(tmp_path / "back.h5")) == list(read_trialset(tmp_path / "t.h5"))
    result = runner.invoke(app, ["export-lerobot", str(tmp_path / "t.h5"), "--out", str(tmp_path / "t.parquet")])
    assert result.exit_code == 1 and "exists; pass --overwrite" in result.output
