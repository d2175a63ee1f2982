"""The calibration report: statistics on fixed inputs (golden values), the report on tiny corpora, determinism."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation._calibration import (
    _auc_columns,
    calibrate_simulator,
    held_out_single_feature_auc,
    hold_statistics,
    icc,
    ks_distance,
    signed_log,
    single_feature_tree_f1,
)
from hapticlearn.sim import DIFFICULTIES, grade_properties, make_objects, simulate

calibrate = calibrate_simulator


@pytest.fixture(scope="module")
def phac_tiny():
    return simulate("phac", size="tiny", random_state=0)


def test_icc_golden():
    # means 1.5 and 4: MSB 6.25, MSW 1.25, k 2 -> (6.25 - 1.25) / (6.25 + 1.25)
    assert icc([1.0, 2.0, 3.0, 5.0], ["a", "a", "b", "b"]) == pytest.approx(2 / 3)
    assert icc([1.0, 1.0, 2.0, 2.0], ["a", "a", "b", "b"]) == pytest.approx(1.0)
    assert np.isnan(icc([1.0, 1.0, 1.0, 1.0], ["a", "a", "b", "b"]))  # constant: undefined
    assert np.isnan(icc([1.0, 2.0], ["a", "b"]))  # one trial per object: no within-object variance


def test_ks_and_signed_log_golden():
    assert ks_distance([0.0, 1.0, 2.0], [0.5, 1.5, 2.5]) == pytest.approx(1 / 3)
    assert ks_distance([0.0, 1.0], [5.0, 6.0, np.nan]) == pytest.approx(1.0)  # NaN ignored
    assert np.isnan(ks_distance([np.nan], [1.0]))
    np.testing.assert_allclose(signed_log([0.0, np.e - 1, -(np.e - 1), np.inf]), [0.0, 1.0, -1.0, 0.0])


def test_auc_columns_golden():
    X = np.array([[1.0, 1.0], [2.0, 3.0], [3.0, 2.0], [4.0, 4.0]])
    np.testing.assert_allclose(_auc_columns(X, np.array([0, 0, 1, 1])), [1.0, 0.75])
    assert np.isnan(_auc_columns(X, np.zeros(4, int))).all()


def _separable(n_objects=10, n_trials=4, seed=0):
    rng = np.random.default_rng(seed)
    groups = np.repeat([f"o{i}" for i in range(n_objects)], n_trials)
    y_obj = np.arange(n_objects) % 2
    y = np.repeat(y_obj, n_trials)
    X = rng.normal(size=(y.size, 3))
    X[:, 1] = y * 5.0 + rng.normal(0, 0.1, y.size)  # column 1 gives the label away
    return X, y, groups


def test_single_feature_statistics_find_the_giveaway_column():
    X, y, groups = _separable()
    auc, column = held_out_single_feature_auc(X, y, groups)
    assert auc == pytest.approx(1.0) and column == 1
    f1, column, majority = single_feature_tree_f1(X, y, groups)
    assert f1 == pytest.approx(1.0) and column == 1
    assert majority < 0.5  # predicting the training majority of each fold is wrong half the time or worse


def test_grade_overlap_moves_some_grades_only_when_asked():
    objects = make_objects(60, difficulty="medium", random_state=0)
    exact = grade_properties(objects)
    pd.testing.assert_frame_equal(exact, objects[exact.columns])  # medium: fixed bins, as before
    blurred = grade_properties(objects, overlap=0.35, random_state=0)
    assert (blurred != exact).any().any() and (blurred == exact).mean().mean() > 0.5
    pd.testing.assert_frame_equal(blurred, grade_properties(objects, overlap=0.35, random_state=0))
    for grade, (lo, hi) in {"hardness": (1, 6), "thermal_conductivity": (1, 6), "roughness": (1, 4)}.items():
        assert blurred[grade].between(lo, hi).all()
    with pytest.raises(ValueError, match="overlap"):
        grade_properties(objects, overlap=-1)


def test_calibrated_is_a_documented_preset_and_the_old_ones_keep_their_knobs():
    assert set(DIFFICULTIES) == {"easy", "medium", "hard", "calibrated"}
    assert all(set(k) == set(DIFFICULTIES["calibrated"]) for k in DIFFICULTIES.values())
    for name in ("easy", "medium", "hard"):
        assert DIFFICULTIES[name]["force_jitter"] == 0 and DIFFICULTIES[name]["grade_overlap"] == 0
    assert DIFFICULTIES["calibrated"]["grade_overlap"] > 0 and DIFFICULTIES["calibrated"]["stiffness_jitter"] > 1


def test_calibrated_is_medium_where_there_is_nothing_to_calibrate_against():

    a = simulate("nico", n_objects=3, n_trials=2)
    b = simulate("nico", n_objects=3, n_trials=2, difficulty="medium")
    assert list(a) == list(b)  # the same trials, byte for byte (only the provenance names the difficulty)
    pd.testing.assert_frame_equal(a.objects, b.objects)
    assert a.provenance["difficulty"] == "calibrated" and b.provenance["difficulty"] == "medium"


def test_hold_statistics_on_simulated_holds(phac_tiny):
    st = hold_statistics(phac_tiny[:4])
    assert len(st) == 8  # 4 trials x 2 fingers
    assert (st["pdc_noise"] > 0).all() and (st["electrode_spread"] > 0).all()
    assert st["pdc_level"].between(0, 4095).all()


def test_report_without_real_data_skips_and_says_why(tmp_path):
    report = calibrate(tmp_path / "out", data_home=tmp_path / "nothing")  # nothing to compare: nothing simulated
    assert set(report.skipped) == {"phac2-penn-bolt-features", "pr2-biotac-hold-6obj", "biotac-slide-20mat",
                                   "vt60-visuotactile"}  # fmt: skip
    assert report.table.empty
    text = (tmp_path / "out" / "calibration.md").read_text()
    assert "skipped" in text and "pr2-biotac-hold-6obj" in text
    with pytest.raises(FileExistsError):
        calibrate(tmp_path / "out", data_home=tmp_path / "nothing")


@pytest.mark.slow  # reads the 60 real HOLD trials twice (~20 s of CPU)
def test_report_on_the_real_hold_trials_is_deterministic(tmp_path, shared_datasets, phac_tiny):
    a = calibrate(tmp_path / "a", data_home=shared_datasets, parts=("hold",), sim_trials=phac_tiny)
    b = calibrate(None, data_home=shared_datasets, parts=("hold",), sim_trials=phac_tiny)
    pd.testing.assert_frame_equal(a.table, b.table)
    medians = a.table[a.table["statistic"] == "median"].set_index("item")
    assert len(medians) == 14  # 3 DC channels x (level, noise), 2 electrode, 2 PAC, 4 bands
    real = medians["real"]
    # raw BioTac counts: the real DC channels move by under one count from frame to frame (MAD of the difference 0)
    assert real["pdc_noise"] == 0 and 0 < real["pac_noise"] < 5 and 1500 < real["pac_level"] < 2500
    assert (tmp_path / "a" / "sim_hold.png").stat().st_size < 200_000
    assert (tmp_path / "a" / "calibration.csv").exists()


def test_cli_calibrate_writes_the_folder(tmp_path):
    runner = CliRunner()
    out = tmp_path / "cal"
    args = ["simulate", "--calibrate", "--size", "tiny", "--data-home", str(tmp_path / "none"), "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "skipped vt60-visuotactile" in result.output
    assert (out / "calibration.md").exists() and (out / "calibration.csv").exists()
    again = runner.invoke(app, args)
    assert again.exit_code == 1 and "exists" in again.output


@pytest.mark.slow
def test_full_report_on_tiny_presets(tmp_path, shared_datasets):
    report = calibrate(tmp_path / "r", size="tiny", data_home=shared_datasets, max_slides=40)
    assert not report.skipped
    par = report.parity().set_index(["statistic", "item"])
    assert ("honest_f1_mean", "matched") in par.index
    assert {"hardness", "thermal_conductivity", "roughness", "texture"} <= set(
        report.table.loc[report.table["statistic"] == "tree1_f1_grade", "item"]
    )
    assert all(p.stat().st_size < 200_000 for p in report.figures.values())


class _FakePenn:
    """The part of ``PennFeatures`` that :func:`sim_to_real` reads: 12 objects × 5 trials, two adjectives."""

    def __init__(self, X: np.ndarray, Y: np.ndarray, groups: np.ndarray) -> None:
        self.static = pd.DataFrame(X, columns=["f0", "f1"])
        self.adjective_names = ["soft", "hard"]
        self.groups = groups
        self._Y = Y

    def labels(self) -> np.ndarray:
        return self._Y


def test_sim_to_real_arms_on_separable_data():
    from hapticlearn.evaluation import sim_to_real

    rng = np.random.default_rng(0)
    groups = np.repeat([f"o{i}" for i in range(12)], 5)
    soft = np.repeat(np.arange(12) % 2, 5)
    Y = np.column_stack([soft, 1 - soft])
    X = np.column_stack([soft * 4.0 + rng.normal(0, 0.1, 60), rng.normal(0, 1, 60)])
    sim_X = pd.DataFrame(X * 3.0 + 1.0, columns=["f0", "f1"])  # another scale: each domain standardised on its own
    sim_Y = pd.DataFrame(Y, columns=["soft", "hard"])
    table = sim_to_real(sim_X, sim_Y, _FakePenn(X, Y, groups), n_repeats=2, random_state=0)
    f1 = table.pivot(index="adjective", columns="arm", values="f1")
    assert set(f1.columns) == {"sim_only", "real_only", "real_plus_sim", "chance", "majority"}
    assert (f1[["sim_only", "real_only", "real_plus_sim"]] == 1.0).all().all()
    assert (f1["majority"] == 0.0).all() and np.allclose(f1["chance"], 0.5)
    assert table.groupby("adjective")["n_folds"].nunique().eq(1).all()  # every arm on the same folds
