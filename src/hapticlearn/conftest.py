"""Test fixtures for the whole package: a temporary data home, no network, the shared real datasets."""

from __future__ import annotations

import os
import socket
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# CI draws the same hypothesis examples every run, so a landing never depends on luck;
# locally the examples are random and keep exploring.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

#: ``../shared/datasets`` beside the repository (present on developer machines and in CI).
SHARED_DATASETS = Path(__file__).resolve().parents[3] / "shared" / "datasets"


@pytest.fixture(autouse=True, scope="session")
def _tmp_data_home(tmp_path_factory):
    """Point ``HAPTICLEARN_DATA`` at a temporary folder so tests never touch the user's data home."""
    old = os.environ.get("HAPTICLEARN_DATA")
    os.environ["HAPTICLEARN_DATA"] = str(tmp_path_factory.mktemp("hapticlearn_data"))
    os.environ.setdefault("MPLBACKEND", "Agg")
    yield
    if old is None:
        os.environ.pop("HAPTICLEARN_DATA", None)
    else:
        os.environ["HAPTICLEARN_DATA"] = old


@pytest.fixture(autouse=True)
def _torch_one_thread():
    """torch computes on one thread in tests, wherever torch was imported (collection, or an earlier test).

    ``make test`` already runs one test file per core (``-n 2``); a second intra-op thread per worker made
    training spin-wait for a busy core (a docs example took ~10x the CPU it needs). Results then also do
    not depend on the machine's core count. Test files that set their own thread count still do.
    """
    torch = sys.modules.get("torch")
    if hasattr(torch, "set_num_threads") and torch.get_num_threads() != 1:
        torch.set_num_threads(1)


@pytest.fixture(autouse=True)
def _no_network(monkeypatch):
    """Any attempt to open a network connection in a test fails loudly."""

    real_connect = socket.socket.connect

    def guard(self, address, *args, **kwargs):
        host = address[0] if isinstance(address, tuple) else None
        if host is not None and host not in ("127.0.0.1", "localhost", "::1"):
            raise RuntimeError(f"tests must not use the network (tried to connect to {host})")
        return real_connect(self, address, *args, **kwargs)

    monkeypatch.setattr(socket.socket, "connect", guard)


@pytest.fixture(scope="session")
def shared_datasets() -> Path:
    """The folder of real corpora; tests that need it skip with a reason where it is absent."""
    if not SHARED_DATASETS.is_dir():
        pytest.skip(f"real datasets not found at {SHARED_DATASETS} (they live in ../shared/datasets)")
    return SHARED_DATASETS
