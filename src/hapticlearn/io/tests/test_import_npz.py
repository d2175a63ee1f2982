"""NPZ import: per-trial and stacked archives, timestamps, every validation error, skipping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hapticlearn import read_trialset
from hapticlearn.io import ImportValidationError, import_npz

MODALITIES = {
    "biotac0": {"key": "pdc", "sfreq": 100, "ch_names": ["pdc", "tac"]},
    "biotac0_pac": {"key": "pac", "sfreq": 2200},
}


def make_archives(folder: Path, *, seed: int = 0) -> dict[tuple[str, str], dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    stored = {}
    rows = []
    for k, (trial, obj) in enumerate([("t0", "cork"), ("t1", "cork"), ("t2", "steel")]):
        for ep in ("squeeze", "hold"):
            arrays = {"pdc": rng.normal(size=(2, 10)), "pac": rng.normal(size=220)}
            np.savez(folder / f"{trial}_{ep}.npz", **arrays)
            stored[(trial, ep)] = arrays
            rows.append({"file": f"{trial}_{ep}.npz", "trial": trial, "object": obj, "ep": ep, "run": k})
    pd.DataFrame(rows).to_csv(folder / "meta.csv", index=False)
    pd.DataFrame({"object_id": ["cork", "steel"], "material": ["cork", "metal"]}).to_csv(
        folder / "labels.csv", index=False
    )
    return stored


def test_per_trial_archives_end_to_end(tmp_path):
    stored = make_archives(tmp_path)
    trials, report = import_npz(tmp_path / "meta.csv", modalities=MODALITIES, labels=tmp_path / "labels.csv")
    assert report.n_files == 6 and report.skipped == []
    assert list(trials.trial_ids) == ["t0", "t1", "t2"] and trials.eps == ["squeeze", "hold"]
    for t in trials:
        for ep in ("squeeze", "hold"):
            np.testing.assert_array_equal(t.signal(ep, "biotac0").data, stored[(t.trial_id, ep)]["pdc"])
            np.testing.assert_array_equal(t.signal(ep, "biotac0_pac").data[0], stored[(t.trial_id, ep)]["pac"])
    assert trials[0].signal("hold", "biotac0").ch_names == ("pdc", "tac")
    assert trials[0].signal("hold", "biotac0_pac").sfreq == 2200.0
    assert trials.metadata["run"].tolist() == [0, 1, 2]
    assert trials.labels("material")[0].tolist() == ["cork", "cork", "metal"]
    assert read_trialset(trials.save(tmp_path / "out.h5")) == trials


def test_stacked_archive_with_timestamps_and_samples_first(tmp_path):
    rng = np.random.default_rng(1)
    data = rng.normal(size=(4, 25, 3))  # (n_rows, n_samples, n_channels)
    time = np.tile(np.arange(25) / 50.0, (4, 1))
    np.savez(tmp_path / "all.npz", ft=data, ft_time=time, notes=np.zeros(1))
    pd.DataFrame(
        {"file": ["all.npz"] * 4, "idx": [0, 1, 2, 3], "trial": ["a", "b", "c", "d"], "object": list("xxyy")}
    ).to_csv(tmp_path / "m.csv", index=False)
    trials, report = import_npz(
        tmp_path / "m.csv",
        {"modalities": {"ft": {"time": "ft_time", "samples_first": True}}, "ep": "press", "ignore": ["notes"]},
        index_column="idx",
    )
    assert report.n_files == 1 and len(trials) == 4
    sig = trials[2].signal("press", "ft")
    assert sig.sfreq == 50.0 and sig.ch_names == ("ch0", "ch1", "ch2")
    np.testing.assert_array_equal(sig.data, data[2].T)


def _meta(folder: Path, rows: list[dict]) -> Path:
    path = folder / "meta.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


ROW = {"file": "x.npz", "trial": "t", "object": "o", "ep": "tap"}


@pytest.mark.parametrize(
    ("arrays", "row", "fld", "reason"),
    [
        ({"pac": np.zeros(5)}, None, "pdc", "missing channel"),
        ({"pdc": np.zeros((2, 5)), "pac": np.zeros(5), "junk": np.zeros(2)}, None, "junk", "unknown column"),
        ({"pdc": np.r_[np.zeros(4), np.nan, np.nan].reshape(2, 3), "pac": np.zeros(5)}, 1, "pdc[1]", "run of 2"),
        ({"pdc": np.zeros((2, 0)), "pac": np.zeros(5)}, None, "pdc", "empty"),
        ({"pdc": np.zeros((3, 5)), "pac": np.zeros(5)}, None, "pdc", "3 channels in the array but 2 ch_names"),
        ({"pdc": np.array([["a", "b"], ["c", "d"]]), "pac": np.zeros(5)}, None, "pdc", "holds no numbers"),
        ({"pdc": np.zeros((1, 2, 5)), "pac": np.zeros(5)}, None, "pdc", "expected 2-D"),
    ],
)
def test_array_problems(tmp_path, arrays, row, fld, reason):
    np.savez(tmp_path / "x.npz", **arrays)
    with pytest.raises(ImportValidationError) as info:
        import_npz(_meta(tmp_path, [ROW]), modalities=MODALITIES)
    err = info.value
    assert (Path(err.file).name, err.row, err.field) == ("x.npz", row, fld), err
    assert reason in err.reason, err


def test_timestamp_problems(tmp_path):
    t = np.array([0.0, 0.01, 0.02, 0.015, 0.04])
    np.savez(tmp_path / "x.npz", pdc=np.zeros((2, 5)), pdc_t=t)
    mods = {"biotac0": {"key": "pdc", "time": "pdc_t"}}
    with pytest.raises(ImportValidationError) as info:
        import_npz(_meta(tmp_path, [ROW]), modalities=mods)
    assert (info.value.row, info.value.field) == (3, "pdc_t") and "non-monotonic" in info.value.reason
    np.savez(tmp_path / "x.npz", pdc=np.zeros((2, 5)), pdc_t=np.arange(4.0))
    with pytest.raises(ImportValidationError, match="4 timestamps for 5 samples"):
        import_npz(_meta(tmp_path, [ROW]), modalities=mods)


def test_file_level_problems(tmp_path):
    (tmp_path / "x.npz").write_bytes(b"not a zip at all")
    with pytest.raises(ImportValidationError, match="not a readable .npz"):
        import_npz(_meta(tmp_path, [ROW]), modalities=MODALITIES)
    with open(tmp_path / "x.npz", "wb") as f:
        np.save(f, np.zeros(3))
    with pytest.raises(ImportValidationError, match="not an .npz archive"):
        import_npz(_meta(tmp_path, [ROW]), modalities=MODALITIES)
    np.savez(tmp_path / "x.npz", pdc=np.array([{"a": 1}], dtype=object), pac=np.zeros(3))
    with pytest.raises(ImportValidationError, match="cannot read this array"):
        import_npz(_meta(tmp_path, [ROW]), modalities=MODALITIES)
    with pytest.raises(ImportValidationError) as info:
        import_npz(_meta(tmp_path, [{**ROW, "file": "missing.npz"}]), modalities=MODALITIES)
    assert (Path(info.value.file).name, info.value.row, info.value.field) == ("meta.csv", 2, "file")
    np.savez(tmp_path / "x.npz", pdc=np.zeros((1, 2, 5)), pac=np.zeros((1, 5)))
    with pytest.raises(ImportValidationError, match="index 3 out of range"):
        import_npz(_meta(tmp_path, [{**ROW, "i": 3}]), modalities=MODALITIES, index_column="i")
    (tmp_path / "empty.csv").write_text("file,trial,object,ep\n")
    with pytest.raises(ImportValidationError, match="empty metadata"):
        import_npz(tmp_path / "empty.csv", modalities=MODALITIES)
    with pytest.raises(ImportValidationError, match="no sampling rate"):
        import_npz(tmp_path / "empty.csv", modalities={"a": "pdc"})


def test_trials_that_disagree_or_repeat_an_ep(tmp_path):
    np.savez(tmp_path / "x.npz", pdc=np.zeros((2, 5)), pac=np.zeros(5))
    with pytest.raises(ImportValidationError, match="has EP 'tap' twice"):
        import_npz(_meta(tmp_path, [ROW, ROW]), modalities=MODALITIES)
    with pytest.raises(ImportValidationError, match="is of object 'o'"):
        import_npz(_meta(tmp_path, [ROW, {**ROW, "object": "p", "ep": "hold"}]), modalities=MODALITIES)


def test_skip_keeps_good_trials_and_reports(tmp_path):
    make_archives(tmp_path)
    np.savez(tmp_path / "t1_hold.npz", pdc=np.full((2, 10), np.inf), pac=np.zeros(220))
    trials, report = import_npz(
        tmp_path / "meta.csv", modalities=MODALITIES, labels=tmp_path / "labels.csv", on_error="skip"
    )
    assert list(trials.trial_ids) == ["t0", "t2"]
    frame = report.to_frame()
    assert frame["trial_id"].tolist() == ["t1", "t1"]
    assert Path(frame["file"][0]).name == "t1_hold.npz" and frame["field"][0] == "pdc[0]"
    assert frame["row"].tolist() == [0, 4]  # sample 0 of the archive; line 4 of meta.csv
    assert "skipped with trial 't1'" in frame["reason"][1]


# -- hostile archives (issue 14): bounded headers, declared sizes, paths inside the folder --------------------
def _npy_bytes(header: bytes, body: bytes = b"") -> bytes:
    """A version 1.0 ``.npy`` member with a hand-written header (padded as NumPy pads it)."""
    pad = 64 - (10 + len(header) + 1) % 64
    header = header + b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header + body


def _zip(path: Path, members: dict[str, bytes]) -> None:
    import zipfile

    with zipfile.ZipFile(path, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)


@pytest.mark.parametrize(
    ("member", "reason"),
    [
        (_npy_bytes(b"{'descr': '<f8', 'fortran_order': False, 'shape': (8796093022208,), }"), "bytes), over the"),
        (
            _npy_bytes(b"{'descr': '<f8', 'fortran_order': False, 'shape': (2, 10), }", b"\0" * 8),
            "but the array holds 8",
        ),
        (_npy_bytes(b"{'descr': '<f8', 'fortran_order': False, 'shape': (2, 10"), "not a readable .npy array"),
        (_npy_bytes(b"{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", b"\0" * 8), "Python objects"),
        (b"\x93NUMPY\x09\x00junk", "not a readable .npy array"),
    ],
    ids=["2**43 elements", "short body", "corrupt header", "pickled objects", "unknown version"],
)
def test_hostile_npy_members_are_documented_errors(tmp_path, member, reason):
    _zip(
        tmp_path / "a.npz",
        {
            "pdc.npy": member,
            "pac.npy": _npy_bytes(b"{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }", b"\0" * 24),
        },
    )
    pd.DataFrame({"file": ["a.npz"], "trial": ["t"], "object": ["o"], "ep": ["tap"]}).to_csv(
        tmp_path / "m.csv", index=False
    )
    with pytest.raises(ImportValidationError) as info:
        import_npz(tmp_path / "m.csv", modalities=MODALITIES)
    assert (info.value.file, info.value.field) == (str(tmp_path / "a.npz"), "pdc") and reason in info.value.reason


def test_metadata_paths_must_stay_inside_the_folder(tmp_path):
    make_archives(tmp_path)
    inner = tmp_path / "inner"
    inner.mkdir()
    meta = pd.read_csv(tmp_path / "meta.csv")
    meta["file"] = "../" + meta["file"]
    meta.to_csv(inner / "meta.csv", index=False)
    with pytest.raises(ImportValidationError, match=r"'\.\./t0_squeeze\.npz' leads outside the folder") as info:
        import_npz(inner / "meta.csv", modalities=MODALITIES)
    assert (info.value.row, info.value.field) == (2, "file")
    trials, report = import_npz(inner / "meta.csv", modalities=MODALITIES, on_error="skip")
    assert len(trials) == 0 and report.skipped_trials == ["t0", "t1", "t2"]
    assert sum("leads outside" in s.reason for s in report.skipped) == 6 == len(report.skipped)


def test_sensor_biotac_gives_what_the_feature_step_needs(tmp_path):
    """Issue 18: raw 22-channel BioTac arrays named only by ``sensor: biotac`` go straight into PHAC features."""
    from hapticlearn.features import PHACStaticFeatures

    rng = np.random.default_rng(0)
    rows = []
    for i in range(4):
        dc = rng.integers(1000, 3000, size=(22, 300)).astype(float)
        np.savez(tmp_path / f"r{i}.npz", dc=dc, pac=rng.normal(2000, 20, size=300 * 22))
        rows.append({"file": f"r{i}.npz", "trial": f"r{i}", "object": "sponge" if i < 2 else "cork", "ep": "squeeze"})
    pd.DataFrame(rows).to_csv(tmp_path / "meta.csv", index=False)
    modalities = {"biotac0": {"key": "dc", "sensor": "biotac"}, "biotac0_pac": {"key": "pac", "sensor": "biotac"}}
    trials, _ = import_npz(tmp_path / "meta.csv", modalities=modalities)
    dc, pac = trials[0].signal("squeeze", "biotac0"), trials[0].signal("squeeze", "biotac0_pac")
    assert dc.ch_names == ("PDC", "TDC", "TAC", *(f"E{i}" for i in range(1, 20))) and dc.sfreq == 100.0
    assert pac.ch_names == ("PAC",) and pac.sfreq == 2200.0 and pac.units == ("counts",)
    with pytest.warns(RuntimeWarning, match="TDC time constant"):  # random temperatures have no time constant
        features = PHACStaticFeatures(gripper=None).fit_transform(trials)
    assert features.shape == (4, 34)
