"""Tiny simulated corpora shared by the simulator's tests (generated once per session)."""

from __future__ import annotations

import pytest

from hapticlearn.sim import simulate


@pytest.fixture(scope="session")
def phac_tiny():
    return simulate("phac", size="tiny", random_state=0)


@pytest.fixture(scope="session")
def vhac_tiny():
    return simulate("vhac", size="tiny", random_state=0)


@pytest.fixture(scope="session")
def nico_tiny():
    return simulate("nico", size="tiny", random_state=0)


@pytest.fixture(scope="session")
def vt_tiny():
    return simulate("vt", size="tiny", random_state=0)
