"""The MNE bridge: one EpochsArray per (EP, rate), SI scaling, NaN padding with true lengths, round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest

mne = pytest.importorskip("mne", reason="the MNE bridge needs mne (the [mne] extra)")

from mne.io.constants import FIFF  # noqa: E402

from hapticlearn import Signal, Trial, TrialSet  # noqa: E402
from hapticlearn.io import from_mne, to_mne  # noqa: E402
from hapticlearn.sim import make_demo_trials  # noqa: E402


def _ragged() -> TrialSet:
    """Two trials of different lengths; the second lacks the gripper; mixed units incl. scaled ones."""
    t0 = Trial(
        {
            "squeeze": {
                "tip": Signal([[1.0, 2.0, 3.0, 4.0]], 100.0, ["PDC"], ["counts"], "biotac"),
                "gripper": Signal([[0.5, 1.5, 2.5, 3.5], [10.0, 20.0, 30.0, 40.0]], 100.0, ["pos", "angle"],
                                  ["mm", "deg"]),
                "pac": Signal(np.arange(8.0)[None], 2200.0, ["PAC"], ["counts"], "biotac"),
            }
        },
        trial_id="a1", object_id="a", meta={"run": 1, "finger": "left"},
    )
    t1 = Trial(
        {"squeeze": {"tip": Signal([[5.0, 6.0]], 100.0, ["PDC"], ["counts"], "biotac"),
                     "pac": Signal(np.arange(5.0)[None], 2200.0, ["PAC"], ["counts"], "biotac")}},
        trial_id="b1", object_id="b", meta={"run": 2, "finger": "right"},
    )
    return TrialSet([t0, t1], provenance={"source": "test"})


def test_one_epochs_per_ep_and_rate_with_layout_units_and_padding():
    ts = _ragged()
    out = ts.to_mne()
    assert list(out) == [("squeeze", 100.0), ("squeeze", 2200.0)]
    epo = out[("squeeze", 100.0)]
    assert isinstance(epo, mne.EpochsArray)
    assert epo.ch_names == ["tip/PDC", "gripper/pos", "gripper/angle"]
    assert epo.info["sfreq"] == 100.0 and set(epo.get_channel_types()) == {"misc"}
    assert [c["unit"] for c in epo.info["chs"]] == [FIFF.FIFF_UNIT_NONE, FIFF.FIFF_UNIT_M, FIFF.FIFF_UNIT_RAD]
    data = epo.get_data()
    assert data.shape == (2, 3, 4)
    np.testing.assert_array_equal(data[0, 0], [1, 2, 3, 4])  # counts: unscaled
    np.testing.assert_allclose(data[0, 1], [0.5e-3, 1.5e-3, 2.5e-3, 3.5e-3], rtol=1e-15)  # mm -> m
    np.testing.assert_allclose(data[0, 2], np.deg2rad([10, 20, 30, 40]), rtol=1e-15)  # deg -> rad
    np.testing.assert_array_equal(data[1, 0], [5, 6, np.nan, np.nan])  # padded with NaN
    assert np.isnan(data[1, 1:]).all()  # trial b1 has no gripper
    assert epo.metadata["trial_id"].tolist() == ["a1", "b1"]
    assert epo.metadata["n_samples/tip"].tolist() == [4, 2]
    assert epo.metadata["n_samples/gripper"].tolist() == [4, -1]
    assert epo.metadata["finger"].tolist() == ["left", "right"]
    assert len(epo["finger == 'left'"]) == 1  # MNE's metadata queries work
    assert out[("squeeze", 2200.0)].get_data().shape == (2, 1, 8)


def test_round_trip_values_names_units_rates_lengths_ids_meta():
    ts = _ragged()
    back = TrialSet.from_mne(ts.to_mne(), provenance=ts.provenance)
    assert back.trial_ids.tolist() == ["a1", "b1"] and back.groups.tolist() == ["a", "b"]
    assert [t.meta for t in back] == [t.meta for t in ts]
    for t, b in zip(ts, back):
        assert b.modalities("squeeze") == t.modalities("squeeze")
        for mod in t.modalities("squeeze"):
            s, r = t.signal("squeeze", mod), b.signal("squeeze", mod)
            assert (r.ch_names, r.units, r.sfreq, r.sensor, r.shape) == (s.ch_names, s.units, s.sfreq, s.sensor,
                                                                        s.shape)
            if set(s.units) <= {"counts"}:
                np.testing.assert_array_equal(r.data, s.data)  # dimensionless: bit for bit
            else:
                np.testing.assert_allclose(r.data, s.data, rtol=1e-15)  # scaled units: one rounding


def test_round_trip_is_exact_on_the_demo_set_and_keeps_labels_given_back():
    ts = make_demo_trials(n_objects=3, n_trials=2, random_state=0)
    back = from_mne(ts.to_mne(), objects=ts.objects, provenance=ts.provenance)
    assert back == ts


def test_selection_and_layout_errors():
    ts = make_demo_trials(n_objects=2, n_trials=1, random_state=0)
    out = to_mne(ts, eps="slide", modalities="biotac0_pac")
    assert list(out) == [("slide", 2200.0)]
    bad = TrialSet([
        Trial({"e": {"m": Signal([[1.0]], 10.0, ["x"])}}, trial_id="t0", object_id="o"),
        Trial({"e": {"m": Signal([[1.0]], 10.0, ["y"])}}, trial_id="t1", object_id="o"),
    ])
    with pytest.raises(ValueError, match="trial 't1', EP 'e', modality 'm': channels \\('y',\\)"):
        bad.to_mne()


def test_foreign_epochs_are_read_as_si():
    info = mne.create_info(["force/Fz", "temp"], 50.0, ch_types="misc")
    with info._unlock():
        info["chs"][0]["unit"] = FIFF.FIFF_UNIT_N
    epochs = mne.EpochsArray(np.arange(12.0).reshape(2, 2, 3), info, verbose=False)
    ts = from_mne(epochs, ep="press")
    assert ts.trial_ids.tolist() == ["epoch0", "epoch1"]
    assert ts[0].signal("press", "force").units == ("N",)
    assert ts[0].signal("press", "mne").ch_names == ("temp",)
    np.testing.assert_array_equal(ts[1].signal("press", "force").data, [[6.0, 7.0, 8.0]])


def test_unit_table_is_si():
    from hapticlearn.io import MNE_UNITS

    assert MNE_UNITS["deg"] == ("FIFF_UNIT_RAD", math.pi / 180)
    assert MNE_UNITS["mm"][1] == 1e-3 and MNE_UNITS["N"][1] == 1.0


@pytest.mark.realdata
def test_real_hold_trials_to_mne(shared_datasets):
    from hapticlearn.datasets import load_pr2_biotac_hold

    ts = load_pr2_biotac_hold(shared_datasets)
    out = ts.to_mne(modalities=["biotac0", "biotac0_pac", "gripper"])
    assert list(out) == [("hold", 100.0), ("hold", 2200.0)]
    epo = out[("hold", 100.0)]
    assert len(epo) == 60 and epo.get_data().shape == (60, 22 + 3, 1001)  # one trial has 1001 frames
    assert (epo.metadata["n_samples/biotac0"] == 1000).sum() == 59
    assert epo.ch_names[0] == "biotac0/PDC"
    back = from_mne(out, objects=ts.objects, multilabels=ts.multilabels)
    for t, b in zip(ts, back):
        assert b.signals["hold"] == {m: t.signal("hold", m) for m in ("biotac0", "biotac0_pac", "gripper")}
    acrylic = back[back.trial_ids == "acrylic_211_01"][0]
    assert acrylic.signal("hold", "biotac0").data[0].sum() == 1196537


def test_trial_order_survives_when_a_trial_lacks_the_first_ep_and_channel_types_per_modality():
    late = Trial({"slide": {"m": Signal([[1.0, 2.0]], 10.0, ["x"])}}, trial_id="first", object_id="o")
    both = Trial({"tap": {"m": Signal([[3.0]], 10.0, ["x"])}, "slide": {"m": Signal([[4.0]], 10.0, ["x"])}},
                 trial_id="second", object_id="o")
    ts = TrialSet([late, both])
    out = ts.to_mne(ch_type={"m": "bio"})
    assert list(out) == [("slide", 10.0), ("tap", 10.0)]
    assert out[("tap", 10.0)].get_channel_types() == ["bio"]
    back = from_mne(out)
    assert back.trial_ids.tolist() == ["first", "second"]
    assert back == ts
