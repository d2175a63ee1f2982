"""`write_report`: one self-contained page, rounded numbers, explicit warnings, atomic, never overwrites unasked."""

from __future__ import annotations

import base64
import re

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("jinja2")

from hapticlearn.report import HEADLINE_COLUMNS, headline_table, write_report

PNG_1PX = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNk+M9QDwADhgGAWjR9awAAAABJRU5ErkJggg=="
)


def _summary() -> pd.DataFrame:
    return pd.DataFrame({
        "pipeline": ["rf", "rf", "chance", "majority"],
        "metric": ["accuracy", "accuracy", "accuracy", "accuracy"],
        "label": ["", "metal", "", ""],
        "mean": [0.27795000000000003, 0.5, 0.2, 0.55],
        "ci_low": [0.1, np.nan, 0.05, 0.3],
        "ci_high": [0.4, np.nan, 0.35, 0.75],
        "leaky": [False, False, False, False],
        "object_overlap": [True, True, False, False],
    })


def test_headline_table_puts_baselines_beside_every_pipeline():
    table = headline_table(_summary(), published={"rf": 0.9})
    assert tuple(table.columns) == HEADLINE_COLUMNS
    assert table["pipeline"].tolist() == ["rf", "chance", "majority"]  # per-label rows left out, baselines last
    rf = table.iloc[0]
    assert (rf["value"], rf["chance"], rf["majority"], rf["published"]) == (0.27795000000000003, 0.2, 0.55, 0.9)
    assert np.isnan(table.iloc[1]["published"])
    with pytest.raises(ValueError, match="summary needs columns"):
        headline_table(pd.DataFrame({"pipeline": ["rf"]}))


def test_report_rounds_numbers_flags_and_embeds_figures(tmp_path):
    (tmp_path / "scores.png").write_bytes(PNG_1PX)
    fold = pd.DataFrame({"pipeline": ["rf"], "fold": [0], "value": [0.123456]})
    path = write_report(tmp_path, title="Demo <run>", headline=headline_table(_summary()),
                        warnings=["fold 1: test class 'metal' never seen in training"],
                        tables={"Fold scores": fold}, figures=["scores.png", ("A caption", tmp_path / "scores.png")],
                        notes="Simulated data.", data="simulated", protocol="3-fold CV by object",
                        meta={"seed": 0, "trials": 48})
    assert path == tmp_path / "report.html"
    page = path.read_text()
    assert "<title>Demo &lt;run&gt;</title>" in page  # escaped
    assert "0.278" in page and "0.27795" not in page  # rounded for people
    assert "0.123" in page and "<pre>" not in page  # fold tables are tables
    assert re.search(r'<table id="headline".*?</table>', page, re.S)
    assert '<span class="flag">yes</span>' in page  # object_overlap shown in red
    assert "never seen in training" in page
    srcs = re.findall(r'<img src="([^"]+)"', page)
    assert len(srcs) == 2 and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert base64.b64decode(srcs[0].split(",", 1)[1]) == PNG_1PX
    assert "A caption" in page and "simulated data" in page
    assert not list(tmp_path.glob(".*"))  # atomic: no temporary left behind


def test_report_without_warnings_says_so_and_links_when_not_embedding(tmp_path):
    (tmp_path / "figs").mkdir()
    (tmp_path / "figs" / "a.png").write_bytes(PNG_1PX)
    page = write_report(tmp_path, title="t", headline=[{"metric": "accuracy", "value": 0.5}],
                        figures=["figs/a.png"], embed=False).read_text()
    assert 'src="figs/a.png"' in page
    assert "None: every test class was seen in training" in page


def test_report_refuses_bad_input_and_overwrites_only_when_asked(tmp_path):
    head = [{"metric": "accuracy", "value": 0.5}]
    with pytest.raises(FileNotFoundError, match="missing.png"):
        write_report(tmp_path, title="t", headline=head, figures=["missing.png"])
    assert not (tmp_path / "report.html").exists()  # nothing half-written
    with pytest.raises(ValueError, match="data must be 'real' or 'simulated'"):
        write_report(tmp_path, title="t", headline=head, data="fake")
    write_report(tmp_path, title="first", headline=head)
    with pytest.raises(FileExistsError, match="overwrite=True"):
        write_report(tmp_path, title="second", headline=head)
    write_report(tmp_path, title="second", headline=head, overwrite=True)
    assert "<h1 id=\"title\">second</h1>" in (tmp_path / "report.html").read_text()


def test_report_embeds_a_matplotlib_figure(tmp_path):
    pytest.importorskip("matplotlib")
    from hapticlearn.plotting import plot_scores

    frame = pd.DataFrame({"pipeline": ["rf", "rf"], "metric": ["accuracy"] * 2, "value": [0.5, 0.7]})
    page = write_report(tmp_path, title="t", headline=frame, figures=[("scores", plot_scores(frame))]).read_text()
    src = re.findall(r'<img src="data:image/png;base64,([^"]+)"', page)[0]
    assert base64.b64decode(src)[:4] == b"\x89PNG"
