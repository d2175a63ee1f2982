"""``hapticlearn.utils._yaml.load_yaml``: plain data round-trips; tags, bombs and broken text give one ConfigError."""

from __future__ import annotations

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from hapticlearn.utils._yaml import MAX_YAML_ALIASES, MAX_YAML_DEPTH, ConfigError, load_yaml

plain = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=10),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12,
)


@settings(max_examples=150, derandomize=True, database=None, deadline=None)
@given(data=plain)
def test_plain_data_round_trips(data):
    assert load_yaml("c.yaml", text=yaml.safe_dump(data)) == data


@settings(max_examples=300, derandomize=True, database=None, deadline=None)
@given(text=st.text(alphabet="ab:-[]{}&*!|>'\"#\n\t %@`,?.0", max_size=60))
def test_any_text_loads_or_gives_one_config_error(text):
    try:
        load_yaml("c.yaml", text=text)
    except ConfigError as err:
        assert str(err).startswith("c.yaml") and "\n" not in str(err)


def test_aliases_within_the_budget_load_shared_values():
    text = "a: &a {n: 1}\nb: [" + ", ".join(["*a"] * MAX_YAML_ALIASES) + "]\n"
    assert load_yaml("c.yaml", text=text)["b"] == [{"n": 1}] * MAX_YAML_ALIASES
    with pytest.raises(ConfigError, match=rf"c.yaml:2:\d+: more than {MAX_YAML_ALIASES} aliases"):
        load_yaml("c.yaml", text=text.replace("]\n", ", *a]\n"))


def test_nesting_at_the_limit_loads():
    depth = MAX_YAML_DEPTH - 1  # the top-level mapping is one level
    assert load_yaml("c.yaml", text="a: " + "[" * depth + "]" * depth)["a"] is not None
    with pytest.raises(ConfigError, match=f"nested deeper than {MAX_YAML_DEPTH}"):
        load_yaml("c.yaml", text="a: " + "[" * (depth + 1) + "]" * (depth + 1))


def test_billion_laughs_is_refused_before_it_is_expanded():
    text = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 9)}]\n" for i in range(8))
    assert len(text) < 1100
    with pytest.raises(ConfigError, match="aliases expand to more than 100000 values"):
        load_yaml("c.yaml", text=text)


@pytest.mark.parametrize(
    "text, match",
    [
        ("x: !!python/object/apply:os.system ['touch pwned']\n", r"c.yaml:1:4: tag 'tag:yaml.org,2002:python/object/"),
        ("x: !!python/name:os.system\n", "nothing was run"),
        ("x: !!binary aGk=\n", "tag 'tag:yaml.org,2002:binary' is not allowed"),
        ("x: !!set {a, b}\n", "tag 'tag:yaml.org,2002:set' is not allowed"),
        ("a: 1\nb: 2\na: 3\n", r"c.yaml:3:1: key 'a' given twice \(first on line 1\)"),
        ("a: &a [*a]\n", "an alias refers to a node that contains it"),
        ("a: *nope\n", r"c.yaml:1:4: not valid YAML: found undefined alias"),
        ("a: 'open\n", "not valid YAML"),
    ],
)
def test_refused_documents_name_file_line_and_column(text, match, tmp_path):
    with pytest.raises(ConfigError, match=match):
        load_yaml("c.yaml", text=text)
    (tmp_path / "c.yaml").write_text(text)
    with pytest.raises(ConfigError, match=str(tmp_path / "c.yaml")):
        load_yaml(tmp_path / "c.yaml")


def test_files_missing_too_big_or_not_utf8(tmp_path, monkeypatch):
    from hapticlearn.utils import _yaml

    with pytest.raises(FileNotFoundError, match="config file .*absent.yaml not found"):
        load_yaml(tmp_path / "absent.yaml")
    (tmp_path / "b.yaml").write_bytes(b"a: caf\xe9\n")
    with pytest.raises(ConfigError, match=r"b.yaml: not UTF-8 text \(byte 6: 0xe9\)"):
        load_yaml(tmp_path / "b.yaml")
    monkeypatch.setattr(_yaml, "MAX_YAML_BYTES", 4)
    with pytest.raises(ConfigError, match="b.yaml: 8 bytes; a config may have at most 4"):
        load_yaml(tmp_path / "b.yaml")
