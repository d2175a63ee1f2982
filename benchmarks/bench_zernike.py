"""Zernike moments per image: hapticlearn's cached-basis matrix product vs a per-pixel loop and mahotas.

Prints wall time per image, the ratio to each reference measured in the same run, and the peak
memory of the vectorised path (tracemalloc). ``ZernikeMoments`` runs its basis product with one BLAS
thread; the same product under the default BLAS threading is timed beside it, paired in the same run
(issue 20: the default OpenBLAS threading oversubscribed a shared machine).
``python benchmarks/bench_zernike.py [--full]``;
``--full`` also times the naive loop at the VT60 size (slow: seconds per image).
"""

from __future__ import annotations

import os
import sys
import time
import tracemalloc

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from hapticlearn.features import ZernikeMoments
from hapticlearn.features._zernike import _cached_basis, _zernike_naive

try:
    import mahotas
except ImportError:  # pragma: no cover
    mahotas = None


def _per_image(fn, n: int) -> float:
    start = time.perf_counter()
    fn()
    return (time.perf_counter() - start) / n


def bench(size: tuple[int, int], radius: float, degree: int, n_images: int, n_naive: int) -> None:
    rng = np.random.default_rng(0)
    images = rng.random((n_images, *size)) + 0.1
    center = ((size[0] - 1) / 2, (size[1] - 1) / 2)
    z = ZernikeMoments(degree=degree, radius=radius, center=center, normalise="sum")
    _cached_basis.cache_clear()
    cold = _per_image(lambda: z.transform(images[:1]), 1)  # includes building the basis
    tracemalloc.start()
    warm = _per_image(lambda: z.transform(images), n_images)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    print(
        f"\n{size[0]}x{size[1]} px, radius {radius:g}, degree {degree} "
        f"({len(z.get_feature_names_out())} moments), {n_images} images"
    )
    print(f"  hapticlearn (cached basis, batch)  {warm * 1e3:9.3f} ms/image   peak {peak:.1f} MiB")
    print(f"  hapticlearn (first call, + basis)  {cold * 1e3:9.3f} ms/image")
    inside, basis = _cached_basis(size, float(radius), center, degree)

    def default_threads():  # the library's batches, without its one-thread limit
        with threadpool_limits(None):
            for start in range(0, n_images, 64):
                pixels = images[start : start + 64].reshape(-1, size[0] * size[1])[:, inside]
                z._magnitudes((pixels / pixels.sum(axis=1, keepdims=True)) @ basis.T)

    t_thr = _per_image(default_threads, n_images)
    print(f"  same product, default BLAS threads {t_thr * 1e3:9.3f} ms/image   ratio {t_thr / warm:7.1f}x")
    ours = z.transform(images[:1])[0]
    if mahotas is not None:
        k = min(n_images, 20)
        t_mh = _per_image(
            lambda: [mahotas.features.zernike_moments(im, radius, degree, cm=center) for im in images[:k]], k
        )
        err = np.abs(mahotas.features.zernike_moments(images[0], radius, degree, cm=center) - ours).max()
        print(
            f"  mahotas.features.zernike_moments  {t_mh * 1e3:9.3f} ms/image   ratio {t_mh / warm:7.1f}x"
            f"  (max |diff| {err:.1e})"
        )
    if n_naive:
        t_nv = _per_image(lambda: [_zernike_naive(im, degree, radius, center) for im in images[:n_naive]], n_naive)
        err = np.abs(_zernike_naive(images[0], degree, radius, center) - ours).max()
        print(
            f"  naive per-pixel Python loop       {t_nv * 1e3:9.3f} ms/image   ratio {t_nv / warm:7.1f}x"
            f"  (max |diff| {err:.1e})"
        )


if __name__ == "__main__":
    full = "--full" in sys.argv
    blas = [f"{i['internal_api']} {i['num_threads']} threads" for i in threadpool_info() if i["user_api"] == "blas"]
    print(f"BLAS: {', '.join(blas) or 'none found'}; load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    bench((64, 64), 32, 8, n_images=200, n_naive=2)
    bench((120, 160), 51, 15, n_images=200, n_naive=1 if full else 0)
    bench((240, 320), 102, 15, n_images=100, n_naive=1 if full else 0)
