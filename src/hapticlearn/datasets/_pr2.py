"""``pr2-biotac-hold-6obj``: raw PHAC-2 Static Hold segments of 6 objects (PR2, two BioTacs)."""

from __future__ import annotations

import os
import re

import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ..sensors import get_sensor
from ._base import DatasetInfo, dataset_path, register_dataset

__all__ = ["load_pr2_biotac_hold"]

NAME = "pr2-biotac-hold-6obj"
_FILE_RE = re.compile(r"^(?P<name>.+)_(?P<id>\d{3})_(?P<run>\d{2})_HOLD\.mat$")
#: PAC sub-samples per 100 Hz BioTac frame (PAC runs at 2200 Hz).
PAC_PER_FRAME = 22

CITATION = (
    "V. Chu, I. McMahon, L. Riano, C. G. McDonald, Q. He, J. M. Perez-Tejada, M. Arrigo, T. Darrell, "
    "K. J. Kuchenbecker, 'Robotic learning of haptic adjectives through physical interaction', Robotics and "
    "Autonomous Systems 63(3):279-292, 2015 (PHAC-2). Subset prepared for the Imperial College London CVPR "
    "coursework (distributed by A. Spiers, cleaned by B. Richardson, MPI-IS). PHAC-2 on Edmond: DOI "
    "10.17617/3.0C79KW (reported by an unverified third-party survey)."
)
SOURCE = (
    "GitHub arahosu/cvpr_imperial2, commit 653fc307ecd5dd9cdecab5c1a008f419ecbdc9dd, data/<name>_HOLD.mat "
    "(identical blobs in EthanSK/Computer-Vision-Pattern-Recognition-Coursework-2 at e2a0c642); adjective table "
    "derived from GitHub IanTheEngineer/Penn-haptics-bolt (a89498a5) ml_data/hmm_results_1_20/adjective_phase_set/"
)
LICENCE = (
    "none stated (no licence file in the source repositories; the official PHAC-2 release is reported, "
    "unverified, as CC BY-SA 4.0: attribute, share alike, do not copy into the package)"
)
CAVEATS = (
    "Static Hold only, already in contact: there are no pre-contact baseline frames and no tool-frame height, "
    "so the baseline-dependent Penn features cannot be reproduced exactly.",
    "Only 6 of the 60 PHAC-2 objects; labels are per object (6 distinct label vectors).",
    "PAC sub-samples 19-21 of every frame carry an offset (they follow the PDC/TAC/TDC conversions): "
    "a real artefact of the BioTac frame, not a packing error.",
    "F0/F1 are assumed to be the h5 finger_0/finger_1; which physical finger each is was not established.",
)


def _finger(mat: dict[str, np.ndarray], k: int) -> tuple[Signal, Signal]:
    dc, pac = get_sensor("biotac").stream("dc"), get_sensor("biotac").stream("pac")
    f = f"F{k}"
    dc_data = np.vstack([mat[f"{f}pdc"], mat[f"{f}tdc"], mat[f"{f}tac"], mat[f"{f}Electrodes"]])
    raw_pac = mat[f"{f}pac"]
    if raw_pac.shape[0] != PAC_PER_FRAME:
        raise ValueError(f"{f}pac has {raw_pac.shape[0]} rows, expected {PAC_PER_FRAME} sub-samples per frame")
    pac_data = raw_pac.flatten(order="F")[np.newaxis, :]  # frame by frame, in acquisition order: 2200 Hz
    return (
        Signal(dc_data, dc.sfreq, dc.ch_names, dc.units, "biotac"),
        Signal(pac_data, pac.sfreq, pac.ch_names, pac.units, "biotac"),
    )


