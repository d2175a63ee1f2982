"""Sensor profiles in mappings: ``sensor: biotac`` fills the channel names, units and rate the mapping leaves out.

The profiles are those of :mod:`hapticlearn.sensors`. Which stream a modality carries is its
``stream`` key, or the modality name's suffix by convention (``biotac0_pac`` → ``pac``), or the
sensor's first stream. Named channels (CSV or table columns, scalar message fields) are matched to
the stream's channels by name, loosely (:func:`~hapticlearn.sensors.channel_key`: ``pdc`` is
``PDC``, ``ele1`` is ``E1``); unnamed ones (array columns, NPZ arrays, array fields) are taken in
the profile's order and must be as many.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from ..sensors import StreamSpec, get_sensor, list_sensors
from ..utils import logger
from ._import_errors import ImportValidationError
from ._import_mapping import ModalitySpec


def sensor_stream(spec: ModalitySpec, where: str) -> StreamSpec | None:
    """The profile stream of ``spec`` (``None`` when it names no sensor, or one that is not registered)."""
    if not spec.sensor:
        return None
    key = f"modalities.{spec.name}"
    try:
        sensor = get_sensor(spec.sensor)
    except KeyError:
        logger.warning(
            "%s, %s.sensor: %r is not a registered sensor (%s); its channel names, units and rate are not filled",
            where,
            key,
            spec.sensor,
            ", ".join(list_sensors()),
        )
        return None
    stream_name = spec.extra.get("stream")
    if stream_name is None:
        stream_name = sensor.stream_of(spec.name)
    if not isinstance(stream_name, str) or stream_name not in sensor.streams:
        raise ImportValidationError(
            where,
            None,
            f"{key}.stream",
            f"sensor {sensor.name!r} has streams {list(sensor.streams)}, got {stream_name!r}",
        )
    stream = sensor.streams[stream_name]
    if not stream.ch_names:
        raise ImportValidationError(
            where, None, f"{key}.sensor", f"stream {stream_name!r} of {sensor.name!r} holds images, not channels"
        )
    return stream


def _listing(stream: StreamSpec) -> str:
    names = stream.ch_names
    return ", ".join(names) if len(names) <= 6 else f"{', '.join(names[:4])}, ..., {names[-1]}"


def fill_from_sensor(
    spec: ModalitySpec,
    file: str,
    *,
    n_channels: int,
    names: Sequence[str] | None,
    ch_names_given: bool,
    has_time: bool,
    fld: str = "",
) -> ModalitySpec:
    """``spec`` with the channel names, units and rate its sensor profile gives, where they were left out.

    ``names`` are the source's channel names (columns, fields), or ``None`` for unnamed channels (an
    array), which are taken in the profile's order. The rate is filled only where the mapping gives
    none and there is no time column. A channel count or name the profile does not have is an error
    naming ``file`` and ``fld``.
    """
    stream = sensor_stream(spec, file)
    if stream is None:
        return spec
    fld = fld or f"modalities.{spec.name}"
    what = f"sensor {spec.sensor!r} ({len(stream.ch_names)} channels: {_listing(stream)})"
    ch_names = list(spec.ch_names)
    if ch_names_given:
        index = stream.match(ch_names)
    else:
        index = stream.match(names) if names is not None else [None] * n_channels
        if names is not None and all(i is not None for i in index) and len(set(index)) == len(index):
            pass  # every source name is one of the profile's channels
        elif names is not None and any(i is not None for i in index):
            bad = next(n for n, i in zip(names, index) if i is None or index.count(i) > 1)
            raise ImportValidationError(
                file, None, fld, f"{bad!r} is not a channel of {what}; rename it or give ch_names"
            )
        elif n_channels != len(stream.ch_names):
            raise ImportValidationError(
                file, None, fld, f"{n_channels} channels where {what}; give ch_names, or map the right columns"
            )
        else:  # unnamed, or named unlike the profile: the profile's order
            index = list(range(n_channels))
        ch_names = [stream.ch_names[i] for i in index]
    units = spec.units
    if units is None:
        units = [stream.units[i] if i is not None else "" for i in index]
    sfreq = spec.sfreq
    if sfreq is None and not has_time and stream.sfreq > 0:
        sfreq = stream.sfreq
    return replace(spec, ch_names=ch_names, units=list(units), sfreq=sfreq)


def fill_named(modalities: Sequence[ModalitySpec], where: str, time: str | None) -> list[ModalitySpec]:
    """Fill every modality of named columns (CSV, table) from its sensor profile; errors name the mapping."""
    return [
        fill_from_sensor(
            m,
            where,
            n_channels=len(m.columns),
            names=m.columns,
            ch_names_given=m.ch_names_given,
            has_time=time is not None or m.time is not None,
        )
        for m in modalities
    ]
