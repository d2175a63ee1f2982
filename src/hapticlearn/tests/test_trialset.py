"""Container semantics: Signal, Trial and TrialSet (indexing, selection, to_array, labels, pairing)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold, cross_validate
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.features import ChannelStatistics
from hapticlearn.sim import make_demo_trials


def _trial(tid: str, obj: str, n: int = 10, value: float = 0.0, **meta) -> Trial:
    data = np.vstack([np.arange(n, dtype=float) + value, np.full(n, value)])
    return Trial(
        {"squeeze": {"biotac0": Signal(data, 100.0, ["PDC", "TDC"])}},
        trial_id=tid,
        object_id=obj,
        meta=meta,
    )


@pytest.fixture
def small() -> TrialSet:
    trials = [_trial(f"t{i}", f"o{i // 2}", n=10 + i, value=i, session=i % 2) for i in range(6)]
    objects = pd.DataFrame({"category": ["foam", "metal", "foam"]}, index=["o0", "o1", "o2"])
    adjectives = pd.DataFrame({"soft": [1, 0, 1], "cool": [0, 1, 0]}, index=["o0", "o1", "o2"])
    return TrialSet(trials, objects=objects, multilabels={"adjectives": adjectives})


# -- Signal and Trial -------------------------------------------------------------------------
def test_signal_checks_shape_names_and_rate():
    with pytest.raises(ValueError, match="3 channel names"):
        Signal(np.zeros((2, 5)), 100.0, ["a", "b", "c"])
    with pytest.raises(ValueError, match="duplicate channel names"):
        Signal(np.zeros((2, 5)), 100.0, ["a", "a"])
    with pytest.raises(ValueError, match="positive"):
        Signal(np.zeros((1, 5)), 0.0, ["a"])
    with pytest.raises(ValueError, match="2-D"):
        Signal(np.zeros((1, 2, 3)), 10.0, ["a"])
    sig = Signal(np.arange(4.0), 2.0, ["x"])
    assert sig.shape == (1, 4) and sig.duration == 2.0


def test_signal_pick_reorders_channels():
    sig = Signal(np.array([[1.0, 2], [3, 4], [5, 6]]), 10.0, ["a", "b", "c"], units=["N", "m", "s"])
    picked = sig.pick(["c", "a"])
    np.testing.assert_array_equal(picked.data, [[5, 6], [1, 2]])
    assert picked.units == ("s", "N")
    with pytest.raises(KeyError, match="'z'"):
        sig.pick(["z"])


def test_trial_rejects_bad_names_and_meta():
    sig = Signal(np.zeros((1, 3)), 10.0, ["a"])
    with pytest.raises(ValueError, match="EP name"):
        Trial({"sq/ueeze": {"m": sig}}, trial_id="t", object_id="o")
    with pytest.raises(TypeError, match="expected a Signal"):
        Trial({"squeeze": {"m": np.zeros((1, 3))}}, trial_id="t", object_id="o")
    with pytest.raises(TypeError, match="meta 'bad'"):
        Trial({"squeeze": {"m": sig}}, trial_id="t", object_id="o", meta={"bad": [1, 2]})
    with pytest.raises(ValueError, match="reserved"):
        Trial({"squeeze": {"m": sig}}, trial_id="t", object_id="o", meta={"object_id": "x"})
    with pytest.raises(ValueError, match="image 'img'"):
        Trial({}, trial_id="t", object_id="o", images={"img": np.zeros(5)})


def test_trial_signal_lookup_errors_name_the_trial():
    t = _trial("t9", "o")
    with pytest.raises(KeyError, match="t9.*no EP 'hold'"):
        t.signal("hold", "biotac0")
    with pytest.raises(KeyError, match="no modality 'biotac1'"):
        t.signal("squeeze", "biotac1")


# -- TrialSet construction ----------------------------------------------------------------------
def test_duplicate_trial_ids_are_refused():
    with pytest.raises(ValueError, match="duplicate trial ids: \\['t0'\\]"):
        TrialSet([_trial("t0", "a"), _trial("t0", "b")])


def test_labels_for_unknown_objects_are_refused():
    with pytest.raises(ValueError, match="unknown objects.*'ghost'"):
        TrialSet([_trial("t0", "a")], objects=pd.DataFrame({"category": ["x", "y"]}, index=["a", "ghost"]))
    with pytest.raises(ValueError, match="multilabel task 'adj'.*'ghost'"):
        TrialSet([_trial("t0", "a")], multilabels={"adj": pd.DataFrame({"soft": [1]}, index=["ghost"])})
    with pytest.raises(ValueError, match="0 or 1"):
        TrialSet([_trial("t0", "a")], multilabels={"adj": pd.DataFrame({"soft": [2]}, index=["a"])})


def test_objects_without_a_label_row_get_missing_values(small):
    ts = TrialSet(list(small) + [_trial("t9", "o9")], objects=small.objects)
    assert list(ts.objects.index) == ["o0", "o1", "o2", "o9"]
    assert pd.isna(ts.objects.loc["o9", "category"])
    with pytest.raises(ValueError, match="no label for objects \\['o9'\\]"):
        ts.labels("category")


# -- indexing and selection ----------------------------------------------------------------------
def test_len_iteration_and_integer_indexing(small):
    assert len(small) == 6 and small.shape == (6,)
    assert [t.trial_id for t in small] == [f"t{i}" for i in range(6)]
    assert small[2].trial_id == "t2" and small[-1].trial_id == "t5"


def test_array_mask_and_slice_indexing_return_aligned_trialsets(small):
    sub = small[np.array([5, 0])]
    assert list(sub.trial_ids) == ["t5", "t0"]
    assert list(sub.objects.index) == ["o2", "o0"]  # objects follow the trials, in order
    assert list(sub.multilabels["adjectives"].index) == ["o2", "o0"]
    mask = np.array([True, False] * 3)
    assert list(small[mask].trial_ids) == ["t0", "t2", "t4"]
    assert list(small[1:3].trial_ids) == ["t1", "t2"]
    assert list(small[[1, 2]].trial_ids) == ["t1", "t2"]
    assert len(small[np.array([], dtype=int)]) == 0
    with pytest.raises(IndexError, match="boolean mask of shape"):
        small[np.array([True, False])]
    with pytest.raises(IndexError, match="out of range"):
        small[np.array([6])]


def test_query_on_metadata_and_object_columns(small):
    assert list(small["session == 1"].trial_ids) == ["t1", "t3", "t5"]
    foam = small.query("category == 'foam'")
    assert set(foam.groups) == {"o0", "o2"} and len(foam) == 4
    with pytest.raises(ValueError, match="cannot evaluate query"):
        small.query("nonexistent_column > 3")


def test_metadata_table_has_one_row_per_trial(small):
    meta = small.metadata
    assert list(meta.columns) == ["trial_id", "object_id", "session"]
    assert meta["session"].tolist() == [0, 1, 0, 1, 0, 1]
    meta.loc[0, "session"] = 99  # a copy: the TrialSet is unchanged
    assert small.metadata.loc[0, "session"] == 0


def test_split_by_object_and_concatenate_round_trip(small):
    parts = small.split()
    assert list(parts) == ["o0", "o1", "o2"] and all(len(p) == 2 for p in parts.values())
    assert TrialSet.concatenate(list(parts.values())) == small
    by_category = small.split("category")
    assert sorted(by_category) == ["foam", "metal"] and len(by_category["foam"]) == 4


def test_scikit_learn_cross_validate_indexes_a_trialset():
    trials = make_demo_trials(n_objects=10, n_trials=3, random_state=1)
    y, _ = trials.labels("material")
    model = make_pipeline(ChannelStatistics(stats=("mean",)), StandardScaler(), LogisticRegression(max_iter=200))
    result = cross_validate(model, trials, y, groups=trials.groups, cv=GroupKFold(5), return_indices=True)
    assert len(result["test_score"]) == 5
    for train, test in zip(result["indices"]["train"], result["indices"]["test"]):
        assert not set(trials.groups[train]) & set(trials.groups[test])


# -- to_array -----------------------------------------------------------------------------------
def test_to_array_resample_is_linear_interpolation(small):
    X, names = small.to_array(n_timepoints=4, return_names=True)
    assert X.shape == (6, 2, 4)
    assert names == ["squeeze/biotac0/PDC", "squeeze/biotac0/TDC"]
    # trial 2 has PDC = 2 + arange(12); resampled to 4 points spanning 0..11
    np.testing.assert_allclose(X[2, 0], 2 + np.array([0, 11 / 3, 22 / 3, 11]))
    np.testing.assert_allclose(X[2, 1], [2, 2, 2, 2])


def test_to_array_default_lengths_per_rule(small):
    assert small.to_array().shape == (6, 2, 10)  # resample: shortest
    assert small.to_array(align="truncate").shape == (6, 2, 10)
    padded = small.to_array(align="pad", pad_value=-1.0)
    assert padded.shape == (6, 2, 15)  # pad: longest
    np.testing.assert_array_equal(padded[0, 0, 10:], -1.0)
    np.testing.assert_array_equal(padded[5, 0], 5 + np.arange(15))


def test_to_array_truncate_refuses_short_blocks(small):
    with pytest.raises(ValueError, match="'t0'.*10 samples, fewer than n_timepoints=12"):
        small.to_array(align="truncate", n_timepoints=12)
    with pytest.raises(ValueError, match="align must be"):
        small.to_array(align="stretch")


def test_to_array_channel_selection_and_multiple_blocks():
    trials = make_demo_trials(n_objects=2, n_trials=2)
    X, names = trials.to_array(
        eps=["squeeze", "slide"], modalities="biotac0", channels=["PDC", "TAC"], n_timepoints=20, return_names=True
    )
    assert X.shape == (4, 4, 20)
    assert names == ["squeeze/biotac0/PDC", "squeeze/biotac0/TAC", "slide/biotac0/PDC", "slide/biotac0/TAC"]
    pac = trials.to_array(eps="slide", modalities="biotac0_pac", align="truncate", n_timepoints=100)
    np.testing.assert_array_equal(pac[1, 0], trials[1].signal("slide", "biotac0_pac").data[0, :100])
    with pytest.raises(KeyError, match="trials\\[0\\].*no modality 'biotac0_pac'"):
        trials.to_array(eps="squeeze", modalities="biotac0_pac")


def test_to_array_refuses_inconsistent_channels():
    a = _trial("a", "o1")
    b = Trial({"squeeze": {"biotac0": Signal(np.zeros((2, 10)), 100.0, ["TDC", "PDC"])}}, trial_id="b", object_id="o2")
    with pytest.raises(ValueError, match="trial 'b'.*differ from the first trial"):
        TrialSet([a, b]).to_array()
    X = TrialSet([a, b]).to_array(channels=["PDC"])
    assert X.shape == (2, 1, 10)


# -- labels -------------------------------------------------------------------------------------
def test_single_label_task_returns_1d_y_and_stable_classes(small):
    y, classes = small.labels("category")
    assert y.tolist() == ["foam", "foam", "metal", "metal", "foam", "foam"]
    assert classes.tolist() == ["foam", "metal"]
    y_sub, classes_sub = small[[0]].labels("category")
    assert y_sub.tolist() == ["foam"] and classes_sub.tolist() == ["foam"]


def test_multilabel_task_returns_indicator_matrix(small):
    Y, names = small.labels("adjectives")
    assert names.tolist() == ["soft", "cool"]
    np.testing.assert_array_equal(Y, [[1, 0], [1, 0], [0, 1], [0, 1], [1, 0], [1, 0]])
    assert small.tasks == {"category": "single", "adjectives": "multilabel"}


def test_trial_level_metadata_task_and_unknown_task(small):
    y, classes = small.labels("session")
    assert y.tolist() == [0, 1, 0, 1, 0, 1] and classes.tolist() == [0, 1]
    with pytest.raises(KeyError, match="unknown task 'colour'"):
        small.labels("colour")


# -- images -------------------------------------------------------------------------------------
def test_object_images_pair_with_touches_of_the_same_object(small):
    photos = {o: {f"view{v}": np.full((4, 4, 3), v, dtype=np.uint8) for v in range(3)} for o in ("o0", "o1", "o2")}
    ts = TrialSet(small.trials, objects=small.objects, object_images=photos)
    pairs = ts.sample_pairs(2, random_state=0)
    assert len(pairs) == 9
    for row in pairs.itertuples():
        assert all(ts.groups[i] == row.object_id for i in row.trials)
        assert len(set(row.trials)) == 2
    again = ts.sample_pairs(2, random_state=0)
    assert pairs.equals(again)
    assert len(ts.sample_pairs(1, n_pairs=20, random_state=1)) == 20
    with pytest.raises(ValueError, match="fewer than n_touches=3"):
        ts.sample_pairs(3)
    with pytest.raises(ValueError, match="unknown object 'o7'"):
        TrialSet(small.trials, object_images={"o7": {"v": np.zeros((2, 2))}})
    assert ts[[0, 1]].object_images.keys() == {"o0"}


def test_from_arrays_builds_trials_with_rates():
    rng = np.random.default_rng(0)
    ts = TrialSet.from_arrays(
        {"squeeze/biotac0": rng.normal(size=(3, 2, 5)), "squeeze/biotac0_pac": rng.normal(size=(3, 1, 110))},
        sfreq={"squeeze/biotac0": 100.0, "squeeze/biotac0_pac": 2200.0},
        object_ids=["a", "a", "b"],
        ch_names={"squeeze/biotac0": ["PDC", "TDC"]},
    )
    assert len(ts) == 3 and ts.n_objects == 2
    assert ts[0].signal("squeeze", "biotac0_pac").sfreq == 2200.0
    assert ts[2].signal("squeeze", "biotac0").ch_names == ("PDC", "TDC")
    with pytest.raises(ValueError, match="'ep/modality'"):
        TrialSet.from_arrays({"squeeze": np.zeros((1, 1, 2))}, sfreq={"squeeze": 1.0}, object_ids=["a"])


def test_info_summarises_modalities_and_tasks(small):
    info = small.info()
    assert info["n_trials"] == 6 and info["n_objects"] == 3
    assert info["modalities"] == {"biotac0": {"sfreq": 100.0, "n_channels": 2, "eps": ["squeeze"]}}
    assert "6 trials" in repr(small)
