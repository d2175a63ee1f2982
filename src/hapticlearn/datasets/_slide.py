"""``biotac-slide-20mat``: one BioTac slid over 20 materials, 50 trials each (Gao et al. 2020)."""

from __future__ import annotations

import gzip
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ..sensors import get_sensor
from ..utils import progress
from ._base import DatasetInfo, dataset_path, register_dataset

__all__ = ["load_biotac_slide"]

NAME = "biotac-slide-20mat"
#: Header of every ``_bio.csv`` (each data row also ends with a comma).
BIO_COLUMNS: tuple[str, ...] = (
    "timestamp", "tdc", "tac", "pdc", *(f"pac{i}" for i in range(1, 23)), *(f"ele{i}" for i in range(1, 20)),
)  # fmt: skip
_N_COLS = len(BIO_COLUMNS)
# rows of the parsed (n_rows, 45) block, in the order of the BioTac DC stream: PDC, TDC, TAC, E1..E19
_DC_COLS = [3, 1, 2, *range(26, 45)]
_PAC_COLS = slice(4, 26)

CITATION = (
    "R. Gao, T. Taunyazov, Z. Lin, Y. Wu, 'Supervised Autoencoder Joint Learning on Heterogeneous Tactile "
    "Sensory Data: Improving Material Classification Performance', IEEE/RSJ IROS 2020 (title and 'R. Gao et "
    "al.' from the repository README; authors and venue not verified). Data: GitHub dexrob/BioTac_slide_20_50."
)
SOURCE = (
    "GitHub dexrob/BioTac_slide_20_50, commit c19638b040791b7b32f2fcf12eee315ca901f80a: "
    "raw_data/mat<X>/mat<X>_<N>_bio.csv (gzip-compressed here; materials.csv from Material_properties.docx)"
)
LICENCE = "none stated (no licence file in the repository; treat as all rights reserved: cite, do not redistribute)"
CAVEATS = (
    "One physical sample per material, recorded in one block: an object-disjoint split is impossible "
    "(object = class), and sensor drift/session is confounded with the label. Expect optimistic numbers.",
    "Values look like |raw - baseline| magnitudes, not raw ADC counts (every channel's minimum is 0).",
    "mat1 trials are 6 s (600 rows, two with 599); all others 8 s (~800 rows).",
    "Electrode dropout spikes (~2800-3400) in 6 trials; see the ele_dropout_rows metadata.",
    "Roughness and thickness are qualitative words from the material sheet (20 data points each).",
)


def _read_bio_csv(path: Path, n_rows: int | None = None) -> np.ndarray:
    """Parse one ``_bio.csv[.gz]`` into an ``(n_rows, 45)`` float64 array (timestamp first)."""
    raw = path.read_bytes()
    if path.suffix == ".gz":
        raw = gzip.decompress(raw)
    newline = raw.find(b"\n")
    header = raw[:newline].decode("ascii", "replace").strip().rstrip(",").split(",")
    if tuple(header) != BIO_COLUMNS:
        raise ValueError(f"{path}: unexpected header {header[:6]}...; expected {BIO_COLUMNS[:6]}...")
    body = raw[newline + 1 :].rstrip().rstrip(b",")
    values = _parse_fast(body)
    if values is None:  # not the usual layout: parse every field as a float (slower, same result)
        # every value is a plain number and rows end with ",\n": the body is one comma-separated list
        values = np.fromstring(body, dtype=np.float64, sep=",")  # text mode (sep=",") is not deprecated
    if values.size % _N_COLS or (n_rows is not None and values.size != n_rows * _N_COLS):
        expected = f"{n_rows} rows of " if n_rows is not None else "rows of "
        raise ValueError(f"{path}: parsed {values.size} values, expected {expected}{_N_COLS} fields")
    return values.reshape(-1, _N_COLS)


def _parse_fast(body: bytes) -> np.ndarray | None:
    """Parse rows of ``SSSSSSSSSS.NNNNNNNNN,<44 integers>`` as integers (about 3x faster than float parsing).

    Returns None when the body does not have exactly that layout (one 9-digit fraction per row,
    integers elsewhere), so the caller falls back to float parsing.
    """
    b = np.frombuffer(body, dtype=np.uint8)
    dots = np.flatnonzero(b == ord("."))
    separators = np.flatnonzero((b == ord(",")) | (b == ord("\n")))
    n_rows = int(np.count_nonzero(b[separators] == ord("\n"))) + 1
    if len(dots) != n_rows or dots[-1] + 10 >= len(b):
        return None
    # each dot ends the first field of its row and is followed by exactly 9 digits and a comma
    before = np.searchsorted(separators, dots) - 1
    first_field = (before < 0) | (b[separators[np.maximum(before, 0)]] == ord("\n"))
    fraction = b[dots[:, None] + np.arange(1, 10)]
    if not (first_field.all() and (b[dots + 10] == ord(",")).all() and ((fraction >= 48) & (fraction <= 57)).all()):
        return None
    ints = np.fromstring(body.replace(b".", b","), dtype=np.int64, sep=",")
    if ints.size != n_rows * (_N_COLS + 1):
        return None
    ints = ints.reshape(n_rows, _N_COLS + 1)
    values = np.empty((n_rows, _N_COLS))
    values[:, 0] = ints[:, 0] + ints[:, 1] * 1e-9
    values[:, 1:] = ints[:, 2:]
    return values.reshape(-1)


