"""The walking skeleton's stages: sensor registry, per-channel statistics, object-held-out split, records."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.base import clone

from hapticlearn.evaluation import ObjectOverlapError, check_object_disjoint, object_train_test_split
from hapticlearn.features import ChannelStatistics
from hapticlearn.sensors import SensorSpec, StreamSpec, get_sensor, list_sensors, register_sensor
from hapticlearn.sim import make_demo_trials
from hapticlearn.utils import progress, run_record, write_json


# -- sensors --------------------------------------------------------------------------------------
def test_builtin_sensors_match_the_papers():
    assert {"biotac", "numatac", "nico_hand", "icub_hand", "optical_tactile", "rgb_camera", "kinematics"} <= set(
        list_sensors()
    )
    biotac = get_sensor("biotac")
    dc, pac = biotac.stream("dc"), biotac.stream("pac")
    assert dc.sfreq == 100.0 and pac.sfreq == 2200.0
    assert dc.ch_names[:3] == ("PDC", "TDC", "TAC") and dc.ch_names[3:] == tuple(f"E{i}" for i in range(1, 20))
    assert pac.sfreq / dc.sfreq == 22  # 22 PAC sub-samples per 100 Hz frame


def test_register_sensor_refuses_duplicates_and_bad_specs():
    spec = SensorSpec("my_skin", "a test skin", {"main": StreamSpec(("t0", "t1"), ("kPa", "kPa"), 50.0)})
    register_sensor(spec, overwrite=True)
    assert get_sensor("my_skin").stream().ch_names == ("t0", "t1")
    with pytest.raises(ValueError, match="already registered"):
        register_sensor(spec)
    with pytest.raises(ValueError, match="one unit per channel"):
        StreamSpec(("a", "b"), ("N",), 10.0)
    with pytest.raises(KeyError, match="unknown sensor 'nope'"):
        get_sensor("nope")
    with pytest.raises(KeyError, match="has no stream 'x'"):
        spec.stream("x")


# -- ChannelStatistics ------------------------------------------------------------------------------
def test_channel_statistics_golden_values_on_an_array():
    X = np.array([[[0.0, 1.0, 4.0], [2.0, 2.0, 2.0]]])  # 1 case, 2 channels, 3 samples
    stats = ChannelStatistics(stats=("mean", "min", "max", "range", "slope", "rms_diff")).fit(X)
    out = stats.transform(X)
    np.testing.assert_allclose(out[0, :6], [5 / 3, 0, 4, 4, 2, np.sqrt((1 + 9) / 2)])
    np.testing.assert_allclose(out[0, 6:], [2, 2, 2, 0, 0, 0])
    assert stats.get_feature_names_out()[:2].tolist() == ["ch0__mean", "ch0__min"]


def test_channel_statistics_on_a_trialset_is_named_and_offset_equivariant():
    trials = make_demo_trials(n_objects=2, n_trials=2)
    stats = ChannelStatistics(stats=("mean", "std")).fit(trials)
    names = stats.get_feature_names_out()
    assert names[0] == "squeeze__biotac0__PDC__mean" and len(names) == stats.transform(trials).shape[1]
    assert "slide__biotac0_pac__PAC__std" in names.tolist()
    shifted = [t.signal("squeeze", "biotac0").data + 100 for t in trials]
    base = [t.signal("squeeze", "biotac0").data for t in trials]
    X_a, X_b = np.stack(base), np.stack(shifted)
    arr = ChannelStatistics(stats=("mean", "std")).fit(X_a)
    np.testing.assert_allclose(arr.transform(X_b)[:, 0::2] - arr.transform(X_a)[:, 0::2], 100)
    np.testing.assert_allclose(arr.transform(X_b)[:, 1::2], arr.transform(X_a)[:, 1::2])
    assert clone(stats).get_params() == stats.get_params()


def test_channel_statistics_refuses_bad_input():
    with pytest.raises(ValueError, match="unknown statistics \\['median'\\]"):
        ChannelStatistics(stats=("median",)).fit(np.zeros((1, 1, 3)))
    with pytest.raises(ValueError, match="NaN"):
        ChannelStatistics().fit(np.full((1, 1, 3), np.nan))
    with pytest.raises(ValueError, match="n_cases, n_channels, n_timepoints"):
        ChannelStatistics().fit(np.zeros((2, 3)))
    fitted = ChannelStatistics().fit(np.zeros((1, 2, 3)))
    with pytest.raises(ValueError, match="fitted with 2"):
        fitted.transform(np.zeros((1, 3, 3)))


# -- splits -----------------------------------------------------------------------------------------
def test_object_split_holds_out_whole_objects_and_is_seeded():
    groups = np.repeat([f"o{i}" for i in range(12)], 3)
    y = np.repeat(["a", "b", "c"] * 4, 3)
    train, test = object_train_test_split(groups, test_size=0.25, stratify=y, random_state=0)
    assert not set(groups[train]) & set(groups[test])
    assert set(y[test]) == {"a", "b", "c"} and len(set(groups[test])) == 3
    assert len(train) + len(test) == len(groups)
    again = object_train_test_split(groups, test_size=0.25, stratify=y, random_state=0)
    np.testing.assert_array_equal(test, again[1])
    _, plain_test = object_train_test_split(groups, test_size=0.5, random_state=1)
    assert len(set(groups[plain_test])) == 6


def test_split_guard_and_errors():
    with pytest.raises(ObjectOverlapError, match="1 object\\(s\\) straddle train and test: \\['b'\\]"):
        check_object_disjoint(["a", "b"], ["b", "c"])
    check_object_disjoint(["a"], ["b"])
    with pytest.raises(ValueError, match="at least 2 objects"):
        object_train_test_split(["a", "a"])
    with pytest.raises(ValueError, match="different labels"):
        object_train_test_split(["a", "a", "b"], stratify=[0, 1, 0])


# -- records and progress -----------------------------------------------------------------------------
def test_write_json_is_atomic_and_refuses_overwrite(tmp_path):
    record = run_record({"seed": np.int64(3), "arr": np.arange(2)}, seed=3)
    path = write_json(tmp_path / "r.json", record)
    data = json.loads(path.read_text())
    assert data["config"] == {"seed": 3, "arr": [0, 1]} and data["versions"]["core"]["numpy"]
    with pytest.raises(FileExistsError):
        write_json(path, {})
    write_json(path, {"a": float("nan")}, overwrite=True)
    assert json.loads(path.read_text()) == {"a": None}
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_progress_yields_everything_silently_or_not(capsys):
    assert list(progress(range(5), desc="x", verbose=False)) == list(range(5))
    assert list(progress(iter(range(3)), desc="y", verbose=True)) == [0, 1, 2]
