"""``simulate_corpus``: a simulated corpus written shard by shard, never held in memory whole.

The object catalogue and its labels (small tables) are drawn once for the whole corpus, exactly as
:func:`~hapticlearn.sim.simulate` draws them; the objects are then cut into ``n_shards`` contiguous,
disjoint groups and each group's trials and photos are generated, written and dropped before the
next. Every trial and photo comes from the random stream keyed by (seed, stream, *global* object
position, trial), as in :func:`simulate`, so the corpus holds exactly the trials of
``simulate(preset, n_objects=..., n_trials=..., random_state=...)`` whatever ``n_shards`` is, in
shard order (within a shard, in :func:`simulate`'s order).
"""

from __future__ import annotations

import inspect
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from .._trial import Trial
from .._trialset import TrialSet
from .._version import __version__
from ._biotac import BioTacUnit, PR2Explorer
from ._labels import VHAC_MATERIALS, rate_adjectives
from ._nico import NicoSqueeze
from ._numatac import PDC_REST, KinovaGrasp
from ._objects import check_difficulty, make_objects
from ._physics import NoiseBank, SurfaceProfile, resolve_seed, trial_rng
from ._simulate import (
    _IMAGE_SIZE,
    _N_SESSIONS,
    _S_IMAGE,
    _S_SENSOR,
    _S_SESSION,
    _S_SURFACE,
    _S_TRIAL,
    PRESETS,
    SIZES,
    _session,
    _trial_id,
    check_corpus_size,
    simulate,
)
from ._vision import ObjectAppearance, TactileDome

__all__ = ["simulate_corpus", "iter_simulated_shards"]


