"""Speed and size of the hapticlearn HDF5 format (schema 2) against bare h5py writing/reading the same arrays.

For each corpus (the real 1000 BioTac sliding trials, and a simulated PHAC-2-shaped corpus,
``simulate("phac", size="tiny")``) and each compression (none, lzf, gzip), in the same run:

- save: ``TrialSet.save`` vs bare h5py writing every signal and image as one dataset with the same filter
  (no metadata, no checksums, no validation), MB/s of array bytes and the ratio;
- read: ``read_trialset(preload=True)`` vs bare h5py reading every dataset back, MB/s and ratio;
- lazy open: ``read_trialset(preload=False)`` as a % of the full read;
- file size (MiB and % of the raw array bytes).

Best of ``--repeat`` runs; files live in a temporary folder on the same disk and are read from the page
cache (both sides alike). Usage: ``python benchmarks/bench_format.py [--repeat N] [--skip-real]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

REPO = Path(__file__).resolve().parents[1]


def _data_home() -> Path:
    env = os.environ.get("HAPTICLEARN_DATA")
    if env and (Path(env) / "biotac-slide-20mat").is_dir():
        return Path(env)
    return REPO.parent / "shared" / "datasets"


def _arrays(ts) -> list[np.ndarray]:
    out = [s.data for t in ts for mods in t.signals.values() for s in mods.values()]
    out += [t.image(n) for t in ts for n in t.images]
    out += [ts.object_image(o, v) for o, views in ts.object_images.items() for v in views]
    return out


def _bare_write(arrays: list[np.ndarray], path: Path, compression: str | None) -> None:
    with h5py.File(path, "w") as f:
        for i, a in enumerate(arrays):
            f.create_dataset(f"a{i:07d}", data=a, compression=compression)


def _bare_read(path: Path) -> list[np.ndarray]:
    with h5py.File(path, "r") as f:
        return [f[k][()] for k in f]


def _best(func, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def bench_corpus(name: str, ts, repeat: int, folder: Path) -> list[dict]:
    from hapticlearn import read_trialset

    arrays = _arrays(ts)
    mb = sum(a.nbytes for a in arrays) / 1e6
    rows = []
    for comp in ("none", "lzf", "gzip"):
        filt = None if comp == "none" else comp
        ours, bare = folder / "ours.h5", folder / "bare.h5"

        def save_ours(ours=ours, comp=comp):
            ours.unlink(missing_ok=True)
            ts.save(ours, compression=comp)

        def save_bare(bare=bare, filt=filt):
            _bare_write(arrays, bare, filt)

        t_save, t_bare_save = _best(save_ours, repeat), _best(save_bare, repeat)
        t_read = _best(lambda ours=ours: read_trialset(ours), repeat)
        t_bare_read = _best(lambda bare=bare: _bare_read(bare), repeat)
        t_lazy = _best(lambda ours=ours: read_trialset(ours, preload=False), repeat)
        assert read_trialset(ours) == ts
        rows.append(
            {
                "corpus": name,
                "compression": comp,
                "n_trials": len(ts),
                "n_arrays": len(arrays),
                "array_MB": round(mb, 1),
                "save_MBps": round(mb / t_save, 1),
                "bare_save_MBps": round(mb / t_bare_save, 1),
                "save_ratio": round(t_save / t_bare_save, 2),
                "read_MBps": round(mb / t_read, 1),
                "bare_read_MBps": round(mb / t_bare_read, 1),
                "read_ratio": round(t_read / t_bare_read, 2),
                "lazy_open_s": round(t_lazy, 4),
                "lazy_pct_of_read": round(100 * t_lazy / t_read, 1),
                "file_MiB": round(ours.stat().st_size / 2**20, 1),
                "file_pct_of_arrays": round(100 * ours.stat().st_size / (mb * 1e6), 1),
                "bare_file_MiB": round(bare.stat().st_size / 2**20, 1),
            }
        )
        print(json.dumps(rows[-1]), flush=True)
        ours.unlink()
        bare.unlink()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-real", action="store_true")
    args = parser.parse_args()
    from hapticlearn.sim import simulate

    folder = Path(tempfile.mkdtemp(prefix="bench_format_"))
    rows = []
    try:
        home = _data_home()
        if not args.skip_real and (home / "biotac-slide-20mat").is_dir():
            from hapticlearn.datasets import load_biotac_slide

            real = load_biotac_slide(home, verbose=False)
            rows += bench_corpus("real: biotac-slide-20mat", real, args.repeat, folder)
        else:
            print(f"real corpus skipped ({home / 'biotac-slide-20mat'} not found or --skip-real)")
        sim = simulate("phac", size="tiny", random_state=0)
        rows += bench_corpus("simulated: phac tiny", sim, args.repeat, folder)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"\n{'corpus':28} {'comp':5} {'save':>7} {'bare':>7} {'x':>5} {'read':>7} {'bare':>7} {'x':>5} "
          f"{'lazy%':>6} {'MiB':>7}")  # fmt: skip
    for r in rows:
        print(
            f"{r['corpus'][:28]:28} {r['compression']:5} {r['save_MBps']:7.1f} {r['bare_save_MBps']:7.1f} "
            f"{r['save_ratio']:5.2f} {r['read_MBps']:7.1f} {r['bare_read_MBps']:7.1f} {r['read_ratio']:5.2f} "
            f"{r['lazy_pct_of_read']:6.1f} {r['file_MiB']:7.1f}"
        )


if __name__ == "__main__":
    main()