def load_biotac_slide(
    data_home: str | os.PathLike | None = None,
    *,
    materials: Sequence[int | str] | None = None,
    trials: Sequence[int] | None = None,
    verbose: bool | None = None,
) -> TrialSet:
    """Load the BioTac sliding trials: 20 materials x 50 trials, EP ``slide``.

    Each trial has two modalities: ``biotac0`` (PDC, TDC, TAC, E1-E19 at 100 Hz) and
    ``biotac0_pac`` (PAC: the 22 sub-samples of every row unrolled into one 2200 Hz series). The
    object table (one row per material, object ids ``"mat1"``..``"mat20"``) has ``material``
    (the name), ``code``, ``thickness``, ``roughness``, ``roughness_ordinal`` and the label index
    of the paper (``compiled_label``); trial metadata has the trial number, row count, first and
    last timestamps, the electrode-dropout count and the paper's test-set position
    (``compiled_test_index``, -1 for trials outside the paper's 200-trial test set).

    Parameters
    ----------
    data_home : str or path-like, optional
        Folder that contains ``biotac-slide-20mat/`` (see :func:`get_data_home`).
    materials : sequence of int or str, optional
        Material indices 1-20 or codes (``"CP"``); default all.
    trials : sequence of int, optional
        Trial numbers 1-50 to keep; default all.
    verbose : bool, optional
        Show a progress bar.

    Returns
    -------
    TrialSet
    """
    folder = dataset_path(NAME, data_home=data_home)
    index = pd.read_csv(folder / "trials.csv", dtype={"t_first": str, "t_last": str})
    table = pd.read_csv(folder / "materials.csv")
    if materials is not None:
        wanted = {str(m).upper() for m in materials}
        known = set(table["mat_index"].astype(str)) | set(table["code"])
        unknown = sorted(wanted - known)
        if unknown:
            raise ValueError(f"unknown materials {unknown}; use indices 1-20 or codes {sorted(table['code'])}")
        keep = table["mat_index"].astype(str).isin(wanted) | table["code"].isin(wanted)
        index = index[index["mat_index"].isin(table.loc[keep, "mat_index"])]
    if trials is not None:
        bad = sorted(set(trials) - set(range(1, 51)))
        if bad:
            raise ValueError(f"trial numbers must be 1-50, got {bad}")
        index = index[index["trial"].isin(list(trials))]
    if index.empty:
        raise ValueError("no trial matches the requested materials and trials")
    index = index.sort_values(["mat_index", "trial"])

    dc, pac = get_sensor("biotac").stream("dc"), get_sensor("biotac").stream("pac")
    out = []
    for row in progress(index.itertuples(index=False), desc=f"loading {NAME}", total=len(index), verbose=verbose):
        path = folder / row.bio_file
        data = _read_bio_csv(path, int(row.n_rows))
        test_index = row.compiled_test_index
        out.append(
            Trial(
                {
                    "slide": {
                        "biotac0": Signal(data[:, _DC_COLS].T, dc.sfreq, dc.ch_names, dc.units, "biotac"),
                        "biotac0_pac": Signal(
                            data[:, _PAC_COLS].reshape(1, -1), pac.sfreq, pac.ch_names, pac.units, "biotac"
                        ),
                    }
                },
                trial_id=f"mat{row.mat_index}_{row.trial}",
                object_id=f"mat{row.mat_index}",
                meta={
                    "trial": int(row.trial),
                    "mat_index": int(row.mat_index),
                    "n_rows": int(row.n_rows),
                    "t_first": row.t_first,
                    "t_last": row.t_last,
                    "duration_s": float(row.duration_s),
                    "ele_dropout_rows": int(row.ele_dropout_rows),
                    "compiled_test_index": -1 if pd.isna(test_index) else int(test_index),
                    "file": row.bio_file,
                },
            )
        )
    present = [f"mat{i}" for i in dict.fromkeys(index["mat_index"])]
    objects = table.assign(object_id="mat" + table["mat_index"].astype(str)).set_index("object_id")
    objects = objects.rename(columns={"name": "material"}).loc[present]
    objects.insert(0, "name", objects["material"])
    objects = objects[
        [
            "name",
            "material",
            "code",
            "thickness",
            "roughness",
            "roughness_ordinal",
            "compiled_label",
            "mat_index",
            "thickness_as_written",
            "roughness_as_written",
            "description",
        ]
    ]
    return TrialSet(
        out, objects=objects, provenance={"dataset": NAME, "source": SOURCE, "licence": LICENCE, "citation": CITATION}
    )


register_dataset(
    DatasetInfo(
        name=NAME,
        title="BioTac sliding over 20 materials x 50 trials (1000 trials)",
        description=(
            "One SynTouch BioTac slid over 20 flat materials, 50 trials each: 1000 gzipped CSVs of 600-801 rows "
            "at 100 Hz (PDC, TDC, TAC, 19 electrodes, and 22 PAC sub-samples per row = 2200 Hz). Material table "
            "with name, two-letter code, thickness (thin/thick) and roughness (smooth/middle_rough/rough); the "
            "paper's 200-trial test set is recovered in trials.csv. Wrench/pose samples exist for trial 1 of "
            "each material only and are not loaded."
        ),
        citation=CITATION,
        licence=LICENCE,
        source=SOURCE,
        kind="trialset",
        loader=load_biotac_slide,
        caveats=CAVEATS,
    )
)