def _photos(preset: str, objects: pd.DataFrame, first: int, seed: int) -> dict[str, dict[str, np.ndarray]]:
    """``_simulate._object_photos`` for objects at global positions ``first, first + 1, …``."""
    photos: dict[str, dict[str, np.ndarray]] = {}
    for o, (oid, row) in enumerate(objects.iterrows(), start=first):
        look = ObjectAppearance(row.to_dict(), [seed, _S_IMAGE, o, 0], size=_IMAGE_SIZE)
        views = {}
        if preset == "phac":
            for j in range(8):
                rng = trial_rng(seed, _S_IMAGE, o, j + 1)
                views[f"az{45 * j:03d}"] = look.photo(rng, azimuth=np.deg2rad(45 * j))
        elif preset == "vhac":
            for j in range(20):
                rng = trial_rng(seed, _S_IMAGE, o, j + 1)
                top = j < 16
                azimuth = np.deg2rad(90 * (j % 4) + (22.5 * (j // 4) if top else 0.0))
                views[f"view{j:02d}"] = look.photo(rng, azimuth=azimuth, top=top)
        else:
            for j in range(10):
                rng = trial_rng(seed, _S_IMAGE, o, j + 1)
                views[f"photo{j:02d}"] = look.photo(
                    rng, azimuth=rng.uniform(0, 2 * np.pi), top=bool(rng.random() < 0.3)
                )
        photos[str(oid)] = views
    return photos


def _trials(
    preset: str, objects: pd.DataFrame, first: int, n_trials: int, knobs: dict, seed: int, bank: NoiseBank | None
) -> list[Trial]:
    """The trials of ``_simulate._RUNNERS[preset]`` for objects at global positions ``first, first + 1, …``."""
    rows = [(first + o, oid, row.to_dict()) for o, (oid, row) in enumerate(objects.iterrows())]
    trials = []
    if preset == "phac":
        units = [BioTacUnit.draw(trial_rng(seed, _S_SENSOR, f)) for f in range(2)]
        sessions = {
            s: tuple(u.session(trial_rng(seed, _S_SESSION, s, f), knobs["drift"]) for f, u in enumerate(units))
            for s in range(_N_SESSIONS["phac"])
        }
        explorers = [
            PR2Explorer(
                r, SurfaceProfile(r["roughness_um"], r["texture_wavelength_mm"], trial_rng(seed, _S_SURFACE, o)), knobs
            )
            for o, _, r in rows
        ]
        for k in range(n_trials):
            for (o, oid, _), explorer in zip(rows, explorers):
                session = _session(k, n_trials, "phac")
                signals, meta = explorer.run(trial_rng(seed, _S_TRIAL, o, k), sessions[session], bank)
                meta.update({"trial_index": k, "session": session, "sensor": "biotac", "robot": "pr2"})
                trials.append(Trial(signals, trial_id=_trial_id(oid, k, n_trials), object_id=oid, meta=meta))
    elif preset == "vhac":
        rest = {
            s: PDC_REST + trial_rng(seed, _S_SESSION, s).normal(0, 3.0 * knobs["drift"], 2)
            for s in range(_N_SESSIONS["vhac"])
        }
        graspers = [KinovaGrasp(r, knobs) for _, _, r in rows]
        for k in range(n_trials):
            for (o, oid, _), grasper in zip(rows, graspers):
                session = _session(k, n_trials, "vhac")
                signals, meta = grasper.run(trial_rng(seed, _S_TRIAL, o, k), rest[session], bank)
                meta.update({"trial_index": k, "session": session, "sensor": "numatac", "robot": "kinova"})
                trials.append(Trial(signals, trial_id=_trial_id(oid, k, n_trials), object_id=oid, meta=meta))
    elif preset == "nico":
        hands = [NicoSqueeze(r, knobs) for _, _, r in rows]
        for k in range(n_trials):
            for (o, oid, _), hand in zip(rows, hands):
                signals, meta = hand.run(trial_rng(seed, _S_TRIAL, o, k))
                meta.update({"trial_index": k, "experimenter": k % _N_SESSIONS["nico"], "sensor": "nico_hand"})
                trials.append(Trial(signals, trial_id=_trial_id(oid, k, n_trials), object_id=oid, meta=meta))
    else:
        for o, oid, r in rows:
            dome = TactileDome(r, r["category"], size=_IMAGE_SIZE)
            for k in range(n_trials):
                image, feature = dome.touch(trial_rng(seed, _S_TRIAL, o, k), knobs["noise"])
                meta = {"trial_index": k, "contact_feature": feature, "sensor": "optical_tactile"}
                trials.append(
                    Trial({}, trial_id=_trial_id(oid, k, n_trials), object_id=oid, images={"tactile": image}, meta=meta)
                )
    return trials


def iter_simulated_shards(
    preset: str,
    n_shards: int,
    *,
    n_objects: int | None = None,
    n_trials: int | None = None,
    size: str = "default",
    difficulty: str | None = None,
    random_state: int | None = 0,
) -> Iterator[TrialSet]:
    """The shards of a simulated corpus, generated one at a time (arguments as :func:`simulate_corpus`).

    Arguments are checked now; each shard is generated when the iterator reaches it.
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {list(PRESETS)}, got {preset!r}")
    if size not in SIZES[preset]:
        raise ValueError(f"size must be one of {list(SIZES[preset])}, got {size!r}")
    if difficulty is None:  # simulate's own default, whatever it is
        difficulty = inspect.signature(simulate).parameters["difficulty"].default
    knobs = check_difficulty(difficulty)
    if difficulty == "calibrated" and preset != "phac":  # as simulate: only PHAC is calibrated against real data
        knobs = check_difficulty("medium")
    seed = resolve_seed(random_state)
    default_objects, default_trials = SIZES[preset][size]
    n_objects = default_objects if n_objects is None else n_objects
    n_trials = default_trials if n_trials is None else n_trials
    check_corpus_size(n_objects, n_trials)
    if isinstance(n_shards, bool) or not isinstance(n_shards, (int, np.integer)) or n_shards < 1:
        raise ValueError(f"n_shards must be an integer >= 1, got {n_shards!r}")
    if n_shards > n_objects:
        raise ValueError(f"n_shards={n_shards} is more than n_objects={n_objects}; each shard holds whole objects")
    n_objects, n_trials = int(n_objects), int(n_trials)
    objects = make_objects(n_objects, kind=preset, difficulty=difficulty, random_state=seed)
    multilabels = {}
    if preset == "phac":
        multilabels["adjectives"] = rate_adjectives(objects, rater_noise=knobs["raters"], random_state=seed)
    elif preset == "vhac":
        multilabels["materials"] = rate_adjectives(
            objects, adjectives=VHAC_MATERIALS, rater_noise=knobs["raters"], random_state=seed
        )
    provenance = {
        "source": "hapticlearn.sim.simulate",
        "preset": preset,
        "size": size,
        "difficulty": difficulty,
        "random_state": str(seed),
        "n_objects": str(n_objects),
        "n_trials": str(n_trials),
        "hapticlearn_version": __version__,
        "licence": "synthetic; CC0",
        "n_shards": str(int(n_shards)),
    }
    return _generate(preset, objects, multilabels, provenance, int(n_shards), n_trials, knobs, seed)


def _generate(
    preset: str,
    objects: pd.DataFrame,
    multilabels: dict[str, pd.DataFrame],
    provenance: dict[str, str],
    n_shards: int,
    n_trials: int,
    knobs: dict,
    seed: int,
) -> Iterator[TrialSet]:
    bank = NoiseBank(seed) if preset in ("phac", "vhac") else None
    for positions in np.array_split(np.arange(len(objects)), n_shards):
        first = int(positions[0])
        part = objects.iloc[positions]
        trials = _trials(preset, part, first, n_trials, knobs, seed, bank)
        photos = _photos(preset, part, first, seed) if preset != "nico" else {}
        ids = set(part.index)
        yield TrialSet(
            trials,
            objects=part,
            multilabels={k: v.loc[[o for o in v.index if o in ids]] for k, v in multilabels.items()},
            object_images=photos,
            provenance=provenance,
        )


def simulate_corpus(
    preset: str,
    folder: str | Path,
    n_shards: int,
    *,
    n_objects: int | None = None,
    n_trials: int | None = None,
    size: str = "default",
    difficulty: str | None = None,
    random_state: int | None = 0,
    overwrite: bool = False,
    compression: str | None = "default",
    verbose: bool | None = None,
) -> Path:
    """Simulate a corpus into ``folder``: ``n_shards`` HDF5 shards and ``corpus.json``, one shard in memory at a time.

    Parameters are those of :func:`~hapticlearn.sim.simulate` (``difficulty=None``: its default),
    plus ``folder``, ``n_shards`` (shards hold disjoint, contiguous groups of whole objects, at most
    ``n_objects`` shards), ``overwrite`` and ``compression`` (as :func:`~hapticlearn.io.write_corpus`).
    The corpus holds the same trials, labels and photos as ``simulate(...)`` with the same arguments,
    whatever ``n_shards``; only the trial order (shard by shard) and the provenance entry ``n_shards`` differ.

    Returns
    -------
    Path
        The manifest ``folder/corpus.json``; open the corpus with ``read_trialset(folder)``.

    Examples
    --------
    >>> import tempfile
    >>> from hapticlearn import read_trialset
    >>> folder = tempfile.mkdtemp() + "/corpus"
    >>> _ = simulate_corpus("nico", folder, 4, size="tiny", random_state=0)
    >>> corpus = read_trialset(folder)
    >>> len(corpus), corpus.n_shards
    (128, 4)
    """
    from ..io import write_corpus

    folder = Path(folder)
    shards = iter_simulated_shards(
        preset,
        n_shards,
        n_objects=n_objects,
        n_trials=n_trials,
        size=size,
        difficulty=difficulty,
        random_state=random_state,
    )
    return write_corpus(shards, folder, overwrite=overwrite, compression=compression, verbose=verbose)
