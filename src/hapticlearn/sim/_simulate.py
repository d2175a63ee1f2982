"""``simulate``: whole synthetic corpora shaped like PHAC-2, VHAC, NICO's squeeze set and VT60."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .._trial import Trial
from .._trialset import TrialSet
from .._version import __version__
from ..utils import progress
from ._biotac import BioTacUnit, PR2Explorer
from ._labels import VHAC_MATERIALS, rate_adjectives
from ._nico import NicoSqueeze
from ._numatac import PDC_REST, KinovaGrasp
from ._objects import DEFAULT_DIFFICULTY, check_difficulty, make_objects
from ._physics import NoiseBank, SurfaceProfile, resolve_seed, trial_rng
from ._vision import ObjectAppearance, TactileDome

__all__ = ["simulate", "check_corpus_size", "PRESETS", "SIZES", "MAX_OBJECTS", "MAX_TRIALS_PER_OBJECT", "MAX_TRIALS"]

PRESETS = ("phac", "vhac", "nico", "vt")
#: (n_objects, n_trials per object) of each size preset.
SIZES = {
    "phac": {"tiny": (16, 3), "default": (60, 10), "large": (200, 10)},
    "vhac": {"tiny": (22, 3), "default": (22, 20), "large": (110, 20)},
    "nico": {"tiny": (16, 8), "default": (16, 100), "large": (64, 100)},
    "vt": {"tiny": (20, 4), "default": (60, 11), "large": (60, 30)},
}
#: Limits on a simulated corpus, checked before anything is generated (the ``large`` presets are far below them).
MAX_OBJECTS = 10_000
MAX_TRIALS_PER_OBJECT = 10_000
MAX_TRIALS = 200_000
_IMAGE_SIZE = 64


def check_corpus_size(n_objects: int | None = None, n_trials: int | None = None) -> None:
    """Refuse an object or trial count that is not an integer >= 1 or is beyond :data:`MAX_OBJECTS`,
    :data:`MAX_TRIALS_PER_OBJECT` or :data:`MAX_TRIALS` in all, naming the field, its value and the limit."""
    for name, value, limit in (("n_objects", n_objects, MAX_OBJECTS), ("n_trials", n_trials, MAX_TRIALS_PER_OBJECT)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{name} must be an integer, got {value!r}")
        if value < 1:
            raise ValueError(f"{name} must be >= 1, got {value}")
        if value > limit:
            raise ValueError(f"{name} = {value:,} is above the limit of {limit:,}")
    if n_objects is not None and n_trials is not None and n_objects * n_trials > MAX_TRIALS:
        raise ValueError(f"n_objects × n_trials = {n_objects * n_trials:,} trials is above the limit of {MAX_TRIALS:,}")


_N_SESSIONS = {"phac": 3, "vhac": 2, "nico": 5, "vt": 2}
# random streams: objects 1, surface 3, trials 5, sensors 7, sessions 8, images 9
_S_SURFACE, _S_TRIAL, _S_SENSOR, _S_SESSION, _S_IMAGE = 3, 5, 7, 8, 9


def _session(k: int, n_trials: int, preset: str) -> int:
    return k * _N_SESSIONS[preset] // max(n_trials, 1)


def _trial_id(object_id: str, k: int, n_trials: int) -> str:
    return f"{object_id}_{k + 1:0{max(2, len(str(n_trials)))}d}"


def _object_photos(preset: str, objects: pd.DataFrame, seed: int, first: int = 0) -> dict[str, dict[str, np.ndarray]]:
    """Photos of ``objects``, the first at global object position ``first`` (its random streams' key)."""
    photos: dict[str, dict[str, np.ndarray]] = {}
    for o, (oid, row) in enumerate(objects.iterrows(), start=first):
        look = ObjectAppearance(row.to_dict(), [seed, _S_IMAGE, o, 0], size=_IMAGE_SIZE)
        views = {}
        if preset == "phac":  # 8 turntable angles
            for j in range(8):
                rng = trial_rng(seed, _S_IMAGE, o, j + 1)
                views[f"az{45 * j:03d}"] = look.photo(rng, azimuth=np.deg2rad(45 * j))
        elif preset == "vhac":  # 4 poses × 4 rotations from above, then 4 rotations obliquely
            for j in range(20):
                rng = trial_rng(seed, _S_IMAGE, o, j + 1)
                top = j < 16
                azimuth = np.deg2rad(90 * (j % 4) + (22.5 * (j // 4) if top else 0.0))
                views[f"view{j:02d}"] = look.photo(rng, azimuth=azimuth, top=top)
        else:  # vt: 10 photos from random angles
            for j in range(10):
                rng = trial_rng(seed, _S_IMAGE, o, j + 1)
                views[f"photo{j:02d}"] = look.photo(
                    rng, azimuth=rng.uniform(0, 2 * np.pi), top=bool(rng.random() < 0.3)
                )
        photos[str(oid)] = views
    return photos


def _phac_trials(objects, n_trials, knobs, seed, verbose, first=0) -> list[Trial]:
    base_units = [BioTacUnit.draw(trial_rng(seed, _S_SENSOR, f)) for f in range(2)]
    sessions = {
        s: tuple(u.session(trial_rng(seed, _S_SESSION, s, f), knobs["drift"]) for f, u in enumerate(base_units))
        for s in range(_N_SESSIONS["phac"])
    }
    explorers = [
        PR2Explorer(
            row.to_dict(),
            SurfaceProfile(row["roughness_um"], row["texture_wavelength_mm"], trial_rng(seed, _S_SURFACE, o)),
            knobs,
        )
        for o, (_, row) in enumerate(objects.iterrows(), start=first)
    ]
    bank = NoiseBank(seed)
    jobs = [(o, k) for k in range(n_trials) for o in range(len(objects))]  # rounds over the objects, as PHAC-2 ran
    trials = []
    for o, k in progress(jobs, desc="simulating PHAC trials", verbose=verbose):
        session = _session(k, n_trials, "phac")
        signals, meta = explorers[o].run(trial_rng(seed, _S_TRIAL, first + o, k), sessions[session], bank)
        oid = objects.index[o]
        meta.update({"trial_index": k, "session": session, "sensor": "biotac", "robot": "pr2"})
        trials.append(Trial(signals, trial_id=_trial_id(oid, k, n_trials), object_id=oid, meta=meta))
    return trials


def _vhac_trials(objects, n_trials, knobs, seed, verbose, first=0) -> list[Trial]:
    rest = {
        s: PDC_REST + trial_rng(seed, _S_SESSION, s).normal(0, 3.0 * knobs["drift"], 2)
        for s in range(_N_SESSIONS["vhac"])
    }
    graspers = [KinovaGrasp(row.to_dict(), knobs) for _, row in objects.iterrows()]
    bank = NoiseBank(seed)
    trials = []
    jobs = [(o, k) for k in range(n_trials) for o in range(len(objects))]
    for o, k in progress(jobs, desc="simulating VHAC grasps", verbose=verbose):
        session = _session(k, n_trials, "vhac")
        signals, meta = graspers[o].run(trial_rng(seed, _S_TRIAL, first + o, k), rest[session], bank)
        oid = objects.index[o]
        meta.update({"trial_index": k, "session": session, "sensor": "numatac", "robot": "kinova"})
        trials.append(Trial(signals, trial_id=_trial_id(oid, k, n_trials), object_id=oid, meta=meta))
    return trials


def _nico_trials(objects, n_trials, knobs, seed, verbose, first=0) -> list[Trial]:
    hands = [NicoSqueeze(row.to_dict(), knobs) for _, row in objects.iterrows()]
    trials = []
    jobs = [(o, k) for k in range(n_trials) for o in range(len(objects))]
    for o, k in progress(jobs, desc="simulating NICO squeezes", verbose=verbose):
        signals, meta = hands[o].run(trial_rng(seed, _S_TRIAL, first + o, k))
        oid = objects.index[o]
        meta.update({"trial_index": k, "experimenter": k % _N_SESSIONS["nico"], "sensor": "nico_hand"})
        trials.append(Trial(signals, trial_id=_trial_id(oid, k, n_trials), object_id=oid, meta=meta))
    return trials


def _vt_trials(objects, n_trials, knobs, seed, verbose, first=0) -> list[Trial]:
    domes = [TactileDome(row.to_dict(), row["category"], size=_IMAGE_SIZE) for _, row in objects.iterrows()]
    trials = []
    jobs = [(o, k) for o in range(len(objects)) for k in range(n_trials)]
    for o, k in progress(jobs, desc="simulating VT touches", verbose=verbose):
        image, feature = domes[o].touch(trial_rng(seed, _S_TRIAL, first + o, k), knobs["noise"])
        oid = objects.index[o]
        meta = {"trial_index": k, "contact_feature": feature, "sensor": "optical_tactile"}
        trials.append(
            Trial({}, trial_id=_trial_id(oid, k, n_trials), object_id=oid, images={"tactile": image}, meta=meta)
        )
    return trials


#: Trials of a group of objects: ``runner(objects, n_trials, knobs, seed, verbose, first)``, where ``first`` is
#: the global position of the group's first object (the key of its random streams), so a corpus simulated
#: in groups of objects (``simulate_corpus``) holds the trials of one ``simulate`` call.
_RUNNERS = {"phac": _phac_trials, "vhac": _vhac_trials, "nico": _nico_trials, "vt": _vt_trials}


def simulate(
    preset: str,
    *,
    n_objects: int | None = None,
    n_trials: int | None = None,
    size: str = "default",
    difficulty: str = DEFAULT_DIFFICULTY,
    random_state: int | None = 0,
    verbose: bool | None = None,
) -> TrialSet:
    """Generate a synthetic corpus shaped like one of the papers' datasets.

    Parameters
    ----------
    preset : {"phac", "vhac", "nico", "vt"}
        ``"phac"``: PR2 with two BioTacs, EPs ``tap``, ``squeeze``, ``hold``, ``slow_slide``,
        ``fast_slide``; modalities ``biotac0/1`` (PDC, TDC, TAC, E1–E19 at 100 Hz),
        ``biotac0/1_pac`` (2200 Hz), ``gripper`` (aperture, z); PHAC-2's 24 adjectives in
        ``multilabels["adjectives"]``; 8 turntable photos per object.
        ``"vhac"``: Kinova with two NumaTacs, EP ``grasp``, modalities ``numatac0/1`` (PDC, 100 Hz)
        and ``numatac0/1_pac`` (2200 Hz); 20 wrist-camera views per object; ``multilabels["materials"]``.
        ``"nico"``: NICO hand, EP ``squeeze``, modality ``nico_hand`` (7 channels × 52 steps).
        ``"vt"``: one optical tactile image ``tactile`` per trial, 10 photos per object; ``category``
        is the class and ``name`` the instance.
    n_objects, n_trials : int, optional
        Override the size preset's numbers of objects and trials per object.
    size : {"tiny", "default", "large"}
        ``tiny`` is for tests (about a second), ``default`` the paper's size (PHAC-2: 60 objects
        × 10 trials), ``large`` for benchmarks.
    difficulty : {"calibrated", "easy", "medium", "hard"}
        Scales object spread within a family, sensor noise and drift, placement variation and
        rater noise; ``calibrated`` (the default) adds the nuisance measured against the real corpora
        (per-trial contact stiffness and force variation, surface heterogeneity, the finger's thermal
        history, overlapping grades; :data:`~hapticlearn.sim.DIFFICULTIES` documents each knob). The
        old default was ``medium``. Only ``phac`` has real raw recordings to calibrate against: for
        ``vhac``, ``nico`` and ``vt``, ``calibrated`` is ``medium``.
    random_state : int, optional
        Seed; the same seed gives byte-identical arrays.
    verbose : bool, optional
        Show a progress bar (default: when logging at INFO on a terminal).

    Returns
    -------
    TrialSet
    """
    catalogue = make_catalogue(preset, n_objects, n_trials, size, difficulty, random_state)
    trials = _RUNNERS[preset](catalogue.objects, catalogue.n_trials, catalogue.knobs, catalogue.seed, verbose)
    photos = _object_photos(preset, catalogue.objects, catalogue.seed) if preset != "nico" else {}
    return TrialSet(trials, objects=catalogue.objects, multilabels=catalogue.multilabels, object_images=photos,
                    provenance=catalogue.provenance)


@dataclass(frozen=True)
class Catalogue:
    """What :func:`simulate` draws before any trial: the checked knobs and seed, the object table and its labels."""

    preset: str
    n_trials: int
    knobs: dict
    seed: int
    objects: pd.DataFrame
    multilabels: dict[str, pd.DataFrame]
    provenance: dict[str, str]


def make_catalogue(preset: str, n_objects: int | None, n_trials: int | None, size: str, difficulty: str,
                   random_state: int | None) -> Catalogue:
    """Check :func:`simulate`'s arguments and draw the object catalogue and its labels (small tables)."""
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {list(PRESETS)}, got {preset!r}")
    if size not in SIZES[preset]:
        raise ValueError(f"size must be one of {list(SIZES[preset])}, got {size!r}")
    knobs = check_difficulty(difficulty)
    if difficulty == "calibrated" and preset != "phac":  # only PHAC has real raw recordings to calibrate against
        knobs = check_difficulty("medium")
    seed = resolve_seed(random_state)
    default_objects, default_trials = SIZES[preset][size]
    n_objects = default_objects if n_objects is None else n_objects
    n_trials = default_trials if n_trials is None else n_trials
    check_corpus_size(n_objects, n_trials)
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
        "n_objects": str(len(objects)),
        "n_trials": str(n_trials),
        "hapticlearn_version": __version__,
        "licence": "synthetic; CC0",
    }
    return Catalogue(preset, n_trials, knobs, seed, objects, multilabels, provenance)
