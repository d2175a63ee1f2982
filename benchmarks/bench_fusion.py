"""Benchmark of the corradi2017 pipeline: the Zernike stage per touch image and one random simulation.

Prints wall times and peak memory. Uses the real VT60 subset when it is found (``../shared/datasets``
or ``HAPTICLEARN_DATA``), otherwise random images of the same sizes. The Zernike stage is compared
with mahotas (the reference implementation) on the same images, and one simulation of the
posterior product with a naive per-touch loop of the same product.

Run: ``python benchmarks/bench_fusion.py`` (``benchmarks/run_all.py fusion``).
"""

from __future__ import annotations

import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np

from hapticlearn.fusion import posterior_product
from hapticlearn.reproductions import corradi2017 as C


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _load():
    shared = Path(__file__).resolve().parents[2] / "shared" / "datasets" / "vt60-visuotactile"
    try:
        return C._real_vt60(shared if shared.is_dir() else None)
    except FileNotFoundError:
        return None, None


def bench_zernike(ts, baseline, n_images: int = 60) -> None:
    from hapticlearn.features._zernike import ZernikeMoments

    if ts is not None:
        raw = [np.asarray(ts[i].image("tactile"), dtype=float) for i in range(n_images)]
        geometry = ((9, 420), (9, 420))
    else:
        raw = list(np.random.default_rng(0).random((n_images, 480, 640)) * 255)
        geometry, baseline = ((9, 420), (9, 420)), None
    cfg = C.Config()
    t0 = time.perf_counter()
    discs = np.stack([C._touch_disc(img, baseline, cfg.touch_size, geometry) for img in raw])
    t_crop = time.perf_counter() - t0
    zm = ZernikeMoments(degree=cfg.zernike_degree)
    zm.fit_transform(discs[:1])  # build the cached basis
    tracemalloc.start()
    t0 = time.perf_counter()
    zm.fit_transform(discs)
    t_z = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    print(f"touch disc (baseline, crop, resize to {cfg.touch_size} px): {1e3 * t_crop / n_images:.2f} ms/image")
    print(
        f"Zernike degree {cfg.zernike_degree} on {cfg.touch_size} px discs: {1e3 * t_z / n_images:.3f} ms/image "
        f"(batch of {n_images}, peak traced {peak:.1f} MiB)"
    )
    full = np.stack([img[9:420, 9:420] for img in raw[:10]])
    t0 = time.perf_counter()
    ZernikeMoments(degree=cfg.zernike_degree).fit_transform(full)
    t_full = (time.perf_counter() - t0) / 10
    print(f"Zernike degree {cfg.zernike_degree} on full-resolution 411 px discs: {1e3 * t_full:.1f} ms/image")
    try:
        import mahotas
    except ImportError:
        print("mahotas not installed: no reference timing")
        return
    radius = cfg.touch_size / 2
    t0 = time.perf_counter()
    for d in discs[:20]:
        mahotas.features.zernike_moments(d - d.min(), radius, degree=cfg.zernike_degree)
    t_mh = (time.perf_counter() - t0) / 20
    print(
        f"mahotas.features.zernike_moments, same discs: {1e3 * t_mh:.3f} ms/image "
        f"(hapticlearn is {t_mh / (t_z / n_images):.1f}x faster)"
    )


def bench_simulation(ts, baseline) -> None:
    cfg = C.Config(n_simulations=3, n_blot_variants=1, photos_per_object=10, max_descriptors=20_000)
    if ts is None:
        print("VT60 not found: simulation benchmark skipped")
        return
    t0 = time.perf_counter()
    corpus = C.extract_corpus(ts, cfg, name="vt60", baseline=baseline, geometry=((9, 420), (9, 420)))
    stages = {k: round(v, 2) for k, v in corpus.timings.items()}
    print(
        f"features of {len(corpus.touch_features)} touches and {len(corpus.photo_object)} photos "
        f"(+ blotted): {time.perf_counter() - t0:.1f} s; stages {stages}"
    )
    for task in C.TASKS:
        res = C.accuracy_vs_touches(corpus, cfg, task, seed=0)
        print(
            f"one simulation, {task} recognition (fit 8 models, score {len(res['n_touches'])} touch counts, "
            f"2 photo conditions): {res['seconds_per_simulation']:.2f} s"
        )
    # the posterior product itself against a naive per-touch Python loop
    rng = np.random.default_rng(0)
    probas = [rng.dirichlet(np.ones(10), size=1000) for _ in range(2)]
    t0 = time.perf_counter()
    for _ in range(20):
        posterior_product(probas)
    t_vec = (time.perf_counter() - t0) / 20
    t0 = time.perf_counter()
    for i in range(1000):
        p = probas[0][i] * probas[1][i]
        p / p.sum()
    t_loop = time.perf_counter() - t0
    print(
        f"posterior_product, 1000 cases x 10 classes: {1e3 * t_vec:.3f} ms (naive loop {1e3 * t_loop:.2f} ms, "
        f"{t_loop / t_vec:.0f}x)"
    )


if __name__ == "__main__":
    ts, baseline = _load()
    bench_zernike(ts, baseline)
    bench_simulation(ts, baseline)
    print(f"peak RSS: {_peak_rss_mb():.0f} MiB")
