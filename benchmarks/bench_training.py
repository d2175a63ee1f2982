"""Training throughput (samples/s) of every torch model of hapticlearn, at the papers' input sizes.

For each model: one warm-up epoch, then one timed epoch through the skorch engine (``fit``), and the same
module trained by a plain torch loop (the reference) in the same run; the ratio is the engine's overhead.
Peak resident memory comes from ``resource.getrusage``. ``benchmarks/gpu_training.py`` runs the same on CUDA.

Usage: ``python benchmarks/bench_training.py [--device cpu|cuda] [--threads 1] [--quick]``
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))


def cases(quick: bool = False):
    """(name, estimator factory, input shape(s), n_cases, y kind) at the papers' sizes and batch sizes."""
    from hapticlearn.fusion import DeepFusionClassifier
    from hapticlearn.models.torch import (
        HapticImageCNNClassifier,
        MultitaskClassifier,
        NicoCNNClassifier,
        NicoLSTMClassifier,
        NicoMLPClassifier,
        TactileCNNClassifier,
        VisualClassifier,
    )

    s = 0.25 if quick else 1.0
    return [
        ("tactile_cnn PHAC 32x150 b4", lambda: TactileCNNClassifier(batch_size=4), (32, 150), int(400 * s), 2),
        ("tactile_cnn VHAC 4x300 b4", lambda: TactileCNNClassifier(batch_size=4), (4, 300), int(400 * s), 2),
        ("haptic_image_cnn 32x32 b1000", lambda: HapticImageCNNClassifier(batch_size=1000), (32, 32), int(4000 * s), 6),
        ("nico_cnn 8x52 b36", lambda: NicoCNNClassifier(), (8, 52), int(720 * s), 16),
        ("nico_lstm 8x52 b28", lambda: NicoLSTMClassifier(), (8, 52), int(560 * s), 16),
        ("nico_mlp 8x52 b76", lambda: NicoMLPClassifier(), (8, 52), int(1520 * s), 16),
        ("visual small 3x64x64 b4", lambda: VisualClassifier(batch_size=4), (3, 64, 64), int(200 * s), 2),
        (
            "efficientnet_lite0 3x224x224 b4",
            lambda: VisualClassifier(backbone="efficientnet_lite0", batch_size=4),
            (3, 224, 224),
            int(32 * s),
            2,
        ),
        (
            "multitask mmm PHAC 32x150+3x64x64 b4",
            lambda: MultitaskClassifier(method="mmm", tasks=[("a", 24), ("c", 8, "multiclass")], batch_size=4),
            {"tactile": (32, 150), "image": (3, 64, 64)},
            int(200 * s),
            "multitask",
        ),
        (
            "multitask cross_stitch PHAC b4",
            lambda: MultitaskClassifier(method="cross_stitch", tasks=[("a", 24), ("c", 8, "multiclass")], batch_size=4),
            {"tactile": (32, 150), "image": (3, 64, 64)},
            int(200 * s),
            "multitask",
        ),
        (
            "deep fusion lowrank 64+32 b64",
            lambda: DeepFusionClassifier(kind="lowrank"),
            {"vision": (64,), "touch": (32,)},
            int(4000 * s),
            3,
        ),
    ]


def _data(shape, n, y_kind, rng):
    if isinstance(shape, dict):
        X = {k: rng.normal(size=(n, *v)).astype(np.float32) for k, v in shape.items()}
    else:
        X = rng.normal(size=(n, *shape)).astype(np.float32)
    if y_kind == "multitask":
        y = np.hstack([(rng.random((n, 24)) < 0.3).astype(int), np.eye(8, dtype=int)[rng.integers(0, 8, n)]])
    else:
        y = np.arange(n) % int(y_kind)
    return X, y


def _plain_loop(est, X, y, device):
    """The reference: the fitted estimator's module and loss, trained by a bare loop for one epoch."""
    import torch

    module, criterion = est.module_, est.criterion_
    optimizer = type(est.optimizer_)(module.parameters(), lr=est.lr)
    y_enc = torch.as_tensor(est._encode_y(y))
    n = len(y_enc)
    X = est._model_view(est._check_X(X, reset=False))  # what the module sees
    tensors = {k: torch.as_tensor(v) for k, v in X.items()} if isinstance(X, dict) else torch.as_tensor(X)
    module.train()
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    start = time.perf_counter()
    perm = torch.randperm(n)
    for i in range(0, n, est.batch_size):
        idx = perm[i : i + est.batch_size]
        if isinstance(tensors, dict):
            out = module(**{k: v[idx].to(device) for k, v in tensors.items()})
        else:
            out = module(tensors[idx].to(device))
        loss = criterion(out, y_enc[idx].to(device))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    return n / (time.perf_counter() - start)


def measure(device: str = "cpu", quick: bool = False, only: str | None = None) -> list[dict]:
    """Throughput rows for every case on ``device``."""
    rng = np.random.default_rng(0)
    rows = []
    for name, factory, shape, n, y_kind in cases(quick):
        if only and only not in name:
            continue
        X, y = _data(shape, n, y_kind, rng)
        est = factory().set_params(max_epochs=2, validation_fraction=0, device=device, random_state=0, patience=None)
        start = time.perf_counter()
        est.fit(X, y)
        wall = time.perf_counter() - start
        engine = n / est.history_[-1]["dur"]  # epoch 2: after the warm-up epoch
        plain = _plain_loop(est, X, y, device)
        rows.append(
            {
                "model": name,
                "n_parameters": est.n_parameters_,
                "n_cases": n,
                "engine_samples_per_s": engine,
                "plain_samples_per_s": plain,
                "engine_over_plain": engine / plain,
                "fit_wall_s": wall,
            }
        )
        print(f"{name:40s} {est.n_parameters_:>10,d} {engine:>12.1f} {plain:>12.1f} {engine / plain:>7.2f}", flush=True)
    return rows


def main(argv=None) -> None:
    import torch

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1: comparable runs)")
    parser.add_argument("--quick", action="store_true", help="a quarter of the cases per model")
    parser.add_argument("--only", default=None, help="run the models whose name contains this")
    args, _ = parser.parse_known_args(argv)  # run_all.py passes its own selection arguments
    torch.set_num_threads(args.threads)
    label = torch.cuda.get_device_name(0) if args.device.startswith("cuda") else f"CPU, {args.threads} thread(s)"
    print(f"training throughput on {label}; torch {torch.__version__}")
    print(f"{'model':40s} {'params':>10s} {'engine/s':>12s} {'plain/s':>12s} {'ratio':>7s}")
    start = time.perf_counter()
    measure(args.device, args.quick, args.only)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"total wall time {time.perf_counter() - start:.1f} s, peak RSS {peak:.0f} MiB")
    if args.device.startswith("cuda"):
        print(f"peak CUDA memory {torch.cuda.max_memory_allocated() / 2**20:.0f} MiB")


if __name__ == "__main__":
    main(sys.argv[1:])