def load_pr2_biotac_hold(data_home: str | os.PathLike | None = None) -> TrialSet:
    """Load the 60 PHAC-2 Static Hold trials (6 objects x 10 runs) with both BioTacs and the gripper.

    Each trial has one EP, ``hold``, and five modalities:

    - ``biotac0``, ``biotac1``: PDC, TDC, TAC and electrodes E1-E19 at 100 Hz (raw ADC counts);
    - ``biotac0_pac``, ``biotac1_pac``: PAC unrolled from 22 sub-samples per frame into one
      2200 Hz series (22 x T samples);
    - ``gripper``: joint position (aperture, m), velocity and effort at 100 Hz.

    Trial ids are the Penn trial names (``"acrylic_211_01"``, as in ``phac2-penn-bolt-features``),
    object ids the 3-digit Penn ids (``"211"``); the 24 PHAC-2 adjectives are in
    ``multilabels["adjectives"]``.

    Parameters
    ----------
    data_home : str or path-like, optional
        Folder that contains ``pr2-biotac-hold-6obj/`` (see :func:`get_data_home`).

    Returns
    -------
    TrialSet
    """
    from scipy.io import loadmat

    folder = dataset_path(NAME, data_home=data_home)
    gripper = get_sensor("pr2_gripper").stream("main")
    parsed = []
    for path in (folder / "mat").glob("*_HOLD.mat"):
        m = _FILE_RE.match(path.name)
        if m is None:
            raise ValueError(f"{path}: file name is not <object>_<3-digit id>_<2-digit run>_HOLD.mat")
        parsed.append((int(m["id"]), int(m["run"]), m["name"], path))
    trials = []
    for object_id, run, object_name, path in sorted(parsed):
        mat = loadmat(path)
        try:
            biotac0, biotac0_pac = _finger(mat, 0)
            biotac1, biotac1_pac = _finger(mat, 1)
            grip = np.vstack([mat["JPos"], mat["JVel"], mat["JEff"]])
        except (KeyError, ValueError) as err:
            raise ValueError(f"{path}: not a PHAC-2 HOLD segment ({err})") from None
        n_frames = biotac0.n_samples
        lengths = {biotac1.n_samples, grip.shape[1], biotac0_pac.n_samples // PAC_PER_FRAME}
        if lengths != {n_frames}:
            raise ValueError(f"{path}: variables have different numbers of frames")
        header = mat.get("__header__", b"")
        created = header.decode("latin1").split("Created on:")[-1].strip() if b"Created on:" in header else ""
        trials.append(
            Trial(
                {
                    "hold": {
                        "biotac0": biotac0,
                        "biotac0_pac": biotac0_pac,
                        "biotac1": biotac1,
                        "biotac1_pac": biotac1_pac,
                        "gripper": Signal(grip, gripper.sfreq, gripper.ch_names, gripper.units, "pr2_gripper"),
                    }
                },
                trial_id=f"{object_name}_{object_id:03d}_{run:02d}",
                object_id=f"{object_id:03d}",
                meta={
                    "object_name": object_name,
                    "run": run,
                    "penn_ep": "HOLD_FOR_10_SECONDS",
                    "n_frames": n_frames,
                    "file": f"mat/{path.name}",
                    "mat_created": created,
                },
            )
        )
    table = pd.read_csv(folder / "phac_object_adjectives_24.csv", dtype={"object_id": str})
    table["object_id"] = table["object_id"].str.zfill(3)
    table = table.set_index("object_id")
    present = list(dict.fromkeys(t.object_id for t in trials))
    unlabelled = sorted(set(present) - set(table.index))
    if unlabelled:
        raise ValueError(f"{folder / 'phac_object_adjectives_24.csv'}: no adjective row for objects {unlabelled}")
    adjectives = table.loc[present].drop(columns=["object", "has_hold_trials_here"])
    names = {t.object_id: t.meta["object_name"] for t in trials}
    objects = pd.DataFrame(
        {"name": [names[o] for o in present], "penn_name": table.loc[present, "object"].to_numpy()},
        index=pd.Index(present, name="object_id"),
    )
    return TrialSet(
        trials,
        objects=objects,
        multilabels={"adjectives": adjectives},
        provenance={"dataset": NAME, "source": SOURCE, "licence": LICENCE, "citation": CITATION},
    )


register_dataset(
    DatasetInfo(
        name=NAME,
        title="PHAC-2 raw Static Hold segments: 6 objects x 10 trials, PR2 with two BioTacs",
        description=(
            "60 MATLAB files, one per trial, each the HOLD_FOR_10_SECONDS segment (1000 frames at 100 Hz; one "
            "trial has 1001) of a PHAC-2 trial: both BioTacs' PDC, PAC (22 sub-samples per frame = 2200 Hz), "
            "TDC, TAC and 19 electrodes, and the gripper's joint position, velocity and effort. Objects: "
            "acrylic 211, black foam 110, car sponge 101, flour sack 410, kitchen sponge 114, steel vase 702; "
            "labels: the 24 PHAC-2 adjectives per object."
        ),
        citation=CITATION,
        licence=LICENCE,
        source=SOURCE,
        kind="trialset",
        loader=load_pr2_biotac_hold,
        caveats=CAVEATS,
    )
)
