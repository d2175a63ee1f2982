"""Sensor profiles as the importers use them: loose channel names, streams by convention, filling rules."""

from __future__ import annotations

import pytest

from hapticlearn.io import ImportValidationError
from hapticlearn.io._import_mapping import ModalitySpec
from hapticlearn.io._import_sensors import fill_from_sensor
from hapticlearn.sensors import channel_key, get_sensor


@pytest.mark.parametrize(
    ("name", "key"), [("PDC", "pdc"), ("p_dc", "pdc"), ("ele7", "e7"), ("Electrode_19", "e19"), ("E 1", "e1")]
)
def test_channel_key(name, key):
    assert channel_key(name) == key


def test_streams_by_convention_and_matching():
    biotac = get_sensor("biotac")
    assert biotac.stream_of("biotac0") == "dc" and biotac.stream_of("biotac1_pac") == "pac"
    assert biotac.stream_of("left_hand") == "dc"  # a suffix that names no stream
    assert biotac.stream("dc").match(["tac", "ele19", "x"]) == [2, 21, None]
    assert len(biotac.stream("dc").ch_names) == 22 and get_sensor("numatac").stream("dc").ch_names == ("PDC",)


def _spec(**kw) -> ModalitySpec:
    base = {"name": "biotac0", "columns": ["a"], "ch_names": ["a"], "sensor": "biotac"}
    return ModalitySpec(**{**base, **kw})


def test_fill_rules():
    filled = fill_from_sensor(
        _spec(columns=["pdc", "e2"], ch_names=["pdc", "e2"]),
        "m.yaml",
        n_channels=2,
        names=["pdc", "e2"],
        ch_names_given=False,
        has_time=False,
    )
    assert (filled.ch_names, filled.units, filled.sfreq) == (["PDC", "E2"], ["counts", "counts"], 100.0)
    timed = fill_from_sensor(_spec(), "m.yaml", n_channels=22, names=None, ch_names_given=False, has_time=True)
    assert timed.sfreq is None and timed.ch_names[-1] == "E19"  # the rate comes from the timestamps
    own = fill_from_sensor(
        _spec(ch_names=["PDC", "mine"], sfreq=50.0),
        "m.yaml",
        n_channels=2,
        names=None,
        ch_names_given=True,
        has_time=False,
    )
    assert (own.ch_names, own.units, own.sfreq) == (["PDC", "mine"], ["counts", ""], 50.0)
    with pytest.raises(ImportValidationError, match="'pdc' is not a channel of sensor 'biotac'") as info:
        fill_from_sensor(_spec(), "f.csv", n_channels=2, names=["pdc", "pdc"], ch_names_given=False, has_time=False)
    assert (info.value.file, info.value.field) == ("f.csv", "modalities.biotac0")
