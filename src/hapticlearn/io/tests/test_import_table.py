"""Long-format table import (CSV and Parquet): end to end, multi-rate tables, validation, skipping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hapticlearn.io import ImportValidationError, import_table


def long_table(seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for k, trial in enumerate(["a", "b", "c"]):
        for ep in ("tap", "hold"):
            for i in range(6):
                rows.append(
                    {
                        "trial": trial,
                        "object": "cork" if k < 2 else "steel",
                        "ep": ep,
                        "time": i / 50,
                        "session": k + 1,
                        "fx": rng.normal(),
                        "fz": rng.normal(),
                    }
                )
    return pd.DataFrame(rows)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_end_to_end(tmp_path, suffix):
    frame = long_table()
    path = tmp_path / f"long{suffix}"
    if suffix == ".csv":
        frame.to_csv(path, index=False)
    else:
        frame.set_axis(np.arange(len(frame)) * 2).to_parquet(path)  # a stored pandas index is not a column
    trials, report = import_table(
        path, modalities={"ft": {"columns": ["fx", "fz"], "units": ["N", "N"]}}, time="time", meta_columns=["session"]
    )
    assert report.n_files == 1 and report.skipped == []
    assert list(trials.trial_ids) == ["a", "b", "c"] and trials.groups.tolist() == ["cork", "cork", "steel"]
    assert trials.metadata["session"].tolist() == [1, 2, 3]
    for t in trials:
        for ep in ("tap", "hold"):
            sel = frame[(frame.trial == t.trial_id) & (frame.ep == ep)]
            sig = t.signal(ep, "ft")
            assert sig.sfreq == 50.0 and sig.units == ("N", "N")
            np.testing.assert_array_equal(sig.data, sel[["fx", "fz"]].to_numpy().T)


def test_modality_column_keeps_each_rate(tmp_path):
    rows = [{"trial": "a", "object": "o", "ep": "tap", "mod": "slow", "t": i / 10, "x": i, "y": None} for i in range(4)]
    rows += [
        {"trial": "a", "object": "o", "ep": "tap", "mod": "fast", "t": i / 100, "x": None, "y": -i} for i in range(9)
    ]
    pd.DataFrame(rows).to_parquet(tmp_path / "mixed.parquet")
    trials, _ = import_table(
        tmp_path / "mixed.parquet", modalities={"slow": ["x"], "fast": ["y"]}, time="t", modality_column="mod"
    )
    t = trials[0]
    assert t.signal("tap", "slow").sfreq == 10.0 and t.signal("tap", "slow").n_samples == 4
    assert t.signal("tap", "fast").sfreq == 100.0
    np.testing.assert_array_equal(t.signal("tap", "fast").data[0], -np.arange(9.0))
    assert t.modalities("tap") == ["slow", "fast"]  # mapping order
    rows[0]["y"] = 3.0
    pd.DataFrame(rows).to_parquet(tmp_path / "mixed.parquet")
    with pytest.raises(ImportValidationError) as info:
        import_table(
            tmp_path / "mixed.parquet", modalities={"slow": ["x"], "fast": ["y"]}, time="t", modality_column="mod"
        )
    assert (info.value.row, info.value.field) == (0, "y") and "another modality" in info.value.reason


@pytest.mark.parametrize(
    ("change", "row", "fld", "reason"),
    [
        (lambda f: f.assign(extra=1), 1, "extra", "unknown column"),
        (lambda f: f.drop(columns="fz"), 1, "fz", "missing channel"),
        (lambda f: f.assign(object=["cork"] * 35 + ["glass"]), 37, "object", "one non-empty object"),
        (lambda f: f.assign(session=[1] * 35 + [9]), 37, "session", "constant within trial"),
        (lambda f: f.assign(fx=[0.0] * 20 + [np.nan] * 3 + [0.0] * 13), 22, "fx", "run of 3"),
        (lambda f: f.assign(trial=["a"] * 35 + [""]), 37, "trial", "empty trial id"),
        (lambda f: f.assign(time=np.r_[np.zeros(6), np.arange(30) / 50]), 3, "time", "repeated timestamp"),
        (lambda f: f.iloc[:0], None, "", "empty table"),
    ],
)
def test_validation_errors(tmp_path, change, row, fld, reason):
    change(long_table()).to_csv(tmp_path / "long.csv", index=False)
    with pytest.raises(ImportValidationError) as info:
        import_table(tmp_path / "long.csv", modalities={"ft": ["fx", "fz"]}, time="time", meta_columns=["session"])
    err = info.value
    assert (Path(err.file).name, err.row, err.field) == ("long.csv", row, fld), err
    assert reason in err.reason, err


def test_broken_parquet(tmp_path):
    (tmp_path / "x.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(ImportValidationError, match="not a readable Parquet"):
        import_table(tmp_path / "x.parquet", modalities={"ft": ["fx"]}, sfreq=10)


def test_skip_reports_bad_trials_and_labels(tmp_path):
    frame = long_table()
    frame["fz"] = frame["fz"].astype(object)
    frame.loc[frame.trial == "c", "fz"] = "oops"
    frame.to_csv(tmp_path / "long.csv", index=False)
    (tmp_path / "labels.csv").write_text("object_id,hardness\ncork,2\nsteel,9\n")
    trials, report = import_table(
        tmp_path / "long.csv",
        modalities={"ft": ["fx", "fz"]},
        time="time",
        ignore=["session"],
        labels=tmp_path / "labels.csv",
        on_error="skip",
    )
    assert list(trials.trial_ids) == ["a", "b"] and trials.objects["hardness"].tolist() == [2]
    frame = report.to_frame()
    assert frame[["trial_id", "row", "field"]].values.tolist() == [["c", 26, "fz"], ["", 3, "object_id"]]
    assert "not a number: 'oops'" in frame["reason"][0] and "all its trials were skipped" in frame["reason"][1]
