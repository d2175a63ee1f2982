"""Tactile features on ``biotac-slide-20mat`` (1000 trials): time and peak memory per stage.

Stages: loading, the PHAC static features (modern mode, one BioTac, no gripper: 34 of the 47
columns), each of their kernels on its own, penn mode on a subset, and a reference per kernel
measured in the same run (scipy ``curve_fit`` for the exponential, a naive per-trial
``numpy.polyfit`` for the electrodes, Penn's Nelder–Mead). Run ``python benchmarks/bench_features.py
[--data-home PATH] [--n-trials N]``.
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import scipy.optimize

from hapticlearn.features import PHACStaticFeatures
from hapticlearn.features import _phac_math as pm

DEFAULT_HOME = Path(__file__).resolve().parents[2] / "shared" / "datasets"


def measure(label, fn, *args, memory=True, **kwargs):
    """Run ``fn`` untraced for the wall time, then again under ``tracemalloc`` for the peak memory.

    (tracemalloc slows every allocation, so timing and memory are measured in separate runs.)
    """
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    wall = time.perf_counter() - start
    peak_txt = "      n/a"
    if memory:
        tracemalloc.start()
        fn(*args, **kwargs)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        peak_txt = f"{peak / 2**20:8.1f} MiB"
    print(f"{label:<58s} {wall:8.2f} s   peak {peak_txt}", flush=True)
    return out, wall


def _load(home, n_trials):
    from hapticlearn.datasets import load_biotac_slide

    trials = load_biotac_slide(data_home=home, verbose=False)
    return trials if n_trials is None else trials[:n_trials]


def _arrays(trials):
    out = []
    for t in trials:
        dc = t.signal("slide", "biotac0")
        pac = t.signal("slide", "biotac0_pac").data[0]
        out.append((dc.data, pac.reshape(dc.n_samples, -1)))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", default=str(DEFAULT_HOME))
    parser.add_argument("--n-trials", type=int, default=None)
    parser.add_argument("--n-penn", type=int, default=20, help="trials for the (slow) penn-mode timing")
    args = parser.parse_args(argv)
    if not (Path(args.data_home) / "biotac-slide-20mat").is_dir():
        print(f"biotac-slide-20mat not found under {args.data_home}; nothing to benchmark")
        return

    trials, _ = measure("load biotac-slide-20mat (loader, gz CSV)", _load, args.data_home, args.n_trials, memory=False)
    n = len(trials)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs (shared machine: times vary)")
    print(f"{n} trials, {sum(t.signal('slide', 'biotac0').n_samples for t in trials)} frames")

    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None)
    X, t_all = measure(f"static features, modern, all {n} trials (34 columns)", fx.fit_transform, trials)
    assert X.shape == (n, 34) and np.isfinite(X).all(), "features must be finite"
    print(
        f"    -> {t_all / n * 1e3:.2f} ms per trial; goal < 10 s for 1000 trials: {'met' if t_all < 10 else 'NOT met'}"
    )

    arrays = _arrays(trials)

    def kernel_pdc_tac():
        for dc, _ in arrays:
            y = dc[0] - dc[0].mean()
            pm.modern_rise(y, 100.0), pm.trapezoid_area(y, 0.01), y.max(), pm.trapezoid_area(dc[2] - dc[2].mean(), 0.01)

    def kernel_pac():
        for _, pac in arrays:
            pm.pac_spectrum_features((pac - pac.mean(axis=0)).ravel(), sfreq=2200.0, mode="modern")

    def kernel_tdc():
        return [pm.modern_tdc_time_constant(dc[1], 100.0) for dc, _ in arrays]

    def kernel_electrodes():
        for dc, _ in arrays:
            pm.modern_electrode_polyfit(dc[3:].T)

    measure("  stage: PDC rise/area/max + TAC area", kernel_pdc_tac)
    measure("  stage: PAC spectrum (zero-phase FIR gain, FFT, moments)", kernel_pac)
    taus, t_vp = measure("  stage: TDC time constant (variable projection)", kernel_tdc)
    _, t_el = measure("  stage: electrode PCA + quintic least squares", kernel_electrodes)

    # references, same run
    def ref_curve_fit():
        out = []
        for dc, _ in arrays[:200]:
            y = dc[1]
            t = np.arange(y.size) / 100.0
            p0 = [y.mean(), np.ptp(y) or 1.0, t[-1] / 2]
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    p, _ = scipy.optimize.curve_fit(lambda t, a, b, c: a + b * np.exp(-t / c), t, y, p0=p0, maxfev=2000)
                out.append(p[2])
            except RuntimeError:
                out.append(np.nan)
        return out

    cf, t_cf = measure("  reference: scipy curve_fit (LM) on 200 trials", ref_curve_fit)
    cf, ours = np.asarray(cf), np.asarray(taus[:200])
    ok = np.isfinite(cf) & (cf > 0) & (cf < 100 * 8.0)
    print(f"    -> variable projection / curve_fit per trial: {(t_vp / n) / (t_cf / 200):.2f}")
    print(
        f"    -> curve_fit failed or left the range (tau <= 0 or > 100 x duration) on {int((~ok).sum())}/200 trials; "
        f"where it succeeded, median |ours/curve_fit - 1| = {np.median(np.abs(ours[ok] / cf[ok] - 1)):.1e}"
    )

    def ref_naive_polyfit():
        for dc, _ in arrays:
            e = dc[3:].T - dc[3:].T.mean(axis=0)
            _, _, vt = np.linalg.svd(e, full_matrices=False)
            z = e @ vt[:4].T
            for c in range(4):
                np.polyfit(np.linspace(0, 1, z.shape[0]), z[:, c], 5)

    _, t_np = measure("  reference: naive per-component numpy.polyfit", ref_naive_polyfit)
    print(f"    -> ours / naive: {t_el / t_np:.2f}")

    sub = trials[: args.n_penn]
    fx_penn = PHACStaticFeatures(mode="penn", eps=["slide"], fingers=("biotac0",), gripper=None)
    _, t_penn = measure(f"static features, penn mode, {len(sub)} trials", fx_penn.fit_transform, sub, memory=False)
    per_trial = t_penn / len(sub)
    print(f"    -> {per_trial * 1e3:.0f} ms per trial (Nelder–Mead), x{per_trial / (t_all / n):.0f} modern")


if __name__ == "__main__":
    main()
