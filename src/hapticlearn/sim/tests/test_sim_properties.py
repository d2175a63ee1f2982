"""Property tests of the simulator's building blocks."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hapticlearn.sim._objects import FAMILIES, family_counts
from hapticlearn.sim._physics import ContactLaw, contact_age, quantise, upsample_linear


@given(st.integers(1, 500))
def test_family_counts_add_up_and_cover_every_family(n):
    counts = family_counts(n)
    assert sum(counts.values()) == n
    if n >= len(FAMILIES):
        assert min(counts.values()) >= 1


@settings(max_examples=20, deadline=None)
@given(st.floats(0.01, 2000.0), st.floats(10.0, 80.0))
def test_contact_law_is_monotone_and_invertible(stiffness, thickness):
    law = ContactLaw(stiffness, thickness)
    pen = np.linspace(-1.0, 0.45 * thickness + 3.0, 400)
    force = law.force(pen)
    assert (np.diff(force) >= -1e-12).all() and force[pen <= 0].max() == 0.0
    for f in (0.5, 2.0, 5.0):
        assert abs(law.force(law.penetration(f)) - f) < 0.02 * f
    d_skin, d_obj = law.split(np.array([5.0]))
    assert abs(d_skin[0] + d_obj[0] - law.penetration(5.0)) < 1e-6
    # a stiffer object needs less travel for the same force
    assert ContactLaw(stiffness * 4, thickness).penetration(5.0) < law.penetration(5.0)


@given(st.lists(st.booleans(), min_size=1, max_size=60))
def test_contact_age_counts_frames_since_touch(flags):
    mask = np.array(flags)
    age = contact_age(mask, 0.01)
    run = 0
    for i, touching in enumerate(flags):
        run = run + 1 if touching else 0
        assert abs(age[i] - run * 0.01) < 1e-12


def test_upsample_and_quantise_golden_values():
    up = upsample_linear(np.array([0.0, 22.0, 22.0]), 22)
    assert up.shape == (66,) and up[11] == 11.0 and up[22] == 22.0 and up[-1] == 22.0
    assert quantise(np.array([-3.2, 1.5, 2.5, 5000.0])).tolist() == [0.0, 2.0, 2.0, 4095.0]
