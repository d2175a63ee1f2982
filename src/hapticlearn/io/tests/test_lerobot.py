"""LeRobot-style Parquet tables: exact round trips of a TrialSet, LeRobot episode files, vector columns, errors."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.io import ImportValidationError, export_lerobot, import_lerobot, import_table
from hapticlearn.sim import make_demo_trials


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def test_multirate_trialset_round_trips_exactly(tmp_path):
    trials = make_demo_trials(3, 2, random_state=0)  # squeeze: biotac0; slide: biotac0 at 100 Hz + PAC at 2200 Hz
    path = export_lerobot(trials, tmp_path / "t.parquet")
    table = pq.read_table(path)
    n_rows = sum(s.n_samples for t in trials for mods in t.signals.values() for s in mods.values())
    assert table.num_rows == n_rows and "modality" in table.column_names
    assert table.schema.field("observation.biotac0").type == pa.list_(pa.float64())
    back, report = import_lerobot(path)
    assert report.skipped == [] and back.provenance["importer"] == "import_lerobot"
    assert list(back) == list(trials)  # values, channel names, units, sensors, rates, EPs, metadata
    for a, b in zip(back, trials):
        np.testing.assert_array_equal(
            _bits(a.signal("slide", "biotac0_pac").data), _bits(b.signal("slide", "biotac0_pac").data)
        )
    with pytest.raises(FileExistsError):
        export_lerobot(trials, path)


def _single_rate(n_trials: int = 3) -> TrialSet:
    rng = np.random.default_rng(4)
    trials = []
    for k in range(n_trials):
        sig = {
            "ft": Signal(rng.normal(size=(3, 40 + k)), 50.0, ["fx", "fy", "fz"], ["N", "N", "N"]),
            "grip": Signal(np.r_[-0.0, rng.normal(size=39 + k)], 50.0, ["width"], ["m"]),
        }
        trials.append(Trial({"push": sig}, trial_id=f"t{k}", object_id="cup" if k < 2 else "box", meta={"run": k}))
    return TrialSet(trials)


def test_single_rate_trialset_is_one_row_per_frame(tmp_path):
    trials = _single_rate()
    path = export_lerobot(trials, tmp_path / "t.parquet")
    table = pq.read_table(path)
    assert "modality" not in table.column_names and table.num_rows == 40 + 41 + 42
    assert table.column("frame_index").to_pylist()[38:43] == [38, 39, 0, 1, 2]
    assert table.column("observation.ft").to_pylist()[1] == trials[0].signal("push", "ft").data[:, 1].tolist()
    back, _ = import_lerobot(path)
    assert list(back) == list(trials)
    assert np.signbit(back[0].signal("push", "grip").data[0, 0])  # -0.0 kept


def _lerobot_episode(path, n=30, fps=30.0, width=6, extra=None):
    rng = np.random.default_rng(0)
    state = rng.normal(size=(2 * n, width)).astype(np.float32)
    columns = {
        "observation.state": pa.array(list(state), type=pa.list_(pa.float32())),
        "action": pa.array(list(state[:, :2]), type=pa.list_(pa.float32())),
        "timestamp": pa.array(np.tile(np.arange(n) / fps, 2).astype(np.float32)),
        "frame_index": np.tile(np.arange(n), 2),
        "episode_index": np.repeat([0, 1], n),
        "index": np.arange(2 * n),
        "task_index": np.zeros(2 * n, dtype=np.int64),
        **(extra or {}),
    }
    pq.write_table(pa.table(columns), path)
    return state


def test_a_lerobot_episode_file_imports_with_one_object(tmp_path):
    path = tmp_path / "episode_000000.parquet"
    state = _lerobot_episode(path)
    trials, report = import_lerobot(path, object="cup")
    assert list(trials.trial_ids) == ["0", "1"] and trials.eps == ["episode"] and report.skipped == []
    sig = trials[1].signal("episode", "state")
    assert abs(sig.sfreq - 30.0) < 1e-5  # read from float32 timestamps
    assert sig.ch_names == tuple(f"observation.state[{j}]" for j in range(6))
    np.testing.assert_array_equal(sig.data, state[30:].T.astype(np.float64))
    with pytest.raises(ImportValidationError, match="no 'object' column: give object") as info:
        import_lerobot(path)
    assert info.value.field == "object"


def test_a_lerobot_dataset_gives_names_and_rate_from_its_info_json(tmp_path):
    data = tmp_path / "data" / "chunk-000"
    data.mkdir(parents=True)
    (tmp_path / "meta").mkdir()
    names = ["x", "y", "z", "roll", "pitch", "yaw"]
    info = {"fps": 30, "features": {"observation.state": {"dtype": "float32", "shape": [6], "names": {"axes": names}}}}
    (tmp_path / "meta" / "info.json").write_text(json.dumps(info))
    state = _lerobot_episode(data / "episode_000000.parquet")
    trials, _ = import_lerobot(data / "episode_000000.parquet", object="cup", ep="wipe")
    sig = trials[0].signal("wipe", "state")
    assert sig.sfreq == 30.0 and sig.ch_names == tuple(names)
    np.testing.assert_array_equal(sig.data, state[:30].T)
    (tmp_path / "meta" / "info.json").write_text('{"fps": "fast"}')
    with pytest.raises(ImportValidationError, match="field 'fps': expected a number"):
        import_lerobot(data / "episode_000000.parquet", object="cup")


def test_unmapped_columns_are_named_and_vectors_must_be_regular(tmp_path):
    path = tmp_path / "e.parquet"
    _lerobot_episode(path, extra={"camera_id": np.zeros(60)})
    with pytest.raises(ImportValidationError, match="field 'camera_id': unknown column"):
        import_lerobot(path, object="cup")
    trials, _ = import_lerobot(path, object="cup", ignore=["camera_id"])
    assert len(trials) == 2
    ragged = tmp_path / "r.parquet"
    values = [[1.0, 2.0]] * 5 + [[1.0]] + [[1.0, 2.0]] * 4
    pq.write_table(pa.table({"trial": ["a"] * 10, "x": pa.array(values), "time": np.arange(10) / 10.0}), ragged)
    with pytest.raises(ImportValidationError) as info:
        import_table(ragged, modalities={"m": ["x"]}, time="time", ep="e", object="o")
    assert (info.value.row, info.value.field) == (
        5,
        "x",
    ) and "a vector of 1 values where row 0 has 2" in info.value.reason
    text = tmp_path / "s.parquet"
    pq.write_table(pa.table({"trial": ["a"] * 3, "x": pa.array([["a"], ["b"], ["c"]]), "time": [0.0, 0.1, 0.2]}), text)
    with pytest.raises(ImportValidationError, match="field 'x': a column of vectors of string"):
        import_table(text, modalities={"m": ["x"]}, time="time", ep="e", object="o")


def test_vector_columns_take_sensor_profiles_and_check_their_width(tmp_path):
    rng = np.random.default_rng(2)
    dc = rng.integers(0, 4096, size=(20, 22)).astype(np.float64)
    pq.write_table(
        pa.table({"trial": ["a"] * 20, "biotac": pa.array(list(dc)), "wrench": pa.array(list(dc[:, :6]))}),
        tmp_path / "b.parquet",
    )
    trials, _ = import_table(
        tmp_path / "b.parquet",
        modalities={"biotac0": {"columns": ["biotac"], "sensor": "biotac"}},
        ep="hold",
        object="o",
        ignore=["wrench"],
    )
    sig = trials[0].signal("hold", "biotac0")
    assert sig.ch_names[:4] == ("PDC", "TDC", "TAC", "E1") and sig.ch_names[-1] == "E19" and sig.sfreq == 100.0
    assert set(sig.units) == {"counts"}
    np.testing.assert_array_equal(sig.data, dc.T)
    with pytest.raises(
        ImportValidationError, match="6 channels where sensor 'biotac' \\(22 channels: PDC, TDC, TAC, E1, ..., E19\\)"
    ) as info:
        import_table(
            tmp_path / "b.parquet",
            modalities={"biotac0": {"columns": ["wrench"], "sensor": "biotac"}},
            ep="h",
            object="o",
            ignore=["biotac"],
        )
    assert info.value.field == "wrench"


def test_export_refuses_sets_that_are_not_one_table(tmp_path):
    trials = list(_single_rate())
    odd = Trial(
        {
            "push": {
                "ft": Signal(np.zeros((3, 5)), 50.0, ["a", "b", "c"], ["N", "N", "N"]),
                "grip": trials[0].signal("push", "grip"),
            }
        },
        trial_id="odd",
        object_id="cup",
    )
    with pytest.raises(ValueError, match="modality 'ft' differs between trials"):
        export_lerobot(TrialSet([*trials, odd]), tmp_path / "x.parquet")
    assert not (tmp_path / "x.parquet").exists()


def test_a_lerobot_dataset_folder_imports_every_episode_file(tmp_path):
    data = tmp_path / "data" / "chunk-000"
    data.mkdir(parents=True)
    (tmp_path / "meta").mkdir()
    (tmp_path / "meta" / "info.json").write_text(json.dumps({"fps": 30, "features": {}}))
    first = _lerobot_episode(data / "episode_000000.parquet")
    (data / "episode_000001.parquet").write_bytes(b"PAR1 not really")
    (tmp_path / "labels.csv").write_text("object_id,material\ncup,ceramic\n")
    with pytest.raises(ImportValidationError, match="not a readable Parquet file"):
        import_lerobot(tmp_path, object="cup")
    trials, report = import_lerobot(tmp_path, object="cup", on_error="skip", labels="labels.csv")
    assert list(trials.trial_ids) == ["0", "1"] and report.n_files == 2 and report.n_trials == 2
    assert [Path(s.file).name for s in report.skipped] == ["episode_000001.parquet"]
    assert trials.labels("material")[0].tolist() == ["ceramic", "ceramic"]
    assert trials[0].signal("episode", "state").sfreq == 30.0
    np.testing.assert_array_equal(trials[0].signal("episode", "state").data, first[:30].T)
    _lerobot_episode(data / "episode_000001.parquet")  # the same episode indices again
    trials, report = import_lerobot(tmp_path, object="cup", on_error="skip")
    assert len(trials) == 2 and [s.reason for s in report.skipped][0].startswith("trial '0' is also in")


@st.composite
def trialsets(draw) -> TrialSet:
    """1-3 trials with the same EPs and modalities; rates, lengths and values drawn (any finite float)."""
    eps = draw(st.lists(st.sampled_from(["tap", "slide", "hold"]), min_size=1, max_size=2, unique=True))
    layout = {
        ep: draw(st.dictionaries(st.sampled_from(["m0", "m1_pac", "grip"]), st.integers(1, 3), min_size=1, max_size=2))
        for ep in eps
    }
    rates = {m: draw(st.sampled_from([1.0, 50.0, 100.0, 2200.0, 0.5])) for mods in layout.values() for m in mods}
    widths = {m: n for mods in layout.values() for m, n in mods.items()}
    finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
    trials = []
    for k in range(draw(st.integers(1, 3))):
        signals = {}
        for ep, mods in layout.items():
            signals[ep] = {}
            for m in mods:
                n = draw(st.integers(1, 6))
                data = np.array(
                    draw(st.lists(st.lists(finite, min_size=n, max_size=n), min_size=widths[m], max_size=widths[m]))
                )
                signals[ep][m] = Signal(data, rates[m], [f"{m}_c{j}" for j in range(widths[m])], ["u"] * widths[m], "s")
        meta = {"run": k, "speed": draw(finite), "note": draw(st.text(max_size=4))}
        trials.append(Trial(signals, trial_id=f"t{k}", object_id=draw(st.sampled_from(["a", "b"])), meta=meta))
    return TrialSet(trials)


@settings(max_examples=25, deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
@given(trials=trialsets())
def test_any_trialset_round_trips_bit_for_bit(trials):
    with tempfile.TemporaryDirectory() as tmp:
        back, report = import_lerobot(export_lerobot(trials, Path(tmp) / "t.parquet"))
    assert report.skipped == [] and list(back) == list(trials)
    for a, b in zip(back, trials):
        for ep, mods in b.signals.items():
            for m, sig in mods.items():
                np.testing.assert_array_equal(_bits(a.signal(ep, m).data), _bits(sig.data))
