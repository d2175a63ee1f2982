"""`Signal` and `Trial`: one exploration of one object, per exploratory procedure and modality."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

__all__ = ["Signal", "Trial", "LazyArray", "check_name"]


class LazyArray(Protocol):
    """Anything with a ``shape``, a ``dtype`` and a ``load()`` that returns the array (read on demand)."""

    shape: tuple[int, ...]
    dtype: np.dtype

    def load(self) -> np.ndarray: ...


def _materialise(data: np.ndarray | LazyArray) -> np.ndarray:
    return data if isinstance(data, np.ndarray) else data.load()


def check_name(name: str, what: str) -> str:
    """Refuse names that cannot be HDF5 group names (empty, containing ``/``, or not a string)."""
    if not isinstance(name, str) or not name or "/" in name or "\x00" in name or name in {".", ".."}:
        raise ValueError(f"invalid {what} name {name!r}: names must be non-empty strings without '/' or NUL")
    return name


class Signal:
    """A ``(n_channels, n_samples)`` recording of one modality during one EP, at one sampling rate.

    Parameters
    ----------
    data : array of shape (n_channels, n_samples) or a lazy array
        The samples. A 1-D array is taken as one channel. Lazy arrays (from a file opened with
        ``preload=False``) are read when :attr:`data` is accessed.
    sfreq : float
        Sampling rate in Hz.
    ch_names : sequence of str
        One name per channel.
    units : sequence of str, optional
        One unit per channel (``"counts"``, ``"N"``…); empty strings when unknown.
    sensor : str, optional
        Name of the sensor in :mod:`hapticlearn.sensors` that produced it.
    """

    __slots__ = ("_data", "sfreq", "ch_names", "units", "sensor")

    def __init__(
        self,
        data: np.ndarray | LazyArray,
        sfreq: float,
        ch_names: tuple[str, ...] | list[str],
        units: tuple[str, ...] | list[str] | None = None,
        sensor: str = "",
    ) -> None:
        if isinstance(data, np.ndarray) or not hasattr(data, "load"):
            data = np.asarray(data, dtype=float)
            if data.ndim == 1:
                data = data[np.newaxis, :]
        if len(data.shape) != 2:
            raise ValueError(f"signal data must be 2-D (n_channels, n_samples), got shape {data.shape}")
        ch_names = tuple(str(c) for c in ch_names)
        if len(ch_names) != data.shape[0]:
            raise ValueError(f"{data.shape[0]} channels in the data but {len(ch_names)} channel names {ch_names}")
        if len(set(ch_names)) != len(ch_names):
            raise ValueError(f"duplicate channel names {ch_names}")
        units = tuple(str(u) for u in units) if units is not None else ("",) * len(ch_names)
        if len(units) != len(ch_names):
            raise ValueError(f"{len(ch_names)} channels but {len(units)} units")
        sfreq = float(sfreq)
        if not np.isfinite(sfreq) or sfreq <= 0:
            raise ValueError(f"sfreq must be a positive number of Hz, got {sfreq}")
        self._data = data
        self.sfreq = sfreq
        self.ch_names = ch_names
        self.units = units
        self.sensor = str(sensor)
        if "\x00" in self.sensor:
            raise ValueError(f"sensor name {sensor!r} contains a NUL character")

    @property
    def data(self) -> np.ndarray:
        """The samples, shape ``(n_channels, n_samples)`` (read from disk if lazy)."""
        return _materialise(self._data)

    @property
    def is_loaded(self) -> bool:
        """Whether the samples are in memory (``False`` for a lazy array not yet read)."""
        return isinstance(self._data, np.ndarray)

    @property
    def shape(self) -> tuple[int, int]:
        """``(n_channels, n_samples)``, known without reading lazy data."""
        return tuple(self._data.shape)  # type: ignore[return-value]

    @property
    def n_channels(self) -> int:
        """Number of channels."""
        return self.shape[0]

    @property
    def n_samples(self) -> int:
        """Number of samples per channel."""
        return self.shape[1]

    @property
    def duration(self) -> float:
        """Length in seconds."""
        return self.n_samples / self.sfreq

    def load(self) -> Signal:
        """Return a copy whose data lives in memory."""
        return Signal(self.data, self.sfreq, self.ch_names, self.units, self.sensor)

    def pick(self, ch_names: list[str] | tuple[str, ...]) -> Signal:
        """Return a new signal with only ``ch_names``, in that order."""
        missing = [c for c in ch_names if c not in self.ch_names]
        if missing:
            raise KeyError(f"channels {missing} not in signal; available: {list(self.ch_names)}")
        idx = [self.ch_names.index(c) for c in ch_names]
        return Signal(self.data[idx], self.sfreq, tuple(ch_names), tuple(self.units[i] for i in idx), self.sensor)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Signal):
            return NotImplemented
        return (
            self.sfreq == other.sfreq
            and self.ch_names == other.ch_names
            and self.units == other.units
            and self.sensor == other.sensor
            and self.shape == other.shape
            and np.array_equal(self.data, other.data)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"<Signal | {self.n_channels} ch × {self.n_samples} samples @ {self.sfreq:g} Hz>"


_META_TYPES = (str, int, float, bool, np.integer, np.floating, np.bool_)


class Trial:
    """One exploration of one object: signals per EP and modality, optional images, metadata.

    Parameters
    ----------
    signals : mapping of str to mapping of str to Signal
        ``signals[ep][modality]``, for example ``signals["squeeze"]["biotac0"]``.
    trial_id : str
        Unique within a dataset.
    object_id : str
        The object explored; object-level labels are joined through it.
    images : mapping of str to array, optional
        Images taken during this trial (an optical tactile image per touch, a wrist-camera frame),
        each ``(height, width)`` or ``(height, width, channels)``; may be lazy.
    meta : mapping of str to scalar, optional
        Further metadata (object name, trial index, sensor, finger, session…): strings, numbers, bools.
    """

    __slots__ = ("signals", "trial_id", "object_id", "images", "meta")

    def __init__(
        self,
        signals: Mapping[str, Mapping[str, Signal]],
        *,
        trial_id: str,
        object_id: str,
        images: Mapping[str, np.ndarray | LazyArray] | None = None,
        meta: Mapping[str, Any] | None = None,
    ) -> None:
        self.trial_id = str(trial_id)
        if not self.trial_id or "\x00" in self.trial_id:
            raise ValueError(f"trial_id must be a non-empty string without NUL characters, got {trial_id!r}")
        self.object_id = str(object_id)
        if not self.object_id or "\x00" in self.object_id:
            raise ValueError(
                f"trial {self.trial_id!r}: object_id must be a non-empty string without NUL, got {object_id!r}"
            )
        self.signals: dict[str, dict[str, Signal]] = {}
        for ep, mods in signals.items():
            check_name(ep, f"trial {self.trial_id!r}: EP")
            self.signals[ep] = {}
            for mod, sig in mods.items():
                check_name(mod, f"trial {self.trial_id!r}, EP {ep!r}: modality")
                if not isinstance(sig, Signal):
                    raise TypeError(
                        f"trial {self.trial_id!r}, EP {ep!r}, modality {mod!r}: expected a Signal, "
                        f"got {type(sig).__name__}"
                    )
                self.signals[ep][mod] = sig
        self.images: dict[str, np.ndarray | LazyArray] = {}
        for name, img in (images or {}).items():
            check_name(name, f"trial {self.trial_id!r}: image")
            if isinstance(img, np.ndarray) or not hasattr(img, "load"):
                img = np.asarray(img)
            if len(img.shape) not in (2, 3):
                raise ValueError(
                    f"trial {self.trial_id!r}, image {name!r}: expected (height, width[, channels]), "
                    f"got shape {img.shape}"
                )
            self.images[name] = img
        self.meta: dict[str, Any] = {}
        for key, value in (meta or {}).items():
            if key in {"trial_id", "object_id"}:
                raise ValueError(f"trial {self.trial_id!r}: meta key {key!r} is reserved")
            if not isinstance(value, _META_TYPES):
                raise TypeError(
                    f"trial {self.trial_id!r}, meta {key!r}: values must be str, int, float or bool, "
                    f"got {type(value).__name__}"
                )
            self.meta[str(key)] = value.item() if isinstance(value, np.generic) else value

    @property
    def eps(self) -> list[str]:
        """The exploratory procedures recorded, in insertion order."""
        return list(self.signals)

    def modalities(self, ep: str | None = None) -> list[str]:
        """Modalities recorded in ``ep`` (in any EP when ``None``), in insertion order."""
        if ep is not None:
            return list(self._ep(ep))
        seen: dict[str, None] = {}
        for mods in self.signals.values():
            seen.update(dict.fromkeys(mods))
        return list(seen)

    def _ep(self, ep: str) -> dict[str, Signal]:
        if ep not in self.signals:
            raise KeyError(f"trial {self.trial_id!r} has no EP {ep!r}; it has {self.eps}")
        return self.signals[ep]

    def signal(self, ep: str, modality: str) -> Signal:
        """The signal of ``modality`` during ``ep``."""
        mods = self._ep(ep)
        if modality not in mods:
            raise KeyError(f"trial {self.trial_id!r}, EP {ep!r} has no modality {modality!r}; it has {list(mods)}")
        return mods[modality]

    def image(self, name: str) -> np.ndarray:
        """Image ``name`` as an array (read from disk if lazy)."""
        if name not in self.images:
            raise KeyError(f"trial {self.trial_id!r} has no image {name!r}; it has {list(self.images)}")
        return _materialise(self.images[name])

    def load(self) -> Trial:
        """Return a copy with every signal and image in memory."""
        return Trial(
            {ep: {m: s.load() for m, s in mods.items()} for ep, mods in self.signals.items()},
            trial_id=self.trial_id,
            object_id=self.object_id,
            images={k: _materialise(v) for k, v in self.images.items()},
            meta=dict(self.meta),
        )

    def plot(self, **kwargs: Any):
        """Draw the trial: a panel row per EP, modalities on their own time axes and rates.

        Keyword arguments go to :func:`hapticlearn.plotting.plot_trial`; returns the matplotlib Figure.
        """
        from .plotting import plot_trial

        return plot_trial(self, **kwargs)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trial):
            return NotImplemented
        return (
            self.trial_id == other.trial_id
            and self.object_id == other.object_id
            and self.meta == other.meta
            and self.signals == other.signals
            and self.images.keys() == other.images.keys()
            and all(np.array_equal(self.image(k), other.image(k)) for k in self.images)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"<Trial {self.trial_id!r} | object {self.object_id!r} | EPs {self.eps} | "
            f"{len(self.modalities())} modalities | {len(self.images)} images>"
        )
