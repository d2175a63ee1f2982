"""Import speed and peak memory of the importers of users' own recordings.

Generates ``N_TRIALS`` trials (two EPs, 300 samples, 8 channels at 100 Hz) as a CSV folder, NPZ
archives with a metadata CSV, a long-format Parquet table and a LeRobot-style table (one
``list<double>`` column per modality), then times each importer. References, timed in the same
run: a bare ``pandas.read_csv`` of the same CSV files (no validation, no container), a bare
``pyarrow.parquet.read_table`` of the LeRobot table with its vector columns turned into arrays, and
NumPy's ``astype(float64)`` for the strict number parser on 10^6 text cells (which also refuses
``1_000``, non-ASCII digits and Unicode spaces). Usage: ``python benchmarks/bench_import.py [N_TRIALS]``
(default 200).
"""

from __future__ import annotations

import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.io import export_lerobot, import_csv, import_lerobot, import_npz, import_table
from hapticlearn.io._import_values import to_float

N_TRIALS = int(sys.argv[1]) if len(sys.argv) > 1 else 200
N_SAMPLES = 300
CHANNELS = ["pdc", "tac", "e1", "e2", "e3", "e4", "e5", "width"]
MODALITIES = {"biotac0": CHANNELS[:-1], "gripper": ["width"]}


def measure(label: str, func) -> float:
    """Wall time of one run, then peak traced memory of a second run (tracemalloc slows Python code)."""
    start = time.perf_counter()
    result = func()
    wall = time.perf_counter() - start
    tracemalloc.start()
    func()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    n = len(result[0]) if isinstance(result, tuple) else len(result)
    print(f"{label:<34} {wall:7.2f} s  {N_TRIALS / wall:8.0f} trials/s  peak {peak / 2**20:7.1f} MiB  ({n} trials)")
    return wall


def main() -> None:
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "csv").mkdir()
        (root / "npz").mkdir()
        t = np.arange(N_SAMPLES) / 100
        phase = np.where(t < 1.5, "squeeze", "hold")
        long_parts, meta = [], []
        for i in range(N_TRIALS):
            values = rng.normal(size=(N_SAMPLES, len(CHANNELS))).round(4)
            frame = pd.DataFrame(values, columns=CHANNELS)
            frame.insert(0, "phase", phase)
            frame.insert(0, "time", t.round(2))
            frame.to_csv(root / "csv" / f"obj{i % 20:02d}_{i:04d}.csv", index=False)
            for ep in ("squeeze", "hold"):
                sel = phase == ep
                np.savez(root / "npz" / f"{i}_{ep}.npz", pdc=values[sel, :-1].T, width=values[sel, -1])
                meta.append({"file": f"{i}_{ep}.npz", "trial": f"t{i}", "object": f"obj{i % 20:02d}", "ep": ep})
            long_parts.append(frame.assign(trial=f"t{i}", object=f"obj{i % 20:02d}").rename(columns={"phase": "ep"}))
        pd.DataFrame(meta).to_csv(root / "npz" / "meta.csv", index=False)
        pd.concat(long_parts).to_parquet(root / "long.parquet")
        files = sorted((root / "csv").glob("*.csv"))
        for f in root.rglob("*"):  # warm the page cache so the first timing is not penalised
            if f.is_file():
                f.read_bytes()

        print(f"{N_TRIALS} trials x 2 EPs x {N_SAMPLES} samples x {len(CHANNELS)} channels")
        ref = measure("reference: pandas.read_csv only", lambda: [pd.read_csv(f) for f in files])
        wall = measure(
            "import_csv (validated)",
            lambda: import_csv(
                root / "csv",
                modalities=MODALITIES,
                time="time",
                ep_column="phase",
                pattern=r"(?P<object>obj\d+)_\d+\.csv",
                verbose=False,
            ),
        )
        print(f"  import_csv / pandas.read_csv = {wall / ref:.2f}")
        measure(
            "import_npz (validated)",
            lambda: import_npz(
                root / "npz" / "meta.csv",
                modalities={"biotac0": {"key": "pdc", "sfreq": 100}, "gripper": {"key": "width", "sfreq": 100}},
                verbose=False,
            ),
        )
        measure(
            "import_table parquet (validated)",
            lambda: import_table(root / "long.parquet", modalities=MODALITIES, time="time", verbose=False),
        )

        trials = TrialSet(
            [
                Trial(
                    {
                        "squeeze": {"biotac0": Signal(rng.normal(size=(22, 150)), 100.0, [f"c{j}" for j in range(22)])},
                        "hold": {"biotac0": Signal(rng.normal(size=(22, 150)), 100.0, [f"c{j}" for j in range(22)])},
                    },
                    trial_id=f"t{i}",
                    object_id=f"obj{i % 20:02d}",
                )
                for i in range(N_TRIALS)
            ]
        )
        lerobot = root / "lerobot.parquet"
        measure(
            "export_lerobot (22-channel vectors)", lambda: (trials, export_lerobot(trials, lerobot, overwrite=True))
        )

        def read_vectors():
            import pyarrow.compute as pc
            import pyarrow.parquet as pq

            table = pq.read_table(lerobot)
            col = table.column("observation.biotac0").combine_chunks()
            return [pc.list_flatten(col).to_numpy().reshape(-1, 22)] * N_TRIALS

        ref = measure("reference: pyarrow read + vectors", read_vectors)
        wall = measure("import_lerobot (validated)", lambda: import_lerobot(lerobot, verbose=False))
        print(f"  import_lerobot / pyarrow read = {wall / ref:.2f}")

    cells = np.array([repr(v) for v in rng.normal(size=1_000_000).tolist()], dtype=object)
    rows = np.arange(len(cells))
    start = time.perf_counter()
    cells.astype(np.float64)
    ref = time.perf_counter() - start
    start = time.perf_counter()
    to_float(cells, "bench", rows, "x")
    wall = time.perf_counter() - start
    print(f"{'reference: astype(float64), 1e6 cells':<34} {ref:7.2f} s")
    print(f"{'strict to_float, 1e6 cells':<34} {wall:7.2f} s  (strict / astype = {wall / ref:.2f})")


if __name__ == "__main__":
    main()
