"""A registry of sensor specifications: channel names, units and sampling rates per stream.

A *sensor* (a BioTac, a NumaTac, a camera) delivers one or more *streams*; every stream has one
sampling rate. The BioTac, for example, reports its DC channels (PDC, TDC, TAC, E1–E19) at 100 Hz
and its vibration channel PAC at 2200 Hz (22 sub-samples per 100 Hz frame), so it has two streams.
In a :class:`~hapticlearn.Trial` each stream of each sensor instance is one *modality*, named by
convention ``"<sensor><index>"`` for the main stream and ``"<sensor><index>_<stream>"`` for the
others (``"biotac0"``, ``"biotac0_pac"``).

Users add their own sensors with :func:`register_sensor`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

__all__ = ["StreamSpec", "SensorSpec", "register_sensor", "get_sensor", "list_sensors", "channel_key"]


def channel_key(name: str) -> str:
    """A channel name compared loosely: lower case, letters and digits only, ``ele``/``electrode`` read as ``e``.

    So ``pdc``, ``P_DC`` and ``PDC`` are one channel, and ``ele1``, ``electrode_1`` and ``E1`` another.
    """
    key = re.sub(r"[^0-9a-z]", "", str(name).lower())
    return re.sub(r"^(?:electrode|ele)(?=[0-9])", "e", key)


@dataclass(frozen=True)
class StreamSpec:
    """One stream of a sensor: channels sampled together at one rate (``sfreq`` in Hz, 0 = images)."""

    ch_names: tuple[str, ...]
    units: tuple[str, ...]
    sfreq: float
    description: str = ""

    def __post_init__(self) -> None:
        if len(self.ch_names) != len(self.units):
            raise ValueError(
                f"a stream needs one unit per channel: {len(self.ch_names)} channels, {len(self.units)} units"
            )
        if len(set(self.ch_names)) != len(self.ch_names):
            raise ValueError(f"duplicate channel names in stream: {self.ch_names}")
        if self.sfreq < 0:
            raise ValueError(f"sfreq must be >= 0 Hz, got {self.sfreq}")

    def match(self, names: Sequence[str]) -> list[int | None]:
        """For each of ``names``, the index of the channel it names (by :func:`channel_key`), or ``None``."""
        keys = {channel_key(c): i for i, c in enumerate(self.ch_names)}
        return [keys.get(channel_key(n)) for n in names]


@dataclass(frozen=True)
class SensorSpec:
    """A sensor: its name, a description, the paper or product it follows, and its streams."""

    name: str
    description: str
    streams: dict[str, StreamSpec] = field(default_factory=dict)
    reference: str = ""

    def stream(self, name: str | None = None) -> StreamSpec:
        """Return stream ``name`` (the first stream when ``None``)."""
        if name is None:
            return next(iter(self.streams.values()))
        if name not in self.streams:
            raise KeyError(f"sensor {self.name!r} has no stream {name!r}; it has {sorted(self.streams)}")
        return self.streams[name]

    def stream_of(self, modality: str) -> str:
        """The stream a modality named by convention carries: ``biotac0_pac`` → ``pac``, else the first stream."""
        suffix = modality.rpartition("_")[2]
        return suffix if "_" in modality and suffix in self.streams else next(iter(self.streams))


_REGISTRY: dict[str, SensorSpec] = {}


def register_sensor(spec: SensorSpec, *, overwrite: bool = False) -> SensorSpec:
    """Add ``spec`` to the registry; refuses to replace an existing name unless ``overwrite=True``."""
    if spec.name in _REGISTRY and not overwrite:
        raise ValueError(f"sensor {spec.name!r} is already registered; pass overwrite=True to replace it")
    if not spec.streams:
        raise ValueError(f"sensor {spec.name!r} needs at least one stream")
    _REGISTRY[spec.name] = spec
    return spec


def get_sensor(name: str) -> SensorSpec:
    """Return the registered sensor ``name``."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown sensor {name!r}; registered sensors: {sorted(_REGISTRY)}") from None


