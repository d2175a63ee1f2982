"""ImportSpec: checked fields, overrides equal to an explicit spec, refused names, mapping round trips."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from hapticlearn.io import ImportSpec, ImportValidationError, import_csv, import_table


@pytest.mark.parametrize(
    ("fields", "name", "reason"),
    [
        ({"rtol": 2}, "rtol", "[0, 1)"),
        ({"rtol": True}, "rtol", "[0, 1)"),
        ({"sfreq": -1}, "sfreq", "positive number of Hz"),
        ({"sfreq": "fast"}, "sfreq", "positive number of Hz"),
        ({"time_unit": "hours"}, "time_unit", "must be one of"),
        ({"on_error": "ignore"}, "on_error", "must be one of"),
        ({"clock": "wall"}, "clock", "must be one of"),
        ({"pattern": "(unclosed"}, "pattern", "not a regular expression"),
        ({"ep": ["tap"]}, "ep", "expected a name"),
        ({"trial_column": None}, "trial_column", "expected a name"),
        ({"ignore": 5}, "ignore", "list of names"),
        ({"meta_columns": [1.5]}, "meta_columns", "list of names"),
        ({"modalities": ["fx"]}, "modalities", "expected a table"),
        ({"topics": "/ft"}, "topics", "expected a table"),
        ({"label_columns": ["material"]}, "labels", "no labels file"),
        ({"labels": {"columns": ["material"]}}, "labels.file", "missing"),
        ({"labels": {"file": "l.csv", "bogus": 1}}, "labels.bogus", "unknown key"),
        # values of the wrong type: one error naming the key and the type expected (issue 14)
        ({"pattern": 5}, "pattern", "expected a regular expression, got int: 5"),
        ({"files": 5}, "files", "expected a glob pattern"),
        ({"time_unit": ["s"]}, "time_unit", "expected one of 's', 'ms', 'us', 'ns', got a list: ['s']"),
        ({"labels": 5}, "labels", "expected a path to a labels CSV"),
        ({"files_table": 5}, "files_table", "expected a path"),
        ({"multilabels": 5}, "multilabels", "expected a table"),
        ({"labels": {"file": 5}}, "labels.file", "expected a path"),
        (
            {"labels": {"file": "l.csv", "multilabels": {"adj": {"column": "a", "sep": ""}}}},
            "labels.multilabels.adj",
            "sep",
        ),
        ({"sfreq": int("9" * 401)}, "sfreq", "at most 1e+09"),
        ({"sfreq": "1_000"}, "sfreq", "positive number of Hz"),
        ({"sfreq": "\u0661\u0660\u0660"}, "sfreq", "positive number of Hz"),
        ({"sfreq": float("inf")}, "sfreq", "positive number of Hz"),
        ({"rtol": "0.1"}, "rtol", "expected a number"),
    ],
)
def test_bad_fields_name_the_field(fields, name, reason):
    with pytest.raises(ImportValidationError) as info:
        ImportSpec(**fields)
    err = info.value
    assert (err.file, err.field) == ("<options>", name) and reason in err.reason
    assert f"field {name!r}" in str(err)


def test_values_are_normalised_and_the_spec_is_frozen(tmp_path):
    spec = ImportSpec(sfreq=100, rtol=0, ignore="t", ep=3, labels=tmp_path / "l.csv", files_table=Path("f.csv"))
    assert (spec.sfreq, spec.rtol, spec.ignore, spec.ep) == (100.0, 0.0, ("t",), "3")
    assert (spec.labels, spec.files_table) == (str(tmp_path / "l.csv"), "f.csv")
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.rtol = 0.1
    modalities = {"ft": ["fx"]}
    spec = ImportSpec(modalities=modalities)
    modalities["ft"].append("fz")  # the spec keeps its own copy
    assert spec.modalities == {"ft": ["fx"]}


def test_errors_name_the_mapping_they_come_from(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("rtol: 2\n")
    with pytest.raises(ImportValidationError) as info:
        ImportSpec.from_mapping(path)
    assert (info.value.file, info.value.field) == (str(path), "rtol")
    with pytest.raises(ImportValidationError) as info:
        ImportSpec.from_mapping({"modalities": {"ft": ["fx"]}, "bogus": 1})
    assert (info.value.file, info.value.field) == ("<mapping>", "bogus") and "allowed keys" in info.value.reason
    assert ImportSpec.from_mapping({"time": None, "ep": "tap"}) == ImportSpec(ep="tap")  # null: not given


def _recordings(folder: Path) -> Path:
    folder.mkdir()
    rng = np.random.default_rng(0)
    for name in ("cork_1", "cork_2", "steel_1"):
        pd.DataFrame({"t": np.arange(8) / 10, "pdc": rng.normal(size=8), "tac": rng.normal(size=8)}).to_csv(
            folder / f"{name}.csv", index=False
        )
    (folder / "labels.csv").write_text("object_id,material\ncork,cork\nsteel,metal\n")
    return folder


OPTIONS = {
    "modalities": {"biotac0": ["pdc", "tac"]},
    "time": "t",
    "ep": "press",
    "files": "*_*.csv",
    "pattern": r"(?P<object>[a-z]+)_\d\.csv",
    "labels": "labels.csv",
}


def test_overrides_equal_an_explicit_spec(tmp_path):
    folder = _recordings(tmp_path / "rec")
    expected, _ = import_csv(folder, ImportSpec(**OPTIONS))
    assert len(expected) == 3 and expected.objects["material"].tolist() == ["cork", "metal"]
    assert import_csv(folder, **OPTIONS)[0] == expected
    assert import_csv(folder, OPTIONS)[0] == expected  # a dict is read as a mapping
    partial = ImportSpec(modalities=OPTIONS["modalities"], time="t", ep="hold", files="*_*.csv", pattern="x")
    assert import_csv(folder, partial, ep="press", pattern=OPTIONS["pattern"], labels="labels.csv")[0] == expected
    assert import_csv(folder, ImportSpec(**OPTIONS), time=None, ep=None)[0] == expected  # None: not given


def test_one_spec_serves_several_importers(tmp_path):
    frame = pd.DataFrame({"trial": "a", "object": "o", "ep": "tap", "time": np.arange(5) / 10, "fx": np.arange(5.0)})
    frame.to_csv(tmp_path / "long.csv", index=False)
    spec = ImportSpec(modalities={"ft": ["fx"]}, time="time", rtol=0.01)
    trials, _ = import_table(tmp_path / "long.csv", spec)
    assert trials == import_table(tmp_path / "long.csv", modalities={"ft": ["fx"]}, time="time", rtol=0.01)[0]
    assert trials[0].signal("tap", "ft").sfreq == 10.0


def test_unknown_override_is_refused_with_the_fields(tmp_path):
    folder = _recordings(tmp_path / "rec")
    with pytest.raises(TypeError, match="'bogus' is not a field of ImportSpec") as info:
        import_csv(folder, ImportSpec(**OPTIONS), bogus=1)
    assert all(name in str(info.value) for name in ("modalities", "on_error", "topics"))
    with pytest.raises(TypeError, match="mapping"):
        ImportSpec().override(mapping="m.yaml")


def test_a_field_the_importer_does_not_read_is_refused(tmp_path):
    folder = _recordings(tmp_path / "rec")
    with pytest.raises(ImportValidationError) as info:
        import_csv(folder, ImportSpec(**OPTIONS, index_column="i"))
    assert info.value.field == "index_column" and "import_csv does not read this option" in info.value.reason
    with pytest.raises(ImportValidationError, match="import_table does not read") as info:
        import_table(tmp_path / "x.csv", modalities={"ft": ["fx"]}, pattern="x")
    assert info.value.field == "pattern"


def test_mapping_file_round_trip(tmp_path):
    spec = ImportSpec(**OPTIONS, ignore=["x"], on_error="skip")
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec.to_mapping()))
    again = ImportSpec.from_mapping(path)
    assert again == spec and again.origin == str(path)
    assert repr(spec).startswith("ImportSpec(modalities=") and "clock=" not in repr(spec)  # defaults left out


names = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_0123456789", min_size=1, max_size=8)
name_lists = st.lists(names, max_size=3)
optional = st.one_of(st.none(), names)


@st.composite
def specs(draw) -> ImportSpec:
    """Valid specs, with any combination of fields set."""
    labels = draw(
        st.one_of(
            st.none(),
            names.map(lambda n: f"{n}.csv"),
            st.fixed_dictionaries(
                {"file": names.map(lambda n: f"{n}.csv")},
                optional={"object_column": names, "columns": name_lists},
            ),
        )
    )
    fields = {
        "modalities": draw(
            st.one_of(
                st.none(),
                st.dictionaries(
                    names,
                    st.one_of(
                        name_lists,
                        st.fixed_dictionaries(
                            {"columns": name_lists}, optional={"sfreq": st.floats(0.5, 1e4), "sensor": names}
                        ),
                    ),
                    max_size=3,
                ),
            )
        ),
        "topics": draw(st.one_of(st.none(), st.dictionaries(names.map("/{}".format), names, max_size=2))),
        "sfreq": draw(st.one_of(st.none(), st.floats(1e-3, 1e5), st.integers(1, 10_000))),
        "time_unit": draw(st.sampled_from(["s", "ms", "us", "ns"])),
        "rtol": draw(st.floats(0, 1, exclude_max=True)),
        "on_error": draw(st.sampled_from(["raise", "skip"])),
        "clock": draw(st.sampled_from(["header", "bag"])),
        "pattern": draw(st.one_of(st.none(), st.sampled_from([r"(?P<object>[a-z]+)_\d+\.csv", ".*", "a|b"]))),
        "ignore": draw(name_lists),
        "meta_columns": draw(st.one_of(st.none(), name_lists)),
        "labels": labels,
        "label_columns": draw(st.one_of(st.none(), name_lists)) if labels is not None else None,
        "multilabels": (
            draw(st.one_of(st.none(), st.dictionaries(names, name_lists, max_size=2))) if labels is not None else None
        ),
    }
    for name in ("time", "ep", "ep_column", "object", "object_column", "files_table", "index_column", "ep_topic"):
        fields[name] = draw(optional)
    for name in ("trial_column", "files", "file_column"):
        fields[name] = draw(names)
    return ImportSpec(**fields)


@settings(max_examples=60, deadline=None)
@given(spec=specs())
def test_from_mapping_round_trips(spec):
    mapping = spec.to_mapping()
    assert ImportSpec.from_mapping(mapping) == spec
    assert ImportSpec.from_mapping(yaml.safe_load(yaml.safe_dump(mapping))) == spec
    every_field = {f.name: getattr(spec, f.name) for f in dataclasses.fields(spec) if f.compare}
    assert ImportSpec.from_mapping(every_field) == spec
