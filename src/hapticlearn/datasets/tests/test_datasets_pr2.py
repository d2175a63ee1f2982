"""pr2-biotac-hold-6obj: counts and raw values from its PROVENANCE."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hapticlearn import TrialSet, read_trialset
from hapticlearn.datasets import load_phac2_penn_features, load_pr2_biotac_hold

pytestmark = pytest.mark.realdata

PR2 = "pr2-biotac-hold-6obj"
ACRYLIC_PAC0 = [1666, 1666, 1666, 1666, 1666, 1667, 1667, 1664, 1664, 1664, 1664,
                1666, 1667, 1668, 1668, 1670, 1671, 1672, 1673, 1679, 1672, 1679]  # fmt: skip
STEEL_PAC0 = [1667, 1667, 1667, 1668, 1669, 1669, 1670, 1669, 1670, 1672, 1670,
              1671, 1672, 1672, 1672, 1673, 1673, 1674, 1676, 1679, 1674, 1679]  # fmt: skip
ACRYLIC_E0 = [3341, 3671, 3677, 3611, 3680, 3527, 3191, 3335, 3266, 3382, 3126,
              3620, 3663, 3545, 3656, 3563, 3565, 3671, 3622]  # fmt: skip


@pytest.fixture(scope="module")
def hold(shared_datasets) -> TrialSet:
    return load_pr2_biotac_hold(shared_datasets)


def _ch(trial, modality, channel):
    sig = trial.signal("hold", modality)
    return sig.data[sig.ch_names.index(channel)]


def test_counts(hold):
    assert isinstance(hold, TrialSet)
    assert len(hold) == 60 and hold.n_objects == 6
    assert sorted(hold.objects.index) == ["101", "110", "114", "211", "410", "702"]
    assert pd.Series(hold.groups).value_counts().eq(10).all()
    assert hold.eps == ["hold"]
    assert hold.modalities() == ["biotac0", "biotac0_pac", "biotac1", "biotac1_pac", "gripper"]
    frames = {t.trial_id: t.signal("hold", "biotac0").n_samples for t in hold}
    assert sum(frames.values()) == 60001
    assert {k for k, v in frames.items() if v != 1000} == {"black_foam_110_08"} and frames["black_foam_110_08"] == 1001
    for t in hold:
        n = frames[t.trial_id]
        for k in (0, 1):
            assert t.signal("hold", f"biotac{k}").shape == (22, n)
            assert t.signal("hold", f"biotac{k}_pac").shape == (1, 22 * n)  # 22 x 1000 PAC samples per finger
        assert t.signal("hold", "gripper").shape == (3, n)


def test_rates_channels_and_metadata(hold):
    t = hold[0]
    assert t.trial_id == "car_sponge_101_01" and t.object_id == "101"
    dc, pac, grip = (t.signal("hold", m) for m in ("biotac0", "biotac0_pac", "gripper"))
    assert (dc.sfreq, pac.sfreq, grip.sfreq) == (100.0, 2200.0, 100.0)
    assert dc.ch_names[:4] == ("PDC", "TDC", "TAC", "E1") and dc.ch_names[-1] == "E19"
    assert pac.ch_names == ("PAC",) and grip.ch_names == ("position", "velocity", "effort")
    assert pac.duration == pytest.approx(10.0)
    meta = hold.metadata.set_index("trial_id")
    assert meta.loc["acrylic_211_01", "run"] == 1
    assert meta.loc["acrylic_211_01", "file"] == "mat/acrylic_211_01_HOLD.mat"
    assert meta.loc["acrylic_211_01", "mat_created"] == "Wed Jan 27 15:26:16 2021"
    assert hold.objects.loc["211", "name"] == "acrylic"
    assert hold.provenance["dataset"] == PR2 and "Chu" in hold.provenance["citation"]


def test_acrylic_211_01_values(hold):
    t = hold["trial_id == 'acrylic_211_01'"][0]
    pdc0, pdc1 = _ch(t, "biotac0", "PDC"), _ch(t, "biotac1", "PDC")
    assert (pdc0[0], pdc0[-1], pdc0.sum()) == (1170, 1195, 1196537)
    assert (pdc1[0], pdc1.sum()) == (1216, 1239629)
    pac = t.signal("hold", "biotac0_pac").data[0]
    assert pac.shape == (22000,)
    assert list(pac[:22]) == ACRYLIC_PAC0  # frame 0's sub-samples, then frame 1's
    assert pac.sum() == 45038456
    electrodes = t.signal("hold", "biotac0").data[3:]
    assert list(electrodes[:, 0]) == ACRYLIC_E0 and electrodes.sum() == 66655505
    assert (_ch(t, "biotac0", "TDC")[0], _ch(t, "biotac0", "TDC").sum()) == (1985, 1972572)
    assert (_ch(t, "biotac0", "TAC")[0], _ch(t, "biotac0", "TAC").sum()) == (2078, 2105334)
    assert (_ch(t, "biotac1", "TDC")[0], _ch(t, "biotac1", "TAC")[0]) == (1975, 2087)
    assert _ch(t, "gripper", "position")[0] == 0.012927679158920714
    assert _ch(t, "gripper", "effort")[0] == -12.504770873816215
    assert _ch(t, "gripper", "velocity")[0] == -0.0018407774506352932 and _ch(t, "gripper", "velocity")[-1] == 0.0


def test_pac_unrolling_is_frame_by_frame(shared_datasets, hold):
    from scipy.io import loadmat

    mat = loadmat(shared_datasets / PR2 / "mat/black_foam_110_08_HOLD.mat")
    t = hold["trial_id == 'black_foam_110_08'"][0]
    np.testing.assert_array_equal(t.signal("hold", "biotac1_pac").data[0], mat["F1pac"].T.reshape(-1))
    assert (_ch(t, "biotac0", "PDC")[0], _ch(t, "biotac0", "PDC")[-1]) == (1039, 1033)


def test_steel_vase_702_01_values(hold):
    t = hold["trial_id == 'steel_vase_702_01'"][0]
    assert list(t.signal("hold", "biotac0_pac").data[0, :22]) == STEEL_PAC0
    assert _ch(t, "biotac1", "PDC")[0] == 1141 and _ch(t, "biotac0", "TDC")[0] == 2031


def test_adjectives_joined_by_object(hold, shared_datasets):
    adjectives = hold.multilabels["adjectives"]
    assert adjectives.shape == (6, 24)
    row = adjectives.loc["211"]
    assert sorted(row[row == 1].index) == ["cool", "hard", "slippery", "smooth", "solid"]
    ref = pd.read_csv(shared_datasets / PR2 / "phac_object_adjectives_24.csv", dtype={"object_id": str})
    ref = ref.set_index("object_id")
    assert sorted(ref.index[ref["has_hold_trials_here"] == 1]) == sorted(adjectives.index)
    np.testing.assert_array_equal(adjectives.to_numpy(), ref.loc[adjectives.index, adjectives.columns].to_numpy())
    y, names = hold.labels("adjectives")
    assert y.shape == (60, 24) and names[0] == "absorbent"


def test_gripper_matches_the_penn_features(hold, shared_datasets):
    """The Penn gripper_min of acrylic_211_01 equals JPos.min() of the raw segment exactly."""
    feats = load_phac2_penn_features(shared_datasets)
    t = hold["trial_id == 'acrylic_211_01'"][0]
    position = _ch(t, "gripper", "position")
    assert position.min() == feats.static.loc["acrylic_211_01", "hold__gripper_min"] == 0.012686070584631219
    assert position.mean() == pytest.approx(feats.static.loc["acrylic_211_01", "hold__gripper_mean"], abs=1e-15)
    assert set(hold.trial_ids) <= set(feats.trial_ids)


def test_save_round_trip(hold, tmp_path):
    path = hold.save(tmp_path / "hold.h5")
    assert read_trialset(path) == hold
    assert read_trialset(path, preload=False).to_array(modalities="biotac0_pac", align="truncate").shape == (
        60,
        1,
        22000,
    )
