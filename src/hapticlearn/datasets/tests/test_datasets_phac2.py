"""phac2-penn-bolt-features: counts, labels, splits and feature values from its PROVENANCE."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hapticlearn.datasets import PENN_ADJECTIVES, get_dataset_info, load_phac2_penn_features
from hapticlearn.datasets._phac2 import PENN_STATIC_COLUMNS

pytestmark = pytest.mark.realdata

PHAC2 = "phac2-penn-bolt-features"

POSITIVE_OBJECTS = {
    "absorbent": 11, "bumpy": 3, "compressible": 23, "cool": 9, "crinkly": 2, "fuzzy": 7,
    "hairy": 5, "hard": 23, "metallic": 3, "nice": 1, "porous": 7, "rough": 10,
    "scratchy": 6, "slippery": 9, "smooth": 28, "soft": 15, "solid": 25, "springy": 7,
    "squishy": 24, "sticky": 1, "textured": 18, "thick": 11, "thin": 2, "unpleasant": 1,
}  # fmt: skip

# adjective: (train trials, train positives, test trials, test positives, test object ids), PROVENANCE table
SPLITS = {
    "absorbent": (530, 90, 70, 20, "119 120 410 503 507 508 509"),
    "bumpy": (530, 20, 70, 10, "118 119 120 502 507 508 509"),
    "compressible": (530, 200, 70, 30, "119 120 504 507 508 509 703"),
    "cool": (530, 80, 70, 10, "119 120 502 507 508 509 703"),
    "crinkly": (530, 10, 70, 10, "119 120 318 502 507 508 509"),
    "fuzzy": (530, 60, 70, 10, "119 120 408 502 507 508 509"),
    "hairy": (530, 40, 70, 10, "118 119 120 503 507 508 509"),
    "hard": (530, 200, 70, 30, "119 120 502 504 507 508 509"),
    "metallic": (530, 20, 70, 10, "119 120 502 507 508 509 703"),
    "nice": (535, 5, 65, 5, "111 119 120 502 507 508 509"),
    "porous": (530, 60, 70, 10, "119 120 502 503 507 508 509"),
    "rough": (540, 90, 60, 10, "118 119 120 319 501 509"),
    "scratchy": (530, 50, 70, 10, "118 119 120 319 507 508 509"),
    "slippery": (530, 80, 70, 10, "119 120 502 507 508 509 703"),
    "smooth": (530, 250, 70, 30, "115 120 318 319 507 508 509"),
    "soft": (530, 130, 70, 20, "114 120 410 503 507 508 509"),
    "solid": (530, 220, 70, 30, "119 120 502 504 507 508 509"),
    "springy": (530, 60, 70, 10, "120 318 502 503 507 508 509"),
    "squishy": (530, 210, 70, 30, "119 120 503 504 507 508 509"),
    "sticky": (535, 5, 65, 5, "119 120 318 502 507 508 509"),
    "textured": (530, 160, 70, 20, "106 118 119 120 318 319 509"),
    "thick": (530, 90, 70, 20, "116 119 319 502 504 509 702"),
    "thin": (530, 10, 70, 10, "119 120 318 502 507 508 509"),
    "unpleasant": (535, 5, 65, 5, "118 119 120 502 507 508 509"),
}


@pytest.fixture(scope="module")
def feats(shared_datasets):
    return load_phac2_penn_features(shared_datasets)


def test_counts(feats):
    assert len(feats) == 600
    assert feats.metadata["object_id"].nunique() == 60 == len(feats.objects)
    assert all(sorted(runs) == list(range(1, 11)) for runs in feats.metadata.groupby("object_id")["run"].apply(list))
    assert feats.static.shape == (600, 4 * 47)
    assert feats.hmm.shape == (600, 24 * 4 * 4)
    assert feats.adjectives.shape == (60, 24) and tuple(feats.adjectives.columns) == PENN_ADJECTIVES
    assert feats.splits.shape == (600, 24)
    assert list(feats.eps.index) == ["squeeze", "hold", "slow_slide", "fast_slide"]
    assert list(feats.eps["penn_name"]) == [
        "SQUEEZE_SET_PRESSURE_SLOW",
        "HOLD_FOR_10_SECONDS",
        "SLIDE_5CM",
        "MOVE_DOWN_5CM",
    ]
    assert np.isfinite(feats.static.to_numpy()).all()
    hmm = feats.hmm.to_numpy()
    assert hmm.min() == pytest.approx(-920.31, abs=0.01) and hmm.max() == pytest.approx(-0.63, abs=0.01)
    assert list(feats.groups[:2]) == ["101", "101"] and feats.trial_ids[0] == "car_sponge_101_01"


def test_object_names(feats):
    names = feats.objects["name"]
    assert names["101"] == names["109"] == "car_sponge"
    assert names["406"] == names["408"] == "chalkboard_eraser"
    assert names["602"] == "cologne_container_"
    assert names.nunique() == 57


def test_column_names_match_the_provenance(feats, shared_datasets):
    cols = pd.read_csv(shared_datasets / PHAC2 / "_derived/feature_columns.csv")
    assert tuple(cols.loc[cols.file_kind == "static", "name"]) == PENN_STATIC_COLUMNS
    assert tuple(cols.loc[cols.file_kind == "hmm", "name"]) == feats.hmm_feature_names
    assert feats.static.columns[0] == "squeeze__pdc_rise_count_f0"
    assert feats.static.columns[-1] == "fast_slide__elec_pc4_c5"
    assert feats.hmm.columns[0] == "absorbent__squeeze__hmm_pac"


def test_adjective_matrix_equals_the_reference_csv(feats, shared_datasets):
    ref = pd.read_csv(shared_datasets / PHAC2 / "_derived/adjective_labels_by_object.csv", dtype={"object_id": str})
    assert list(feats.adjectives.index) == list(ref["object_id"])
    assert list(feats.objects.loc[ref["object_id"], "name"]) == list(ref["object_name"])
    np.testing.assert_array_equal(feats.adjectives.to_numpy(), ref[list(PENN_ADJECTIVES)].to_numpy())
    assert feats.adjectives.sum().to_dict() == POSITIVE_OBJECTS
    # and the table derived independently for the HOLD dataset
    other = pd.read_csv(
        shared_datasets / "pr2-biotac-hold-6obj/phac_object_adjectives_24.csv", dtype={"object_id": str}
    )
    other = other.set_index("object_id").loc[list(feats.adjectives.index), list(PENN_ADJECTIVES)]
    np.testing.assert_array_equal(other.to_numpy(), feats.adjectives.to_numpy())


def test_acrylic_is_exactly_cool_hard_slippery_smooth_solid(feats):
    row = feats.adjectives.loc["211"]
    assert sorted(row[row == 1].index) == ["cool", "hard", "slippery", "smooth", "solid"]


def test_trial_labels(feats):
    y = feats.labels("absorbent")
    assert y.shape == (600,) and y.sum() == 110
    assert feats.labels().shape == (600, 24)
    assert feats.labels().sum() == 10 * sum(POSITIVE_OBJECTS.values())
    with pytest.raises(KeyError, match="unknown adjective 'shiny'"):
        feats.labels("shiny")


@pytest.mark.parametrize("adjective", sorted(SPLITS))
def test_penn_split_sizes(feats, adjective):
    n_train, pos_train, n_test, pos_test, test_objects = SPLITS[adjective]
    train, test = feats.split_indices(adjective)
    y = feats.labels(adjective)
    assert (len(train), y[train].sum(), len(test), y[test].sum()) == (n_train, pos_train, n_test, pos_test)
    assert feats.split_objects(adjective)["test"] == test_objects.split()
    assert feats.is_object_disjoint(adjective) == (adjective not in ("nice", "sticky", "unpleasant"))
    folds = list(feats.predefined_split(adjective).split())
    assert len(folds) == 1
    np.testing.assert_array_equal(folds[0][0], train)
    np.testing.assert_array_equal(folds[0][1], test)


def test_runs_split_five_five(feats):
    def train_runs(adjective, object_id):
        train, _ = feats.split_indices(adjective)
        meta = feats.metadata.iloc[train]
        return sorted(meta.loc[meta.object_id == object_id, "run"])

    assert train_runs("nice", "111") == [1, 3, 8, 9, 10]
    assert train_runs("sticky", "509") == [4, 5, 8, 9, 10]
    assert train_runs("unpleasant", "502") == [3, 4, 5, 6, 7]


def test_splits_equal_the_derived_csv(feats, shared_datasets):
    ref = pd.read_csv(shared_datasets / PHAC2 / "_derived/splits_by_adjective.csv", dtype={"object_id": str})
    assert len(ref) == 1440 and (ref["split"] == "both").sum() == 3
    for adjective, rows in ref.groupby("adjective"):
        sides = (
            pd.Series(feats.splits[adjective].to_numpy())
            .groupby(feats.groups)
            .agg(lambda s: s.iloc[0] if s.nunique() == 1 else "both")
        )
        assert sides.loc[rows["object_id"]].tolist() == rows["split"].tolist(), adjective


@pytest.mark.parametrize(
    "trial, ep, column, value",
    [
        ("acrylic_211_01", "hold", "gripper_min", 0.012686070584631219),
        ("acrylic_211_01", "hold", "gripper_mean", 0.012694022962692068),
        ("acrylic_211_01", "hold", "pdc_rise_count_f0", 0.835340624961816),
        ("acrylic_211_01", "hold", "pdc_max_f0", 290.95209452201937),
        ("acrylic_211_01", "hold", "tdc_exp_fit_f0", 757.3004131530613),
        ("acrylic_211_01", "hold", "elec_pc1_c0", -24.60140612682325),
        ("car_sponge_101_01", "squeeze", "pdc_rise_count_f0", 1.246080857644813),
        ("car_sponge_101_01", "squeeze", "pac_energy_f0", 24.125245084317374),
        ("car_sponge_101_01", "squeeze", "pac_sc_f0", 1.3665932376214893),
        ("brick_508_01", "slow_slide", "transform_distance", 0.02721247763990947),
        ("brick_508_01", "slow_slide", "tac_area_f0", 52408.937299034864),
        ("brick_508_01", "slow_slide", "pac_sv_f0", 133.7994658961645),
        ("steel_vase_702_05", "fast_slide", "transform_distance", 0.025184463708270377),
        ("steel_vase_702_05", "fast_slide", "pac_energy_f1", 925.443239326946),
        ("steel_vase_702_05", "fast_slide", "elec_pc2_c0", -121.69936753337294),
        ("steel_vase_702_05", "fast_slide", "elec_pc4_c5", 8.133820791095395e-09),
        ("kitchen_sponge_114_02", "hold", "tdc_exp_fit_f0", 308363007.05435014),
    ],
)
def test_static_feature_values(feats, trial, ep, column, value):
    assert feats.static.loc[trial, f"{ep}__{column}"] == value
    assert feats.static_features(ep).loc[trial, column] == value


def test_static_features_equal_the_derived_csvs(feats, shared_datasets):
    for ep, penn in feats.eps["penn_name"].items():
        ref = pd.read_csv(
            shared_datasets / PHAC2 / f"_derived/static_features_{penn}.csv",
            index_col="trial",
            float_precision="round_trip",
        )
        assert list(ref.index) == list(feats.trial_ids)
        np.testing.assert_array_equal(feats.static_features(ep).to_numpy(), ref[list(PENN_STATIC_COLUMNS)].to_numpy())


def test_hmm_values(feats):
    absorbent = feats.hmm_scores("absorbent", "hold")
    assert list(absorbent.loc["kleenex_package_313_10"]) == [
        -1.8101375459760698, -16.913173070858182, -2.2155737160044175, -11.421012609034218,
    ]  # fmt: skip
    assert list(absorbent.loc["eco_flex_stiff_509_10"]) == [
        -2.871009506661333, -44.557791214595795, -2.5032557884561966, -16.25011824279478,
    ]  # fmt: skip
    smooth = feats.hmm_scores("smooth", ["slow_slide"])
    assert list(smooth.loc["brick_508_08"]) == [
        -29.255801932626092, -2.0557273870542385, -1.9878330741586212, -6.683562122556901,
    ]  # fmt: skip
    assert feats.hmm_scores("smooth").shape == (600, 16)
    assert feats.hmm_is_leaky


def test_features_design_matrix(feats):
    X = feats.features()
    assert X.shape == (600, 188)
    assert feats.features(["hold"], hmm_adjective="hard").shape == (600, 47 + 4)
    with pytest.raises(KeyError, match="unknown EP 'tap'"):
        feats.features("tap")


def test_registry_loader_and_description(feats):
    assert get_dataset_info(PHAC2).loader is load_phac2_penn_features
    assert "leaky" in feats.DESCR and "Chu" in feats.DESCR
    assert feats.provenance["dataset"] == PHAC2
    assert "600 trials" in repr(feats)
