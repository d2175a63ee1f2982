"""hapticlearn.torch: items at native rates, a real DataLoader, padding with masks and lengths, images, targets."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="hapticlearn.torch needs PyTorch")

from torch.utils.data import DataLoader  # noqa: E402

from hapticlearn import Signal, Trial, TrialSet  # noqa: E402
from hapticlearn.sim import make_demo_trials  # noqa: E402
from hapticlearn.torch import TrialDataset, collate_trials  # noqa: E402


@pytest.fixture(scope="module")
def ragged() -> TrialSet:
    """Simulated demo trials cropped to different lengths; images of different sizes on some trials."""
    demo = make_demo_trials(n_objects=3, n_trials=2, random_state=0)
    rng = np.random.default_rng(0)
    trials = []
    for i, t in enumerate(demo):
        n_dc, n_pac = 50 + 10 * i, 1000 + 100 * i
        signals = {
            "squeeze": {"biotac0": Signal(t.signal("squeeze", "biotac0").data[:, :n_dc], 100.0,
                                          t.signal("squeeze", "biotac0").ch_names)},
            "slide": {"biotac0_pac": Signal(t.signal("slide", "biotac0_pac").data[:, :n_pac], 2200.0, ["PAC"])},
        }
        if i == 4:
            del signals["slide"]  # one trial never slid
        images = {"tactile": rng.integers(0, 255, (4 + i, 6, 3), dtype=np.uint8)} if i % 2 == 0 else {}
        trials.append(Trial(signals, trial_id=t.trial_id, object_id=t.object_id, images=images))
    return TrialSet(trials, objects=demo.objects)


def test_items_keep_native_rates_and_values(ragged):
    ds = TrialDataset(ragged, images=True, target="material")
    assert len(ds) == 6
    assert ds.keys == ["squeeze/biotac0", "slide/biotac0_pac"]
    assert ds.sfreq == {"squeeze/biotac0": 100.0, "slide/biotac0_pac": 2200.0}
    item = ds[1]
    assert item["signals"]["squeeze/biotac0"].shape == (22, 60)
    assert item["signals"]["slide/biotac0_pac"].shape == (1, 1100)
    assert item["signals"]["squeeze/biotac0"].dtype == torch.float32
    np.testing.assert_allclose(item["signals"]["squeeze/biotac0"].numpy(),
                               ragged[1].signal("squeeze", "biotac0").data.astype(np.float32))
    assert item["images"] == {}  # trial 1 has no image
    assert list(ds.classes_) == ["fabric", "foam", "plastic"]
    assert item["target"].item() == 1 and item["target"].dtype == torch.int64  # foam_00
    assert "slide/biotac0_pac" not in ds[4]["signals"]
    assert ds[-1]["trial_id"] == ragged[5].trial_id
    with pytest.raises(IndexError, match="out of range"):
        ds[6]


def test_dataloader_pads_each_key_with_masks_lengths_and_images(ragged):
    ds = TrialDataset(ragged, images=["tactile"], target="stiffness")
    loader = DataLoader(ds, batch_size=3, shuffle=False, collate_fn=collate_trials)
    batches = list(loader)
    assert len(batches) == 2
    b = batches[1]  # trials 3, 4, 5
    assert b["index"].tolist() == [3, 4, 5]
    assert b["trial_id"] == list(ragged.trial_ids[3:])
    assert b["signals"]["squeeze/biotac0"].shape == (3, 22, 100)
    assert b["lengths"]["squeeze/biotac0"].tolist() == [80, 90, 100]
    assert b["masks"]["squeeze/biotac0"].sum(dim=1).tolist() == [80, 90, 100]
    assert b["lengths"]["slide/biotac0_pac"].tolist() == [1300, 0, 1500]  # trial 4 has no slide
    pac = b["signals"]["slide/biotac0_pac"]
    assert pac.shape == (3, 1, 1500)
    assert (pac[0, :, 1300:] == 0).all() and (pac[1] == 0).all()
    np.testing.assert_allclose(pac[2, 0].numpy(), ragged[5].signal("slide", "biotac0_pac").data[0].astype(np.float32))
    # images: trial 4 only (4 + 4 = 8 rows); trials 3 and 5 have none
    assert b["images"]["tactile"].shape == (3, 8, 6, 3) and b["images"]["tactile"].dtype == torch.uint8
    assert b["image_sizes"]["tactile"].tolist() == [[0, 0], [8, 6], [0, 0]]
    assert b["image_masks"]["tactile"].sum().item() == 48
    np.testing.assert_array_equal(b["images"]["tactile"][1].numpy(), ragged[4].image("tactile"))
    first = batches[0]
    assert first["image_sizes"]["tactile"].tolist() == [[4, 6], [0, 0], [6, 6]]
    np.testing.assert_array_equal(first["images"]["tactile"][0, :4].numpy(), ragged[0].image("tactile"))
    assert (first["images"]["tactile"][0, 4:] == 0).all()
    assert first["target"].dtype == torch.float32  # stiffness is a float column: regression target
    np.testing.assert_allclose(first["target"].numpy(), ragged.labels("stiffness")[0][:3].astype(np.float32))


def test_multilabel_target_and_selection():
    demo = make_demo_trials(n_objects=2, n_trials=2, random_state=0)
    import pandas as pd

    table = pd.DataFrame({"soft": [1, 0], "cool": [0, 1]}, index=list(demo.objects.index))
    ts = TrialSet(demo.trials, objects=demo.objects, multilabels={"adjectives": table})
    ds = TrialDataset(ts, eps="slide", modalities=["biotac0"], target="adjectives")
    assert ds.keys == ["slide/biotac0"]
    batch = collate_trials([ds[0], ds[3]])
    assert batch["target"].tolist() == [[1.0, 0.0], [0.0, 1.0]]
    assert list(batch["signals"]) == ["slide/biotac0"]
    with pytest.raises(ValueError, match="no signal matches"):
        TrialDataset(ts, modalities="camera")
    with pytest.raises(TypeError, match="needs a TrialSet"):
        TrialDataset([1, 2])
    with pytest.raises(ValueError, match="empty batch"):
        collate_trials([])


def test_incompatible_channels_are_an_error():
    t0 = Trial({"e": {"m": Signal(np.zeros((2, 3)), 10.0, ["a", "b"])}}, trial_id="t0", object_id="o")
    t1 = Trial({"e": {"m": Signal(np.zeros((1, 3)), 10.0, ["a"])}}, trial_id="t1", object_id="o")
    ds = TrialDataset(TrialSet([t0, t1]))
    with pytest.raises(ValueError, match="signal 'e/m' has items of incompatible shapes"):
        collate_trials([ds[0], ds[1]])


def test_import_hapticlearn_does_not_import_torch():
    code = "import sys, hapticlearn; assert 'torch' not in sys.modules, 'torch imported'; print('ok')"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"
