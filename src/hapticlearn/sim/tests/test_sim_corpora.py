"""Corpus structure and conventions, determinism by seed, labels, learnability, the file round trip."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from hapticlearn import read_trialset
from hapticlearn.evaluation import object_train_test_split
from hapticlearn.features import ChannelStatistics
from hapticlearn.sim import PHAC2_ADJECTIVES, VHAC_MATERIALS, make_objects, rate_adjectives, simulate

LABEL_COLUMNS = [
    "name",
    "category",
    "material",
    "hardness",
    "thermal_conductivity",
    "roughness",
    "texture",
    "colour",
    "shape",
]
PHYSICAL = [
    "stiffness",
    "thickness_mm",
    "effusivity",
    "roughness_um",
    "texture_wavelength_mm",
    "friction_static",
    "friction_kinetic",
    "stickiness",
    "diameter_mm",
]


def test_phac_layout(phac_tiny):
    assert len(phac_tiny) == 16 * 3 and phac_tiny.n_objects == 16
    assert phac_tiny.eps == ["tap", "squeeze", "hold", "slow_slide", "fast_slide"]
    trial = phac_tiny[0]
    for ep in phac_tiny.eps:
        assert set(trial.modalities(ep)) == {"biotac0", "biotac1", "biotac0_pac", "biotac1_pac", "gripper"}
        dc, pac = trial.signal(ep, "biotac0"), trial.signal(ep, "biotac0_pac")
        assert dc.ch_names[:3] == ("PDC", "TDC", "TAC") and dc.ch_names[3:] == tuple(f"E{i}" for i in range(1, 20))
        assert dc.sfreq == 100 and pac.sfreq == 2200 and pac.n_samples == 22 * dc.n_samples
        assert trial.signal(ep, "gripper").ch_names == ("aperture", "z")
        # raw counts: integers inside a 12-bit converter's range, with offsets (not zeroed)
        for sig in (dc, pac):
            assert np.array_equal(sig.data, np.rint(sig.data)) and sig.data.min() >= 0 and sig.data.max() <= 4095
        assert 500 < dc.data[0, :10].mean() < 1300 and 1500 < pac.data.mean() < 2300
    assert set(LABEL_COLUMNS + PHYSICAL) <= set(phac_tiny.objects.columns)
    objects = phac_tiny.objects
    assert objects["hardness"].between(1, 6).all() and objects["roughness"].between(1, 4).all()
    assert objects["thermal_conductivity"].between(1, 6).all() and objects["texture"].between(1, 3).all()
    assert list(phac_tiny.multilabels["adjectives"].columns) == list(PHAC2_ADJECTIVES)
    views = phac_tiny.object_images[objects.index[0]]
    assert list(views) == [f"az{a:03d}" for a in range(0, 360, 45)]
    assert all(v.shape == (64, 64, 3) and v.dtype == np.uint8 for v in views.values())


def test_other_presets_layout(vhac_tiny, nico_tiny, vt_tiny):
    assert vhac_tiny.eps == ["grasp"]
    assert vhac_tiny.modalities() == ["numatac0", "numatac0_pac", "numatac1", "numatac1_pac"]
    sig = vhac_tiny[0].signal("grasp", "numatac0_pac")
    assert sig.sfreq == 2200 and vhac_tiny[0].signal("grasp", "numatac0").sfreq == 100
    assert len(next(iter(vhac_tiny.object_images.values()))) == 20
    assert list(vhac_tiny.multilabels["materials"].columns) == list(VHAC_MATERIALS)
    assert {"colour", "shape", "material", "category"} <= set(vhac_tiny.objects.columns)
    assert nico_tiny.n_objects == 16 and nico_tiny.eps == ["squeeze"]
    assert nico_tiny[0].signal("squeeze", "nico_hand").shape == (7, 52)
    assert vt_tiny.eps == [] and vt_tiny[0].image("tactile").shape == (64, 64)
    assert vt_tiny.objects["category"].nunique() == 10
    assert vt_tiny.objects["name"].is_unique
    assert all(len(v) == 10 for v in vt_tiny.object_images.values())


@pytest.mark.parametrize("preset", ["phac", "vhac", "nico", "vt"])
def test_same_seed_same_bytes(preset):
    a = simulate(preset, n_objects=3, n_trials=2, random_state=7)
    b = simulate(preset, n_objects=3, n_trials=2, random_state=7)
    c = simulate(preset, n_objects=3, n_trials=2, random_state=8)
    assert a == b
    for ta, tb in zip(a, b):
        for ep in ta.eps:
            for m in ta.modalities(ep):
                assert ta.signal(ep, m).data.tobytes() == tb.signal(ep, m).data.tobytes()
        for name in ta.images:
            assert ta.image(name).tobytes() == tb.image(name).tobytes()
    assert a != c


def test_objects_follow_the_families_and_are_seeded():
    objects = make_objects(60, random_state=0)
    assert objects["category"].value_counts().to_dict() == {
        "foam": 16,
        "paper": 13,
        "plastic": 12,
        "fabric": 7,
        "organic": 5,
        "metal": 3,
        "stone": 2,
        "glass": 2,
    }
    assert objects.index.is_unique
    by = objects.groupby("category")
    assert (
        by["effusivity"].median()["metal"]
        > 5 * by["effusivity"].median()["plastic"]
        > 5 * by["effusivity"].median()["foam"]
    )
    assert by["stiffness"].median()["foam"] < by["stiffness"].median()["plastic"] < by["stiffness"].median()["metal"]
    assert (objects["friction_kinetic"] <= objects["friction_static"]).all()
    assert make_objects(10, random_state=1).equals(make_objects(10, random_state=1))
    with pytest.raises(ValueError, match="difficulty"):
        make_objects(5, difficulty="impossible")
    with pytest.raises(ValueError, match="families"):
        make_objects(5, families=["unobtanium"])


def test_default_adjectives_are_plausible():
    objects = make_objects(60, random_state=0)
    adjectives = rate_adjectives(objects, random_state=0)
    counts = adjectives.sum()
    assert (counts > 0).all() and (counts < 60).all()  # no adjective always off or always on
    # meaning: a metal feels cool and hard, a foam soft and squishy
    metal = adjectives[objects["category"] == "metal"].mean()
    foam = adjectives[objects["category"] == "foam"].mean()
    assert metal["cool"] > 0.6 and metal["hard"] > 0.6 and foam["hard"] < 0.2
    assert foam["squishy"] > 0.6 and metal["squishy"] == 0
    # a panel of raters disagrees sometimes: a second panel changes a few labels, not many
    other = rate_adjectives(objects, random_state=1)
    changed = (other != adjectives).to_numpy().mean()
    assert 0 < changed < 0.1


def test_rater_panel_majority_rule():
    objects = make_objects(30, random_state=0)
    assert rate_adjectives(objects, n_raters=1, rater_noise=0.0).equals(
        rate_adjectives(objects, n_raters=9, rater_noise=0.0)
    )
    with pytest.raises(ValueError, match="n_raters"):
        rate_adjectives(objects, n_raters=0)


def _held_out_accuracy(trials, task, seeds=range(4)):
    y, _ = trials.labels(task)
    X = ChannelStatistics().fit_transform(trials)
    accs = []
    for seed in seeds:
        train, test = object_train_test_split(trials.groups, test_size=0.3, stratify=y, random_state=seed)
        model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=3000, C=0.5)).fit(X[train], y[train])
        accs.append(np.mean(model.predict(X[test]) == y[test]))
    chance = np.max(np.unique(y, return_counts=True)[1]) / len(y)
    return float(np.mean(accs)), float(chance)


def test_learnable_but_not_trivial(phac_tiny, vhac_tiny):
    acc, chance = _held_out_accuracy(phac_tiny, "category")
    assert acc > 2 * chance and acc < 0.9
    acc, chance = _held_out_accuracy(phac_tiny, "hardness")
    assert acc > 1.5 * chance and acc < 0.9
    acc, chance = _held_out_accuracy(vhac_tiny, "category")
    assert acc > 3 * chance and acc < 0.95


def test_file_round_trip(tmp_path, vhac_tiny):
    path = vhac_tiny.save(tmp_path / "vhac.h5")
    back = read_trialset(path)
    assert back == vhac_tiny
    with pytest.raises(FileExistsError):
        vhac_tiny.save(path)


def test_bad_arguments():
    with pytest.raises(ValueError, match="preset"):
        simulate("phac2")
    with pytest.raises(ValueError, match="size"):
        simulate("phac", size="huge")
    with pytest.raises(ValueError, match="n_objects"):
        simulate("nico", n_objects=0)
    with pytest.raises(TypeError, match="random_state"):
        simulate("nico", random_state="seed")
