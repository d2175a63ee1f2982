"""haptic-images on the evaluation spine: 001's preprocessing fitted per split, every instance scored, own heads."""

import json

import numpy as np
import pytest

pytest.importorskip("torch")


def test_preprocessing_is_fitted_on_the_training_instances_of_each_split(tmp_path, monkeypatch):
    from hapticlearn.evaluation import Results
    from hapticlearn.preprocessing import SignalStandardScaler
    from hapticlearn.reproductions import haptic_images

    fitted_on = []
    fit = SignalStandardScaler.fit

    def spy(self, X, y=None):
        fitted_on.append((set(X.groups), len(X)))
        return fit(self, X, y)

    monkeypatch.setattr(SignalStandardScaler, "fit", spy)
    res = haptic_images.run(tmp_path / "h", fast=True, layouts=("PDCs (4x32)",), n_splits=2)
    loaded = Results.load(tmp_path / "h")
    manifest = loaded.manifest
    assert len(manifest) == 2 and len(fitted_on) == 2  # once per split (the layout's pipeline), never on test
    for fold, (objects, n_instances) in zip(manifest, fitted_on):
        assert objects == set(fold["train_objects"]) and not objects & set(fold["test_objects"])
        assert n_instances == 2 * 5 * fold["n_train"]  # two BioTacs x five offsets
        assert not fold["straddling_objects"]
    # the PDC images train and score the two heads of Table III only; the baselines score all five
    frame = loaded.frame
    assert set(frame.query("pipeline == 'PDCs (4x32)'")["label"]) == {"", "hardness", "category"}
    assert set(frame.query("pipeline == 'majority'")["label"]) == {"", *haptic_images.HEADS}
    for entry in (e for e in loaded.folds if e["pipeline"] == "PDCs (4x32)"):
        assert entry["n_copies"] == 10 and len(entry["y_true"]) == 10 * len(entry["test_trials"])
        assert np.asarray(entry["y_true"]).shape[1] == 2 and entry["outputs"] == ["hardness", "category"]
    published = json.loads((tmp_path / "h" / "published.json").read_text())
    assert published == res["published"] and "simulated" in published["note"]
    f1 = frame.query("metric == 'f1_weighted' and pipeline == 'PDCs (4x32)'").groupby("label")["value"].mean()
    row = published["pipelines"]["PDCs (4x32)"]
    assert row["hardness"] == {
        "ours": round(100 * f1["hardness"], 1),
        "ours_std": round(
            100
            * frame.query("metric == 'f1_weighted' and pipeline == 'PDCs (4x32)' and label == 'hardness'")[
                "value"
            ].std(),
            1,
        ),
        "published": 46.9,
    }
    assert row["category"]["published"] == 51.4 and set(row) == {"hardness", "category"}
    assert set(published["pipelines"]["chance"]) == {"hardness", "category"}
    summary = loaded.summary(n_boot=50).query("pipeline == 'PDCs (4x32)' and metric == 'f1_weighted'")
    assert summary["ci_low"].notna().all()


def test_cli_passes_a_reproductions_own_options(tmp_path):
    from typer.testing import CliRunner

    from hapticlearn.cli import app

    runner = CliRunner()
    out = tmp_path / "h"
    args = ["reproduce", "haptic-images", "--fast", "--out", str(out), "-O", "layouts=[8x32]", "-O", "augment=false"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    published = json.loads((out / "published.json").read_text())
    assert published["options"]["layouts"] == ["8x32"] and published["options"]["augment"] is False
    folds = json.loads((out / "folds.json").read_text())
    (fold,) = folds["manifest"]
    (entry,) = [e for e in folds["folds"] if e["pipeline"] == "8x32"]
    assert entry["n_copies"] == 2 and len(entry["y_true"]) == 2 * fold["n_test"]  # two BioTacs, offset 0 only
    assert set(np.unique(entry["object_ids"])) == set(fold["test_objects"])
    bad = runner.invoke(app, ["reproduce", "haptic-images", "--fast", "--out", str(tmp_path / "x"), "-O", "epochs=3"])
    assert bad.exit_code == 1 and "has no such option" in bad.output and "n_splits" in bad.output
    for option, message in [
        ("augment", "KEY=VALUE"),
        ("augment=flase", "augment expects bool, got 'flase'"),
        ("n_splits=2.5", "n_splits expects int"),
        ("n_splits=0", "n_splits must be at least 1"),
        ("layouts=[33x33]", "layouts: unknown layout(s) ['33x33']"),
    ]:
        bad = runner.invoke(app, ["reproduce", "haptic-images", "--fast", "--out", str(tmp_path / "x"), "-O", option])
        assert bad.exit_code == 1 and message in bad.output, (option, bad.output)
    assert not (tmp_path / "x").exists()  # refused before any work
    listing = runner.invoke(app, ["reproduce", "--list"])
    assert "-O n_splits=...  (default 1)" in listing.output
