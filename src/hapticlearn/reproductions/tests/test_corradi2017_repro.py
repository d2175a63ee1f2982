"""The corradi2017 reproduction end to end in fast mode on the real VT60 subset."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hapticlearn.reproductions.corradi2017 import METHODS, PUBLISHED, _balanced_draw, run


def test_balanced_draw_spreads_the_budget():
    rng = np.random.default_rng(0)
    pools = {o: np.arange(10 * o, 10 * o + 6) for o in range(4)}
    drawn = _balanced_draw(pools, 10, rng)
    counts = np.bincount(drawn // 10, minlength=4)
    assert counts.sum() == 10 and set(counts.tolist()) == {2, 3}
    with pytest.raises(ValueError, match="pool"):
        _balanced_draw(pools, 30, rng)


@pytest.mark.realdata
def test_reproduction_fast_on_real_vt60(shared_datasets, tmp_path):
    out = tmp_path / "corradi"
    results = run(out, data=shared_datasets / "vt60-visuotactile", fast=True, seed=0, simulated=False)
    assert (out / "results.json").is_file()
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["reproduction"] == "corradi2017" and on_disk["published"]["vision_unaltered"] == 0.86
    vt = results["datasets"]["vt60"]
    # fast mode: 3 instances per class, 3 photos and 5 touches per object
    assert (vt["n_objects"], vt["n_classes"], vt["n_photos"], vt["n_touches"]) == (30, 10, 90, 150)
    for task in ("instance", "class"):
        exp1 = vt["accuracy_vs_touches"][task]
        for cond in ("unaltered", "blotted"):
            for method in METHODS:
                rows = exp1[cond][method]
                assert len(rows) == len(exp1["n_touches"])
                assert all(0.0 <= r["mean"] <= 1.0 and r["ci95"][0] <= r["mean"] <= r["ci95"][1] for r in rows)
        # vision is far above chance (0.1) on unaltered photos and blotting hurts it
        vision = exp1["unaltered"]["vision"][0]["mean"]
        assert vision > 0.2
        assert exp1["blotted"]["vision"][0]["mean"] <= vision
        assert vt["learning_efficiency"][task]["best_split"]
    assert PUBLISHED["touch_1"] == 0.43
    for name in results["figures"]:
        assert (out / name).stat().st_size > 1000
    with pytest.raises(FileExistsError):
        run(out, data=shared_datasets / "vt60-visuotactile", fast=True, simulated=False)