def list_sensors() -> list[str]:
    """Names of all registered sensors, sorted."""
    return sorted(_REGISTRY)


def _units(unit: str, n: int) -> tuple[str, ...]:
    return (unit,) * n


_ELECTRODES = tuple(f"E{i}" for i in range(1, 20))

register_sensor(
    SensorSpec(
        "biotac",
        "SynTouch BioTac: fluid pressure, temperature, heat flow and 19 impedance electrodes.",
        {
            "dc": StreamSpec(
                ("PDC", "TDC", "TAC") + _ELECTRODES,
                _units("counts", 22),
                100.0,
                "static pressure, temperature, heat flow and electrode impedances",
            ),
            "pac": StreamSpec(
                ("PAC",),
                ("counts",),
                2200.0,
                "dynamic pressure; delivered as 22 sub-samples per 100 Hz frame",
            ),
        },
        reference="004 (PHAC-1), 001 (haptic images)",
    )
)
register_sensor(
    SensorSpec(
        "numatac",
        "SynTouch NumaTac: static and dynamic fluid pressure of a foam-filled pad.",
        {
            "dc": StreamSpec(
                ("PDC",), ("counts",), 100.0, "static pressure; P = (PDC - 238) * 12.94 Pa/bit (paper 000)"
            ),
            "pac": StreamSpec(("PAC",), ("counts",), 2200.0, "dynamic pressure (vibration), 2200 Hz as in VHAC"),
        },
        reference="000 (VHAC, Kinova arm)",
    )
)
register_sensor(
    SensorSpec(
        "nico_hand",
        "NICO three-finger hand: finger and thumb position, two motor currents, 3-axis fingertip force.",
        {
            "main": StreamSpec(
                ("finger_pos", "thumb_pos", "finger_current", "thumb_current", "force_x", "force_y", "force_z"),
                ("deg", "deg", "mA", "mA", "N", "N", "N"),
                1.0,
                "one sample per squeeze step (52 steps); index-finger and thumb motors, OptoForce dome in the thumb",
            ),
        },
        reference="003 (Kerzel et al.)",
    )
)
register_sensor(
    SensorSpec(
        "icub_hand",
        "iCub-like hand: joint encoders and fingertip taxels.",
        {
            "joints": StreamSpec(tuple(f"J{i}" for i in range(9)), _units("deg", 9), 50.0, "joint encoders"),
            "taxels": StreamSpec(tuple(f"T{i}" for i in range(60)), _units("a.u.", 60), 50.0, "fingertip taxels"),
        },
    )
)
register_sensor(
    SensorSpec(
        "optical_tactile",
        "Optical tactile camera (BathTip-like): a greyscale image of the deformed dome per touch.",
        {"image": StreamSpec((), (), 0.0, "greyscale image per touch")},
        reference="002 (Corradi et al.)",
    )
)
register_sensor(
    SensorSpec(
        "rgb_camera",
        "RGB camera: object photos (turntable or wrist camera).",
        {"image": StreamSpec((), (), 0.0, "RGB image, height x width x 3")},
        reference="000, 002",
    )
)
register_sensor(
    SensorSpec(
        "kinematics",
        "Robot kinematics: gripper aperture and vertical position of the tool frame.",
        {"main": StreamSpec(("aperture", "z"), ("m", "m"), 100.0, "gripper aperture, vertical position")},
        reference="004 (PHAC-1)",
    )
)
register_sensor(
    SensorSpec(
        "pr2_gripper",
        "PR2 parallel gripper joint: position (aperture), velocity and effort, one value per BioTac frame.",
        {
            "main": StreamSpec(
                ("position", "velocity", "effort"),
                ("m", "m/s", ""),
                100.0,
                "gripper_aperture/joint_{position,velocity,effort}; the effort unit is not documented",
            )
        },
        reference="004 (PHAC-1/PHAC-2)",
    )
)
