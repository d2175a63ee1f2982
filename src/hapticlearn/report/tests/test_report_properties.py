"""Property-based: whatever text and numbers go into a report, the page shows them escaped, rounded and complete."""

from __future__ import annotations

import html
import re

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("jinja2")

from hapticlearn.report import write_report

TEXT = st.text(st.characters(blacklist_categories=("Cs", "Cc")), min_size=1, max_size=30)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(title=TEXT, warnings=st.lists(TEXT, max_size=4), names=st.lists(TEXT, min_size=1, max_size=4),
       values=st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=4, max_size=4), digits=st.integers(0, 6))
def test_every_cell_and_warning_is_on_the_page_escaped_and_rounded(tmp_path, title, warnings, names, values, digits):
    head = pd.DataFrame({"pipeline": names, "value": values[: len(names)]})
    page = write_report(tmp_path, title=title, headline=head, warnings=warnings, digits=digits,
                        overwrite=True).read_text()
    assert re.search(r"<script>", page) and page.count("<script>") == 1  # no text became markup
    assert html.unescape(re.search(r"<title>(.*?)</title>", page, re.S)[1]) == title
    cells = [html.unescape(c) for c in re.findall(r'<td(?: class="num")?>(.*?)</td>',
                                                   re.search(r'<table id="headline".*?</table>', page, re.S)[0])]
    expected = [x for n, v in zip(names, values, strict=False) for x in (n, f"{v:.{digits}f}")]
    assert cells == expected
    shown = [html.unescape(w) for w in re.findall(r"<li>(.*?)</li>", page, re.S)]
    assert shown == warnings


def test_nan_is_an_empty_cell_not_the_word_nan(tmp_path):
    page = write_report(tmp_path, title="t", headline=pd.DataFrame({"value": [np.nan, 0.5]})).read_text()
    assert "nan" not in page.lower().replace("nanmax", "") and "0.500" in page
