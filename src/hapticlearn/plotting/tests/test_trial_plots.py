"""Recordings drawn as people look at them: `plot_trial`, `Trial.plot`, `TrialSet.plot`, the HTML viewer, the CLI."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from typer.testing import CliRunner

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.cli import app
from hapticlearn.plotting import make_viewer, plot_trial
from hapticlearn.plotting._trial import envelope, is_electrode
from hapticlearn.plotting._viewer import trial_payload


def _trial(trial_id: str = "t0") -> Trial:
    n = 200  # 2 s at 100 Hz
    ramp = np.arange(n, dtype=float)
    dc = np.vstack([5.0 + ramp, 10.0 + 0 * ramp, 1.0 + 2 * ramp, 3.0 + ramp])  # PDC, E1, E2, E3
    pac = np.zeros(4400)
    pac[3000] = 50.0  # one spike at 2200 Hz
    press = {"bt": Signal(dc, 100.0, ["PDC", "E1", "E2", "E3"], ["counts"] * 4, "biotac"),
             "bt_pac": Signal(pac, 2200.0, ["PAC"], ["counts"], "biotac")}
    slide = {"bt": Signal(dc[:, :100], 100.0, ["PDC", "E1", "E2", "E3"], ["counts"] * 4, "biotac")}
    image = np.linspace(0, 1, 12 * 16).reshape(12, 16)
    return Trial({"press": press, "slide": slide}, trial_id=trial_id, object_id="cork",
                 images={"gel": image}, meta={"session": 1})


def test_electrodes_and_envelopes():
    assert is_electrode(["PDC", "E1", "E2"]).tolist() == [False, True, True]
    assert not is_electrode(["PDC", "E1"]).any()  # a single E-channel is a line, not a heat map
    x = np.zeros(10_000)
    x[7777] = 9.0
    t, low, high = envelope(x, 1000.0, 100)
    assert len(t) == 50 and high.max() == 9.0 and low.min() == 0.0  # the peak survives the downsampling
    t, low, high = envelope(np.arange(5.0), 10.0, 100)
    assert low is high and t.tolist() == [0.0, 0.1, 0.2, 0.3, 0.4]


def test_plot_trial_draws_a_row_per_ep_and_a_column_per_modality():
    fig = plot_trial(_trial(), baseline=(0.0, 0.1))
    titles = [ax.get_title() for ax in fig.axes]
    assert titles.count("bt · 100 Hz · 4 ch") == 2 and titles.count("bt_pac · 2200 Hz · 1 ch") == 1
    assert "image gel (16×12)" in titles
    assert "no bt_pac in slide" in [t.get_text() for ax in fig.axes for t in ax.texts]
    texts = [t.get_text() for t in fig.texts]
    assert "EP press  (2.00 s)" in texts and "EP slide  (1.00 s)" in texts
    heat = [ax for ax in fig.axes if ax.images and ax.get_yticklabels() and ax.get_yticklabels()[0].get_text() == "E1"]
    assert len(heat) == 2
    z = heat[0].images[0].get_array()
    # electrodes minus their mean over the first 0.1 s (10 samples): E1 constant -> 0, E2 ramps 2/sample from -9
    assert np.allclose(z[0], 0) and z[1][0] == pytest.approx(-9.0) and z[1][10] == pytest.approx(11.0)
    lines_ax = next(ax for ax in fig.axes if ax.get_title() == "bt · 100 Hz · 4 ch")
    pdc = next(line for line in lines_ax.get_lines() if line.get_label() == "PDC")
    assert pdc.get_ydata()[0] == pytest.approx(-4.5)  # 5 + 0 minus mean(5..14) = 9.5
    assert "counts\n− baseline" == lines_ax.get_ylabel()
    boundaries = sorted({round(float(line.get_xdata()[0]), 3) for line in lines_ax.get_lines()
                         if line.get_color() == "black"})
    assert boundaries == [0.0, 2.0]  # the EP's start and end
    assert any(abs(p.get_facecolor()[0] - 1.0) < 0.01 for p in lines_ax.patches)  # the shaded (orange) baseline


def test_plot_trial_without_baseline_and_with_selection():
    fig = plot_trial(_trial(), eps=["slide"], modalities=["bt"], baseline=None, images=False)
    lines_ax = next(ax for ax in fig.axes if ax.get_title().startswith("bt ·"))
    pdc = next(line for line in lines_ax.get_lines() if line.get_label() == "PDC")
    assert pdc.get_ydata()[0] == 5.0 and not lines_ax.patches
    with pytest.raises(ValueError, match=r"trial 't0' has no EP\(s\) \['tap'\]"):
        plot_trial(_trial(), eps=["tap"])
    with pytest.raises(ValueError, match="has no modality"):
        plot_trial(_trial(), modalities=["camera"])
    with pytest.raises(ValueError, match="start < stop"):
        plot_trial(_trial(), baseline=(0.2, 0.1))


def test_trial_and_trialset_plot_delegate():
    trials = TrialSet([_trial("a"), _trial("b")])
    assert trials.plot("b", eps=["slide"]).get_suptitle().startswith("trial b · object cork")
    assert trials.plot(-1, eps=["slide"]).get_suptitle().startswith("trial b")
    assert _trial().plot(eps=["slide"]).get_suptitle().startswith("trial t0")
    with pytest.raises(KeyError, match="no trial 'zz'"):
        trials.plot("zz")
    with pytest.raises(IndexError, match="out of range for 2 trials"):
        trials.plot(5)


def test_viewer_payload_golden_values():
    payload = trial_payload(_trial(), max_points=1000, baseline=(0.0, 0.1))
    press = payload["eps"][0]
    assert [p["title"] for p in press["panels"]] == ["bt · 100 Hz", "bt electrodes · 100 Hz", "bt_pac · 2200 Hz"]
    pdc = press["panels"][0]["traces"][0]
    assert pdc["name"] == "bt PDC" and pdc["unit"] == "counts − baseline" and pdc["dx"] == 0.01
    assert pdc["y"][:2] == [-4.5, -3.5]
    heat = press["panels"][1]
    assert heat["names"] == ["E1", "E2", "E3"] and heat["z"][1][0] == -9
    pac = press["panels"][2]["traces"][0]
    assert max(pac["high"]) == 50 and "y" not in pac  # 4400 samples -> a min-max band that keeps the spike
    assert payload["images"][0]["src"].startswith("data:image/png;base64,")
    assert payload["meta"] == {"object_id": "cork", "session": 1}


def test_viewer_page_is_self_contained(tmp_path):
    trials = TrialSet([_trial("a"), _trial("b"), _trial("c")])
    path = make_viewer(trials, tmp_path / "v.html", select=["c", 0])
    page = path.read_text()
    assert not re.search(r"<script[^>]+src=", page)  # plotly.js is inline: works offline
    assert "Plotly" in page and "2 of 3 trials embedded" in page
    data = json.loads(re.search(r'<script id="trial-data" type="application/json">(.*?)</script>', page, re.S)[1])
    assert [t["id"] for t in data] == ["c", "a"]
    with pytest.raises(FileExistsError, match="overwrite=True"):
        make_viewer(trials, path)
    with pytest.raises(ValueError, match="max_trials=1"):
        make_viewer(trials, tmp_path / "w.html", select=[0, 1], max_trials=1)
    with pytest.raises(KeyError, match="no trial 'zz'"):
        make_viewer(trials, tmp_path / "w.html", select=["zz"])
    assert not (tmp_path / "w.html").exists() and not list(tmp_path.glob(".*"))


def test_cli_plot_and_view(tmp_path):
    runner = CliRunner()
    fname = TrialSet([_trial("a"), _trial("b")]).save(tmp_path / "x.h5")
    out = tmp_path / "b.png"
    result = runner.invoke(app, ["plot", str(fname), "--trial", "b", "--ep", "slide", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:4] == b"\x89PNG"
    result = runner.invoke(app, ["plot", str(fname), "--trial", "b", "--out", str(out)])
    assert result.exit_code == 1 and "exists" in result.output
    result = runner.invoke(app, ["plot", str(fname), "--trial", "nope", "--out", str(tmp_path / "n.png")])
    assert result.exit_code == 1 and "no trial 'nope'" in result.output
    result = runner.invoke(app, ["plot", str(tmp_path / "missing.h5")])
    assert result.exit_code == 1 and "no such file" in result.output
    page = tmp_path / "v.html"
    result = runner.invoke(app, ["view", str(fname), "--out", str(page), "--max-points", "50"])
    assert result.exit_code == 0, result.output
    assert "2 of 2 trials" in result.output and page.stat().st_size > 1_000_000  # plotly.js embedded


@pytest.mark.realdata
def test_real_recordings_pr2_hold_and_vt60_tactile_image(shared_datasets):
    from hapticlearn.datasets import load_pr2_biotac_hold, load_vt60

    pr2 = load_pr2_biotac_hold(shared_datasets)
    fig = pr2.plot(0)
    titles = [ax.get_title() for ax in fig.axes]
    # PROVENANCE: the Static Hold of each trial, 1000 frames at 100 Hz of two BioTacs (22 x 1000 PAC sub-samples
    # per frame: 2200 Hz) and the gripper's effort, position and velocity
    assert titles.count("biotac0_pac · 2200 Hz · 1 ch") == 1 and "gripper · 100 Hz · 3 ch" in titles
    assert [t.get_text() for t in fig.texts if t.get_text().startswith("EP ")] == ["EP hold  (10.00 s)"]
    pac = next(ax for ax in fig.axes if ax.get_title().startswith("biotac0_pac"))
    assert len(pac.collections) == 1  # 22000 samples drawn as one min-max band
    vt60 = load_vt60(shared_datasets)
    fig = vt60.plot("stapler_01_touch001")
    assert [ax.get_title() for ax in fig.axes] == ["image tactile (640×480)"]
    assert "baseline" not in fig.get_suptitle()  # no signals, nothing shaded
