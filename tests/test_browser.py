"""Looked at as a person would: a report and the viewer page rendered in a real headless Chromium.

The test renders ``report.html`` of a small evaluation and the viewer page of a small corpus, takes a screenshot
of each and checks that the page is not blank, that the headline table is there and that every figure loaded (no
broken image) or, for the viewer, that plotly drew its panels. It needs Debian's ``chromium`` (``.ci/run`` installs
it) and skips with the reason where it is absent.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("plotly")
pytest.importorskip("jinja2")

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (.ci/run installs it with apt-get)")


def _chromium(tmp: Path, url: str, *args: str) -> subprocess.CompletedProcess:
    profile = tmp / f"profile-{len(list(tmp.glob('profile-*')))}"
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--hide-scrollbars"]
    env = {**os.environ, "HOME": str(tmp)}
    return subprocess.run([CHROMIUM, *flags, *args, url], capture_output=True, text=True, timeout=180, env=env,
                          cwd=tmp, check=False)


def _dom(tmp: Path, page: Path) -> str:
    done = _chromium(tmp, page.as_uri(), "--virtual-time-budget=20000", "--dump-dom")
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def _screenshot(tmp: Path, page: Path, size: str) -> np.ndarray:
    from matplotlib.image import imread

    shot = tmp / f"{page.stem}.png"
    done = _chromium(tmp, page.as_uri(), "--virtual-time-budget=20000", f"--window-size={size}",
                     f"--screenshot={shot}")
    assert shot.is_file(), done.stderr[-2000:]
    return imread(shot)


def _not_blank(pixels: np.ndarray) -> None:
    grey = pixels[..., :3].mean(axis=2)
    assert grey.std() > 0.05, f"screenshot is nearly uniform (std {grey.std():.4f})"
    assert (grey < 0.9).mean() > 0.02, "screenshot is almost all white"


@pytest.fixture(scope="module")
def report_page(tmp_path_factory) -> Path:
    from sklearn.dummy import DummyClassifier

    from hapticlearn.evaluation import Evaluation, write_results_report
    from hapticlearn.model_selection import ObjectGroupKFold

    out = tmp_path_factory.mktemp("report")
    results = Evaluation("demo/material", ObjectGroupKFold(3, random_state=0)).run(
        {"prior": DummyClassifier(strategy="prior")})
    return write_results_report(results, out, n_boot=20)


@pytest.fixture(scope="module")
def viewer_page(tmp_path_factory) -> Path:
    from hapticlearn.plotting import make_viewer
    from hapticlearn.sim import make_demo_trials

    out = tmp_path_factory.mktemp("viewer")
    return make_viewer(make_demo_trials(2, 2, random_state=0), out / "viewer.html", max_points=200)


def test_report_renders_with_its_headline_and_every_figure(report_page, tmp_path):
    dom = _dom(tmp_path, report_page)
    marker = re.search(r'id="hl-loaded" data-images="(\d+)" data-broken="(\d+)"', dom)
    assert marker, "the page's load script did not run"
    assert int(marker[1]) == 3 and int(marker[2]) == 0  # scores, scores_f1_macro, confusion: all decoded
    head = re.search(r'<table id="headline".*?</table>', dom, re.S)
    assert head and head[0].count("<tr") == 7 and ">prior<" in head[0] and ">majority<" in head[0]
    assert "never seen in training" in dom  # the warning is on the page
    _not_blank(_screenshot(tmp_path, report_page, "1200,1800"))


def test_viewer_renders_a_trial_offline(viewer_page, tmp_path):
    dom = _dom(tmp_path, viewer_page)
    rendered = re.search(r'data-rendered="([^"]+)"', dom)
    assert rendered, "plotly did not finish drawing"
    assert rendered[1].endswith("/squeeze") and re.search(r'data-panels="[1-9]', dom)
    assert dom.count('class="main-svg"') >= 1 and "<option" in dom
    _not_blank(_screenshot(tmp_path, viewer_page, "1300,1100"))
