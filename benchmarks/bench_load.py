"""Load time and peak memory of every registered real dataset (goal: 1000 sliding trials in < 20 s).

Each dataset is loaded in a fresh subprocess, so its peak resident memory is its own
(``resource.getrusage``: peak RSS after the load minus peak RSS before it). The data home is
``$HAPTICLEARN_DATA`` if it holds the datasets, otherwise ``../shared/datasets`` beside the
repository. Reference in the same run: the BioTac CSV parser against ``pandas.read_csv`` and
against numpy's float parser, on the same 100 decompressed files.

Usage: ``python benchmarks/bench_load.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _data_home() -> Path:
    env = os.environ.get("HAPTICLEARN_DATA")
    if env and (Path(env) / "biotac-slide-20mat").is_dir():
        return Path(env)
    return REPO.parent / "shared" / "datasets"


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux


def _one(name: str, data_home: str) -> dict:
    """Load one dataset in this (fresh) process and measure it."""
    from hapticlearn.datasets import load_dataset

    before = _peak_rss_mib()
    start = time.perf_counter()
    data = load_dataset(name, data_home=data_home, **({"verbose": False} if name == "biotac-slide-20mat" else {}))
    wall = time.perf_counter() - start
    out = {"name": name, "load_s": wall, "peak_rss_mib": _peak_rss_mib() - before}
    if hasattr(data, "trials"):
        out["n_trials"] = len(data)
        out["signal_mib"] = sum(s.data.nbytes for t in data for m in t.signals.values() for s in m.values()) / 2**20
        if data.object_images:  # VT60: decode every lazy image once
            start = time.perf_counter()
            pixels = sum(t.image("tactile").nbytes for t in data)
            pixels += sum(data.object_image(o, v).nbytes for o, views in data.object_images.items() for v in views)
            out["decode_all_images_s"] = time.perf_counter() - start
            out["image_mib"] = pixels / 2**20
    else:
        out["n_trials"] = len(data)
        out["table_mib"] = (data.static.memory_usage().sum() + data.hmm.memory_usage().sum()) / 2**20
    return out


def _parser_reference(data_home: Path, n_files: int = 100) -> dict:
    """hapticlearn's BioTac CSV reader vs pandas.read_csv and numpy's float parser, same files."""
    import gzip
    import io

    import numpy as np
    import pandas as pd

    from hapticlearn.datasets._slide import _parse_fast

    files = sorted((data_home / "biotac-slide-20mat" / "raw_data").glob("mat*/mat*_bio.csv.gz"))[:n_files]
    texts = [gzip.decompress(f.read_bytes()) for f in files]
    bodies = [t[t.find(b"\n") + 1 :].rstrip().rstrip(b",") for t in texts]
    start = time.perf_counter()
    for body in bodies:
        _parse_fast(body)
    fast = time.perf_counter() - start
    start = time.perf_counter()
    for body in bodies:
        np.fromstring(body, dtype=np.float64, sep=",")
    floats = time.perf_counter() - start
    start = time.perf_counter()
    for text in texts:
        pd.read_csv(io.BytesIO(text), usecols=range(45))
    pandas = time.perf_counter() - start
    return {"n_files": len(files), "hapticlearn_s": fast, "numpy_float_s": floats, "pandas_read_csv_s": pandas}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--one", help=argparse.SUPPRESS)
    parser.add_argument("--data-home", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--repeat", type=int, default=1, help="Loads per dataset (the best is reported).")
    args = parser.parse_args()
    if args.one:
        print(json.dumps(_one(args.one, args.data_home)))
        return

    from hapticlearn.datasets import list_datasets

    data_home = _data_home()
    if not (data_home / "biotac-slide-20mat").is_dir():
        print(f"no datasets at {data_home}; set HAPTICLEARN_DATA to the folder that holds them")
        return
    print(f"data home: {data_home}")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "HAPTICLEARN_PROGRESS": "off"}
    header = f"{'dataset':<26} {'trials':>6} {'load s':>8} {'peak RSS MiB':>13} {'in memory MiB':>14}  extra"
    print(header)
    print("-" * len(header))
    for name in list_datasets():
        runs = []
        for _ in range(max(1, args.repeat)):
            cmd = [sys.executable, __file__, "--one", name, "--data-home", str(data_home)]
            proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
            runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        best = min(runs, key=lambda r: r["load_s"])
        size = best.get("signal_mib", best.get("table_mib", 0.0))
        extra = ""
        if "decode_all_images_s" in best:
            extra = f"decode all {best['image_mib']:.0f} MiB of images: {best['decode_all_images_s']:.2f} s"
        row = f"{name:<26} {best['n_trials']:>6} {best['load_s']:>8.2f} {best['peak_rss_mib']:>13.0f} {size:>14.1f}"
        print(f"{row}  {extra}")
        if name == "biotac-slide-20mat":
            verdict = "meets" if best["load_s"] < 20 else "MISSES"
            print(f"{'':<26} goal: all 1000 sliding trials in < 20 s -> {verdict} it")
    ref = _parser_reference(data_home)
    print(
        f"\nBioTac CSV parsing, {ref['n_files']} files (decompressed in memory): "
        f"hapticlearn {ref['hapticlearn_s']:.2f} s, "
        f"numpy float parser {ref['numpy_float_s']:.2f} s ({ref['numpy_float_s'] / ref['hapticlearn_s']:.1f}x), "
        f"pandas.read_csv {ref['pandas_read_csv_s']:.2f} s ({ref['pandas_read_csv_s'] / ref['hapticlearn_s']:.1f}x)"
    )


if __name__ == "__main__":
    main()
