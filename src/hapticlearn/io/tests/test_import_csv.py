"""CSV folder import: end to end, every validation error (file, row, field), the skip report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from hapticlearn import read_trialset
from hapticlearn.io import ImportReport, ImportValidationError, import_csv

PATTERN = r"(?P<object>[a-z]+)_(?P<run>\d+)\.csv"


def write_trial(path: Path, n: int = 20, *, sfreq: float = 100.0, seed: int = 0, **overrides) -> pd.DataFrame:
    """A two-EP recording: time, phase (squeeze then hold), pdc, tac, aperture."""
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame(
        {
            "t": np.arange(n) / sfreq,
            "phase": ["squeeze"] * (n // 2) + ["hold"] * (n - n // 2),
            "pdc": rng.normal(size=n),
            "tac": rng.normal(size=n),
            "aperture": rng.uniform(size=n),
        }
    )
    for key, value in overrides.items():
        frame[key] = value
    frame.to_csv(path, index=False)
    return frame


MAPPING = {
    "pattern": PATTERN,
    "time": "t",
    "ep_column": "phase",
    "modalities": {
        "biotac0": {"columns": ["pdc", "tac"], "sensor": "biotac", "units": ["counts", "counts"]},
        "gripper": {"columns": ["aperture"], "ch_names": ["width"], "units": ["m"]},
    },
    "labels": {
        "file": "labels.csv",
        "object_column": "object",
        "columns": ["material", "hardness"],
        "multilabels": {"adjectives": ["soft", "hard"]},
    },
}


@pytest.fixture
def recordings(tmp_path: Path) -> tuple[Path, dict[str, pd.DataFrame]]:
    folder = tmp_path / "rec"
    folder.mkdir()
    frames = {}
    for k, name in enumerate(["cork_01", "cork_02", "steel_01", "foam_01"]):
        frames[name] = write_trial(folder / f"{name}.csv", seed=k)
    pd.DataFrame(
        {
            "object": ["cork", "steel", "foam"],
            "material": ["cork", "metal", "polymer"],
            "hardness": [2, 9, 1],
            "soft": [1, 0, 1],
            "hard": [0, 1, 0],
        }
    ).to_csv(folder / "labels.csv", index=False)
    return folder, frames


def _import(folder: Path, **kw):
    return import_csv(folder, MAPPING, files="*_*.csv", **kw)


def test_end_to_end_values_labels_and_file(recordings, tmp_path):
    folder, frames = recordings
    trials, report = _import(folder)
    assert isinstance(report, ImportReport) and report.skipped == [] and report.n_files == 4
    assert len(trials) == 4 and trials.n_objects == 3
    assert list(trials.trial_ids) == ["cork_01", "cork_02", "foam_01", "steel_01"]
    assert trials.eps == ["squeeze", "hold"]
    t = trials[0]
    sig = t.signal("hold", "biotac0")
    assert sig.sfreq == 100.0 and sig.ch_names == ("PDC", "TAC") and sig.units == ("counts", "counts")
    assert sig.sensor == "biotac"
    np.testing.assert_array_equal(sig.data, frames["cork_01"][["pdc", "tac"]].to_numpy()[10:].T)
    assert t.signal("squeeze", "gripper").ch_names == ("width",)
    np.testing.assert_array_equal(t.signal("squeeze", "gripper").data[0], frames["cork_01"]["aperture"][:10])
    assert t.meta == {"run": 1, "source": "cork_01.csv"}
    assert trials.objects.loc["steel", "material"] == "metal" and trials.objects.loc["foam", "hardness"] == 1
    y, classes = trials.labels("adjectives")
    assert list(classes) == ["soft", "hard"]
    np.testing.assert_array_equal(y, [[1, 0], [1, 0], [1, 0], [0, 1]])
    out = trials.save(tmp_path / "mine.h5")
    assert read_trialset(out) == trials


def test_yaml_and_json_mapping_files_equal_dict(recordings, tmp_path):
    folder, _ = recordings
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(MAPPING))
    (tmp_path / "map.json").write_text(json.dumps(MAPPING))
    expected, _ = _import(folder)
    for name in ("map.yaml", "map.json"):
        got, _ = import_csv(folder, tmp_path / name, files="*_*.csv")
        assert got == expected


def test_keyword_options_without_mapping_and_constant_ep(tmp_path):
    write_trial(tmp_path / "a.csv", n=8)
    trials, _ = import_csv(
        tmp_path, modalities={"ft": ["pdc", "tac"]}, sfreq=50, ep="tap", object="box", ignore=["t", "phase", "aperture"]
    )
    assert trials.eps == ["tap"] and trials.groups.tolist() == ["box"]
    assert trials[0].signal("tap", "ft").sfreq == 50.0 and trials[0].signal("tap", "ft").n_samples == 8


def test_one_file_per_ep_merged_into_trials(tmp_path):
    for obj in ("cork", "steel"):
        for ep in ("squeeze", "hold"):
            write_trial(tmp_path / f"{obj}-{ep}-3.csv", n=6)
    trials, _ = import_csv(
        tmp_path,
        pattern=r"(?P<object>[a-z]+)-(?P<ep>[a-z]+)-(?P<run>\d+)\.csv",
        modalities={"biotac0": ["pdc"]},
        time="t",
        ignore=["phase", "tac", "aperture"],
    )
    # no (?P<trial>) group: every file is its own trial
    assert len(trials) == 4
    trials, _ = import_csv(
        tmp_path,
        files_table=_files_table(tmp_path),
        modalities={"biotac0": ["pdc"]},
        time="t",
        ignore=["phase", "tac", "aperture"],
    )
    assert len(trials) == 2 and set(trials[0].eps) == {"squeeze", "hold"}
    assert trials[0].meta["source"] == "cork-squeeze-3.csv;cork-hold-3.csv"
    assert trials[0].meta["session"] == 7


def _files_table(folder: Path) -> Path:
    rows = [
        {"file": f"{o}-{e}-3.csv", "trial": f"{o}3", "object": o, "ep": e, "session": 7}
        for o in ("cork", "steel")
        for e in ("squeeze", "hold")
    ]
    path = folder / "files.tab"
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


def test_separated_multilabel_column_and_time_unit(tmp_path):
    write_trial(tmp_path / "cork_1.csv", n=6, t=np.arange(6) * 10.0)
    write_trial(tmp_path / "steel_1.csv", n=6, t=np.arange(6) * 10.0)
    (tmp_path / "lab.txt").write_text("object_id,adjectives\ncork,soft;squishy\nsteel,hard\n")
    trials, _ = import_csv(
        tmp_path,
        pattern=r"(?P<object>[a-z]+)_\d\.csv",
        modalities={"b": ["pdc"]},
        time="t",
        time_unit="ms",
        ep_column="phase",
        ignore=["tac", "aperture"],
        labels=tmp_path / "lab.txt",
        multilabels={"adjectives": {"column": "adjectives", "sep": ";"}},
    )
    assert trials[0].signal("hold", "b").sfreq == 100.0
    table = trials.multilabels["adjectives"]
    assert list(table.columns) == ["hard", "soft", "squishy"]
    assert table.loc["cork"].tolist() == [0, 1, 1] and table.loc["steel"].tolist() == [1, 0, 0]


# -- every validation error names file, row and field ------------------------------------------
def _problem(folder: Path, name: str, frame_kw: dict | None = None, text: str | None = None, **import_kw):
    path = folder / name
    if text is not None:
        path.write_text(text)
    else:
        write_trial(path, **(frame_kw or {}))
    with pytest.raises(ImportValidationError) as info:
        _import(folder, **import_kw)
    return info.value


def _t(n=20, sfreq=100.0):
    return np.arange(n) / sfreq


CASES = {
    "unknown column": ({"extra": 1.0}, None, 1, "extra", "unknown column"),
    "missing channel": (None, "t,phase,pdc,aperture\n0,squeeze,1,2\n", 1, "tac", "missing channel"),
    "non-monotonic": ({"t": np.r_[_t()[:5], _t()[3], _t()[6:]]}, None, 7, "t", "non-monotonic"),
    "irregular": ({"t": np.r_[_t()[:4], _t()[5:], 0.3]}, None, 6, "t", "irregular timestamps"),
    "mixed rates": ({"t": np.r_[_t(5), 0.05 + np.arange(15) / 200]}, None, 7, "t", "mixed sampling rates"),
    "nan run": ({"pdc": np.r_[np.zeros(3), np.nan, np.nan, np.zeros(15)]}, None, 5, "pdc", "run of 2 NaN"),
    "inf": ({"tac": np.r_[np.zeros(13), np.inf, np.zeros(6)]}, None, 15, "tac", "NaN, inf or empty"),
    "junk text": ({"aperture": ["x"] * 20}, None, 2, "aperture", "not a number: 'x'"),
    "empty file": (None, "", None, "", "empty file"),
    "header only": (None, "t,phase,pdc,tac,aperture\n", None, "", "header but no rows"),
    "ragged row": (None, "t,phase,pdc,tac,aperture\n0,squeeze,1,2,3\n0.01,squeeze,1,2\n", 3, "", "4 fields"),
    "duplicate column": (None, "t,t,phase,pdc,tac,aperture\n", 1, "t", "duplicate column"),
    "ep comes back": ({"phase": ["squeeze"] * 5 + ["hold"] * 5 + ["squeeze"] * 10}, None, 12, "phase", "comes back"),
    "empty ep": ({"phase": ["squeeze"] * 10 + [""] * 10}, None, 12, "phase", "empty EP"),
    "single sample": (None, "t,phase,pdc,tac,aperture\n0,tap,1,2,3\n", 2, "t", "one sample"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_validation_error(recordings, case):
    folder, _ = recordings
    frame_kw, text, row, fld, reason = CASES[case]
    err = _problem(folder, "bad_01.csv", frame_kw, text)
    assert Path(err.file).name == "bad_01.csv", err
    assert (err.row, err.field) == (row, fld), err
    assert reason in err.reason, err
    assert str(err).startswith(err.file) and isinstance(err, ValueError)


def test_sfreq_that_disagrees_with_timestamps(recordings):
    folder, _ = recordings
    mapping = {**MAPPING, "modalities": {"biotac0": {"columns": ["pdc", "tac"], "sfreq": 200}}}
    mapping["ignore"] = ["aperture"]
    with pytest.raises(ImportValidationError, match="timestamps say 100 Hz but modality 'biotac0' is declared at 200"):
        import_csv(folder, mapping, files="*_*.csv")


def test_file_name_that_does_not_match_the_pattern(recordings):
    folder, _ = recordings
    err = _problem(folder, "Cork-1_2.csv", {})
    assert err.field == "pattern" and "does not match" in err.reason


def test_labels_for_objects_without_trials(recordings):
    folder, _ = recordings
    with open(folder / "labels.csv", "a") as f:
        f.write("glass,glass,8,0,1\n")
    with pytest.raises(ImportValidationError) as info:
        _import(folder)
    assert (Path(info.value.file).name, info.value.row, info.value.field) == ("labels.csv", 5, "object")
    assert "no trials" in info.value.reason


@pytest.mark.parametrize(
    ("line", "fld", "reason"),
    [("cork,cork,3,1,0", "object", "duplicate object id"), ("glass,glass,8,2,1", "soft", "must be 0 or 1")],
)
def test_bad_label_rows(recordings, line, fld, reason):
    folder, _ = recordings
    with open(folder / "labels.csv", "a") as f:
        f.write(line + "\n")
    with pytest.raises(ImportValidationError) as info:
        _import(folder)
    assert (info.value.row, info.value.field) == (5, fld) and reason in info.value.reason


@pytest.mark.parametrize(
    ("change", "fld"),
    [
        ({"modalities": {}}, "modalities"),
        ({"bogus": 1}, "bogus"),
        ({"time_unit": "hours"}, "time_unit"),
        ({"pattern": "(unclosed"}, "pattern"),
        ({"modalities": {"b": {"columns": ["pdc"], "sfreq": -1}}}, "modalities.b.sfreq"),
        ({"modalities": {"b": {"columns": ["pdc"], "ch_names": ["x", "y"]}}}, "modalities.b.ch_names"),
        ({"modalities": {"a": ["pdc"], "b": ["pdc"]}}, "modalities.b.columns"),
        ({"time": None, "modalities": {"b": ["pdc"]}}, "modalities.b"),
        ({"rtol": 2}, "rtol"),
    ],
)
def test_bad_mappings_raise_even_when_skipping(recordings, change, fld):
    folder, _ = recordings
    mapping = {k: v for k, v in {**MAPPING, **change}.items() if v is not None}
    with pytest.raises(ImportValidationError) as info:
        import_csv(folder, mapping, on_error="skip")
    assert info.value.field == fld and info.value.file == "<mapping>"


def test_broken_mapping_file(tmp_path):
    (tmp_path / "m.yaml").write_text("modalities: [unclosed\n")
    with pytest.raises(ImportValidationError, match="cannot parse the mapping"):
        import_csv(tmp_path, tmp_path / "m.yaml")
    (tmp_path / "m.json").write_text("[1, 2]")
    with pytest.raises(ImportValidationError, match="key: value table"):
        import_csv(tmp_path, tmp_path / "m.json")
    with pytest.raises(ImportValidationError, match="no files found matching"):
        import_csv(tmp_path, MAPPING)


def test_bad_bytes_are_a_validation_error(recordings):
    folder, _ = recordings
    (folder / "bin_01.csv").write_bytes(b"t,phase\n\xff\xfe\x00\x81")
    with pytest.raises(ImportValidationError, match="UTF-8"):
        _import(folder)


def test_on_error_must_be_known(recordings):
    with pytest.raises(ValueError, match="on_error"):
        _import(recordings[0], on_error="ignore")


# -- skipping ----------------------------------------------------------------------------------
def test_skip_imports_good_trials_and_reports_every_bad_one(recordings, tmp_path):
    folder, frames = recordings
    write_trial(folder / "cork_03.csv", pdc=np.r_[np.zeros(3), np.nan, np.zeros(16)])
    write_trial(folder / "steel_02.csv", extra=0.0)
    (folder / "glass_01.csv").write_text("")
    write_trial(folder / "steel_01.csv", t=np.r_[_t()[:12], _t()[11], _t()[13:]])  # steel's only good trial
    with open(folder / "labels.csv", "a") as f:
        f.write("glass,glass,8,0,1\nrubber,rubber,3,1,0\n")

    trials, report = _import(folder, on_error="skip")
    assert list(trials.trial_ids) == ["cork_01", "cork_02", "foam_01"]
    assert report.n_files == 7 and report.n_trials == 3
    assert report.skipped_trials == ["cork_03", "glass_01", "steel_01", "steel_02"]
    frame = report.to_frame()
    assert list(frame.columns) == ["file", "row", "field", "trial_id", "object_id", "reason"]
    by_trial = frame.set_index("trial_id")
    assert by_trial.loc["cork_03", "row"] == 5 and by_trial.loc["cork_03", "field"] == "pdc"
    assert by_trial.loc["steel_02", "field"] == "extra" and "unknown column" in by_trial.loc["steel_02", "reason"]
    assert "empty file" in by_trial.loc["glass_01", "reason"]
    assert "repeated timestamp: 0.11 again (as in row 13)" in by_trial.loc["steel_01", "reason"]
    labels = frame[frame["trial_id"] == ""].set_index("object_id")
    assert sorted(labels.index) == ["glass", "rubber", "steel"]
    assert labels.loc["steel", "row"] == 3 and "all its trials were skipped" in labels.loc["steel", "reason"]
    assert "steel" not in trials.objects.index and "steel" not in trials.multilabels["adjectives"].index

    path = report.to_csv(tmp_path / "skipped.csv")
    again = pd.read_csv(path, keep_default_na=False)
    assert len(again) == len(report) == 7
    assert again["reason"].tolist() == frame["reason"].tolist()
    assert again["row"].replace("", -1).astype(int).tolist() == frame["row"].fillna(-1).astype(int).tolist()
    with pytest.raises(FileExistsError):
        report.to_csv(path)
    report.to_csv(path, overwrite=True)
    assert "trials skipped" in repr(report)


def test_skipping_one_ep_file_skips_its_whole_trial(tmp_path):
    for obj in ("cork", "steel"):
        for ep in ("squeeze", "hold"):
            write_trial(tmp_path / f"{obj}-{ep}-3.csv", n=6)
    write_trial(tmp_path / "steel-hold-3.csv", n=6, pdc=[0, 1, np.inf, 0, 0, 0])
    trials, report = import_csv(
        tmp_path,
        files_table=_files_table(tmp_path),
        modalities={"biotac0": ["pdc"]},
        time="t",
        ignore=["phase", "tac", "aperture"],
        on_error="skip",
    )
    assert list(trials.trial_ids) == ["cork3"]
    frame = report.to_frame()
    assert frame["trial_id"].tolist() == ["steel3", "steel3"]
    assert [Path(f).name for f in frame["file"]] == ["steel-hold-3.csv", "steel-squeeze-3.csv"]
    assert "skipped with trial 'steel3'" in frame["reason"].iloc[1]


# -- strict numbers, timestamp messages, sensor profiles (issues 14 and 18) ---------------------------------
@pytest.mark.parametrize(
    "cell",
    ["1_000", "\u0661\u0662", "\uff11\uff12", "\xa01.5", "1.5\xa0", "\u20071", "\U0001d7cf", "0x10", "1,5", "\t1"],
)
def test_numbers_are_ascii_only(tmp_path, cell):
    folder = tmp_path / "rec"
    folder.mkdir()
    quoted = f'"{cell}"' if "," in cell else cell
    (folder / "a.csv").write_text(f"pdc\n1.0\n{quoted}\n", encoding="utf-8")
    with pytest.raises(ImportValidationError) as info:
        import_csv(folder, modalities={"b": ["pdc"]}, sfreq=10, ep="tap", object="o")
    assert (info.value.row, info.value.field) == (3, "pdc") and info.value.reason == f"not a number: {cell!r}"


def test_accepted_number_forms_are_read_exactly(tmp_path):
    folder = tmp_path / "rec"
    folder.mkdir()
    cells = [" 1.5 ", "7.", ".5", "-2e-3", "+3", "1E+2", "-0.0", "0.1"]
    (folder / "a.csv").write_text("pdc\n" + "\n".join(cells) + "\n", encoding="utf-8")
    trials, _ = import_csv(folder, modalities={"b": ["pdc"]}, sfreq=10, ep="tap", object="o")
    got = trials[0].signal("tap", "b").data[0]
    np.testing.assert_array_equal(got, [1.5, 7.0, 0.5, -0.002, 3.0, 100.0, -0.0, 0.1])
    assert np.signbit(got[6])


def test_timestamp_messages_are_plain_numbers(tmp_path):
    folder = tmp_path / "rec"
    folder.mkdir()
    (folder / "a.csv").write_text("t,pdc\n1342570938.0,1\n1342570938.0,2\n", encoding="utf-8")
    (folder / "b.csv").write_text("t,pdc\n0.04,1\n0.03,2\n", encoding="utf-8")
    _, report = import_csv(folder, modalities={"b": ["pdc"]}, time="t", ep="tap", object="o", on_error="skip")
    reasons = dict(zip(report.to_frame()["trial_id"], report.to_frame()["reason"]))
    assert reasons == {
        "a": "repeated timestamp: 1342570938.0 again (as in row 2); need one per sample",
        "b": "non-monotonic timestamps: 0.03 follows 0.04",
    }


def _biotac_csv(path: Path, names: list[str], n: int = 5) -> np.ndarray:
    data = np.arange(n * len(names), dtype=float).reshape(n, len(names))
    pd.DataFrame(data, columns=names).to_csv(path, index=False)
    return data


def test_sensor_profile_fills_names_units_and_rate(tmp_path):
    folder = tmp_path / "rec"
    folder.mkdir()
    names = ["tdc", "tac", "pdc", *(f"ele{i}" for i in range(1, 20))]  # the order of biotac-slide-20mat
    data = _biotac_csv(folder / "a.csv", names)
    trials, _ = import_csv(folder, modalities={"biotac0": {"columns": names, "sensor": "biotac"}}, ep="t", object="o")
    sig = trials[0].signal("t", "biotac0")
    assert sig.ch_names == ("TDC", "TAC", "PDC", *(f"E{i}" for i in range(1, 20)))
    assert sig.units == ("counts",) * 22 and sig.sfreq == 100.0 and sig.sensor == "biotac"
    np.testing.assert_array_equal(sig.data, data.T)
    # named unlike the profile but exactly 22: the profile's order
    _biotac_csv(folder / "a.csv", [f"c{i}" for i in range(22)])
    trials, _ = import_csv(
        folder,
        modalities={"biotac0": {"columns": [f"c{i}" for i in range(22)], "sensor": "biotac"}},
        ep="t",
        object="o",
    )
    assert trials[0].signal("t", "biotac0").ch_names[:3] == ("PDC", "TDC", "TAC")


@pytest.mark.parametrize(
    ("body", "reason"),
    [
        ({"columns": ["pdc", "force"], "sensor": "biotac"}, "'force' is not a channel of sensor 'biotac'"),
        ({"columns": ["a", "b"], "sensor": "biotac"}, "2 channels where sensor 'biotac' (22 channels: PDC, TDC"),
        ({"columns": ["pdc"], "sensor": "biotac", "stream": "ac"}, "sensor 'biotac' has streams ['dc', 'pac']"),
        ({"columns": ["pdc"], "sensor": "rgb_camera"}, "holds images"),
    ],
)
def test_sensor_profile_mismatches_name_the_mapping_key(tmp_path, body, reason):
    folder = tmp_path / "rec"
    folder.mkdir()
    _biotac_csv(folder / "a.csv", body["columns"])
    with pytest.raises(ImportValidationError) as info:
        import_csv(folder, modalities={"biotac0": body}, ep="t", object="o", sfreq=100)
    assert info.value.field.startswith("modalities.biotac0") and reason in info.value.reason


def test_unknown_sensor_fills_nothing_and_says_so(tmp_path, caplog):
    folder = tmp_path / "rec"
    folder.mkdir()
    _biotac_csv(folder / "a.csv", ["pdc"])
    trials, _ = import_csv(
        folder, modalities={"b": {"columns": ["pdc"], "sensor": "biotak"}}, ep="t", object="o", sfreq=9
    )
    assert trials[0].signal("t", "b").ch_names == ("pdc",) and "'biotak' is not a registered sensor" in caplog.text


def test_files_must_stay_inside_the_folder(tmp_path):
    folder = tmp_path / "rec"
    folder.mkdir()
    _biotac_csv(tmp_path / "outside.csv", ["pdc"])
    _biotac_csv(folder / "a.csv", ["pdc"])
    (folder / "link.csv").symlink_to(tmp_path / "outside.csv")
    kw = {"modalities": {"b": ["pdc"]}, "ep": "t", "object": "o", "sfreq": 10}
    with pytest.raises(ImportValidationError, match="the glob '../\\*.csv' must stay inside the folder"):
        import_csv(folder, files="../*.csv", **kw)
    trials, report = import_csv(folder, on_error="skip", **kw)
    assert list(trials.trial_ids) == ["a"] and "leads outside the folder" in report.skipped[0].reason
    table = folder / "files.csv"
    table.write_text("file,trial\n../outside.csv,x\na.csv,a\n")
    trials, report = import_csv(folder, files_table="files.csv", on_error="skip", **kw)
    assert list(trials.trial_ids) == ["a"] and (report.skipped[0].row, report.skipped[0].field) == (2, "file")
