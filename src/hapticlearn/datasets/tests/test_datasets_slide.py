"""biotac-slide-20mat: counts and values from its PROVENANCE."""

from __future__ import annotations

import gzip

import numpy as np
import pandas as pd
import pytest

from hapticlearn import TrialSet
from hapticlearn.datasets import load_biotac_slide
from hapticlearn.datasets._slide import _read_bio_csv

pytestmark = pytest.mark.realdata

SLIDE = "biotac-slide-20mat"


@pytest.fixture(scope="module")
def slide(shared_datasets) -> TrialSet:
    return load_biotac_slide(shared_datasets)


def _ch(trial, channel):
    sig = trial.signal("slide", "biotac0")
    return sig.data[sig.ch_names.index(channel)]


def test_counts(slide):
    assert len(slide) == 1000 and slide.n_objects == 20
    assert list(slide.objects.index) == [f"mat{i}" for i in range(1, 21)]
    assert pd.Series(slide.groups).value_counts().eq(50).all()
    assert slide.eps == ["slide"] and slide.modalities() == ["biotac0", "biotac0_pac"]
    rows = {t.trial_id: t.signal("slide", "biotac0").n_samples for t in slide}
    assert sum(rows.values()) == 789957
    assert pd.Series(rows).value_counts().to_dict() == {800: 907, 799: 42, 600: 48, 599: 2, 801: 1}
    assert rows["mat14_20"] == 801 and rows["mat1_14"] == rows["mat1_41"] == 599
    assert all(v == 800 for k, v in rows.items() if k in ("mat5_17", "mat20_50"))
    for t in slide[::97]:
        n = t.signal("slide", "biotac0").n_samples
        assert t.signal("slide", "biotac0").shape == (22, n)
        assert t.signal("slide", "biotac0_pac").shape == (1, 22 * n)
        assert t.signal("slide", "biotac0_pac").sfreq == 2200.0


def test_first_trial_values(slide):
    t = slide[0]
    assert t.trial_id == "mat1_1" and t.object_id == "mat1"
    assert (_ch(t, "PDC")[0], _ch(t, "TDC")[0], _ch(t, "TAC")[0]) == (62, 1, 87)
    assert (_ch(t, "E1")[0], _ch(t, "E19")[0]) == (51, 19)
    pac = t.signal("slide", "biotac0_pac").data[0]
    assert (pac[0], pac[21]) == (483, 725)
    assert _ch(t, "PDC").sum() == 14751
    assert t.meta["t_first"] == "1581072654.214555703" and t.meta["t_last"] == "1581072660.205145016"
    assert t.meta["n_rows"] == 600


def test_named_trial_values(slide):
    by_id = {t.trial_id: t for t in slide}
    assert _ch(by_id["mat5_17"], "PDC").sum() == 44311
    mat20 = _ch(by_id["mat20_50"], "PDC")
    assert mat20.mean() == 45.34625 and mat20[0] == 51
    assert by_id["mat20_50"].meta["t_first"] == "1581319731.107646006"


def test_material_labels(slide):
    objects = slide.objects
    assert objects.loc["mat1", "material"] == "Carpet net" and objects.loc["mat20", "code"] == "MT"
    assert objects["thickness"].value_counts().to_dict() == {"thin": 14, "thick": 6}
    assert objects["roughness"].value_counts().to_dict() == {"smooth": 11, "rough": 7, "middle_rough": 2}
    assert list(objects["compiled_label"]) == list(range(20))
    y, classes = slide.labels("material")
    assert len(y) == 1000 and len(classes) == 20
    y, classes = slide.labels("roughness")
    assert list(classes) == ["middle_rough", "rough", "smooth"]


def test_paper_test_set(slide):
    meta = slide.metadata.set_index("trial_id")
    test = meta[meta["compiled_test_index"] >= 0]
    assert len(test) == 200 and test["object_id"].value_counts().eq(10).all()
    by_index = test.reset_index().set_index("compiled_test_index")["trial_id"]
    assert list(by_index.loc[[0, 1, 2]]) == ["mat14_48", "mat8_21", "mat2_41"]
    dropouts = meta.loc[meta["ele_dropout_rows"] > 0].index
    assert sorted(dropouts) == sorted(["mat2_7", "mat2_9", "mat2_10", "mat2_11", "mat5_50", "mat9_3"])


def test_subsets(shared_datasets):
    some = load_biotac_slide(shared_datasets, materials=["CP", 20], trials=[1, 2])
    assert list(some.trial_ids) == ["mat1_1", "mat1_2", "mat20_1", "mat20_2"]
    assert list(some.objects.index) == ["mat1", "mat20"]
    with pytest.raises(ValueError, match="unknown materials"):
        load_biotac_slide(shared_datasets, materials=["XX"])
    with pytest.raises(ValueError, match="trial numbers must be 1-50"):
        load_biotac_slide(shared_datasets, trials=[0])


def test_reader_accepts_plain_csv_and_names_a_bad_file(shared_datasets, tmp_path):
    gz = shared_datasets / SLIDE / "raw_data/mat1/mat1_1_bio.csv.gz"
    text = gzip.decompress(gz.read_bytes())
    plain = tmp_path / "mat1_1_bio.csv"
    plain.write_bytes(text)
    np.testing.assert_array_equal(_read_bio_csv(plain, 600), _read_bio_csv(gz, 600))
    first = _read_bio_csv(plain)[0]
    assert first[0] == pytest.approx(1581072654.214555703, abs=1e-6) and first[3] == 62
    broken = tmp_path / "broken_bio.csv"
    broken.write_bytes(text[: len(text) // 2])
    with pytest.raises(ValueError, match="broken_bio.csv: parsed .* values, expected 600 rows of 45 fields"):
        _read_bio_csv(broken, 600)
    other = tmp_path / "other_bio.csv"
    other.write_bytes(b"time,a,b\n1,2,3\n")
    with pytest.raises(ValueError, match="other_bio.csv: unexpected header"):
        _read_bio_csv(other)


def test_fast_and_float_parsers_agree(shared_datasets, tmp_path):
    """The integer fast path and the float fallback give the same array (fallback forced by a float field)."""
    gz = shared_datasets / SLIDE / "raw_data/mat5/mat5_3_bio.csv.gz"
    text = gzip.decompress(gz.read_bytes())
    fast = _read_bio_csv(gz, 800)
    header, first, rest = text.split(b"\n", 2)
    fields = first.split(b",")
    fields[3] = fields[3] + b".0"  # pdc written as a float: no longer the integer layout
    odd = tmp_path / "odd_bio.csv"
    odd.write_bytes(b"\n".join([header, b",".join(fields), rest]))
    slow = _read_bio_csv(odd, 800)
    np.testing.assert_array_equal(slow[:, 1:], fast[:, 1:])
    np.testing.assert_allclose(slow[:, 0], fast[:, 0], rtol=0, atol=1e-6)
    assert (fast[404, 23], fast[404, 24]) == (2081, 1799)  # mat5_3 row 404: the PAC impulse (pac20, pac21)
