"""A minimal seeded generator of BioTac-like trials for the demo and the tests.

Objects differ in stiffness, thermal effusivity and roughness; each trial has a Squeeze (PDC rises
faster on stiffer objects, TAC dips deeper on objects that draw more heat) and a Slide (PAC energy
grows with roughness). It is deliberately simple; the full simulator of the papers' sensors lives
beside it in :mod:`hapticlearn.sim`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ..sensors import get_sensor

__all__ = ["make_demo_trials", "DEMO_MATERIALS"]

# material: (stiffness 0–1, effusivity 0–1, roughness 0–1)
DEMO_MATERIALS = {
    "foam": (0.15, 0.10, 0.30),
    "fabric": (0.30, 0.20, 0.70),
    "plastic": (0.70, 0.35, 0.20),
    "metal": (0.95, 0.95, 0.10),
    "wood": (0.80, 0.45, 0.55),
}


def make_demo_trials(
    n_objects: int = 10, n_trials: int = 6, *, noise: float = 1.0, random_state: int | None = 0
) -> TrialSet:
    """Generate ``n_objects`` objects (materials in turn) × ``n_trials`` trials each.

    Returns a :class:`~hapticlearn.TrialSet` with EPs ``squeeze`` and ``slide``, modalities
    ``biotac0`` (22 channels at 100 Hz) and ``biotac0_pac`` (2200 Hz), and the object labels
    ``material``, ``stiffness``, ``effusivity`` and ``roughness``.
    """
    from ._simulate import check_corpus_size

    check_corpus_size(n_objects, n_trials)
    rng = np.random.default_rng(random_state)
    dc, pac = get_sensor("biotac").stream("dc"), get_sensor("biotac").stream("pac")
    names = list(DEMO_MATERIALS)
    rows, trials = [], []
    for o in range(n_objects):
        material = names[o % len(names)]
        params = np.clip(np.array(DEMO_MATERIALS[material]) + rng.normal(0, 0.05, 3), 0.02, 1.0)
        object_id = f"{material}_{o:02d}"
        rows.append(
            {
                "object_id": object_id,
                "material": material,
                "stiffness": params[0],
                "effusivity": params[1],
                "roughness": params[2],
            }
        )
        for k in range(n_trials):
            stiff, eff, rough = params * (1 + rng.normal(0, 0.04 * noise, 3))
            t = np.arange(200) / dc.sfreq
            pdc = 2000 + 400 * (1 - np.exp(-t * 8 * stiff)) + rng.normal(0, 3 * noise, t.size)
            tdc = 2500 - 120 * eff * (1 - np.exp(-t / 0.8)) + rng.normal(0, 2 * noise, t.size)
            tac = 2300 - 80 * eff * np.exp(-t / 0.3) * (t > 0.05) + rng.normal(0, 2 * noise, t.size)
            electrodes = 3000 - 150 * stiff * np.outer(rng.uniform(0.5, 1.5, 19), 1 - np.exp(-t * 5))
            electrodes += rng.normal(0, 4 * noise, electrodes.shape)
            squeeze = np.vstack([pdc, tdc, tac, electrodes])
            slide_dc = squeeze[:, -1:] + rng.normal(0, 3 * noise, (22, 300))
            n_pac = 3 * int(pac.sfreq)
            tp = np.arange(n_pac) / pac.sfreq
            vib = rough * 60 * np.sin(2 * np.pi * (40 + 200 * rough) * tp + rng.uniform(0, 2 * np.pi))
            vib += rng.normal(0, 8 * noise, n_pac)
            trials.append(
                Trial(
                    {
                        "squeeze": {"biotac0": Signal(squeeze, dc.sfreq, dc.ch_names, dc.units, "biotac")},
                        "slide": {
                            "biotac0": Signal(slide_dc, dc.sfreq, dc.ch_names, dc.units, "biotac"),
                            "biotac0_pac": Signal(2048 + vib, pac.sfreq, pac.ch_names, pac.units, "biotac"),
                        },
                    },
                    trial_id=f"{object_id}_t{k:02d}",
                    object_id=object_id,
                    meta={"trial_index": k, "sensor": "biotac", "finger": 0},
                )
            )
    objects = pd.DataFrame(rows).set_index("object_id")
    return TrialSet(
        trials,
        objects=objects,
        provenance={"source": "hapticlearn.sim.make_demo_trials", "random_state": str(random_state)},
    )
