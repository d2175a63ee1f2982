"""The electrode PCA of the haptic images is fitted on training objects only (no test-object leakage)."""

import numpy as np

from hapticlearn.reproductions._neural_data import _set_electrode_components


def test_electrode_pca_basis_ignores_rows_outside_fit_rows():
    rng = np.random.default_rng(0)
    elec = rng.normal(size=(10, 4, 19, 8))
    train = np.arange(6)
    a = _set_electrode_components(np.zeros((10, 32, 8), dtype=np.float32), elec, fit_rows=train)
    changed = elec.copy()
    changed[6:] = rng.normal(50.0, 9.0, size=changed[6:].shape)  # wildly different test objects
    b = _set_electrode_components(np.zeros((10, 32, 8), dtype=np.float32), changed, fit_rows=train)
    np.testing.assert_allclose(a[train], b[train])  # the training images do not depend on test data
    full = _set_electrode_components(np.zeros((10, 32, 8), dtype=np.float32), changed)
    assert not np.allclose(full[train], b[train])  # fitting on every row would have let them leak in
    assert np.all(a[:, [0, 1, 2, 3]] == 0)  # only the electrode rows (4-7 of each EP) are written
    assert np.any(a[:, 4:8] != 0) and np.any(a[:, 28:32] != 0)
