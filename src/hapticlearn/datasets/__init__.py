"""Real datasets: a registry with checksums, a data home, and loaders that return TrialSets."""

from ._base import (
    DATA_HOME_ENV,
    DatasetInfo,
    DatasetNotFoundError,
    VerifyReport,
    convert_dataset,
    dataset_path,
    get_data_home,
    get_dataset_info,
    list_datasets,
    load_dataset,
    register_dataset,
    verify_dataset,
)
from ._images import LazyImage
from ._phac2 import (
    PENN_ADJECTIVES,
    PENN_EPS,
    PENN_HMM_COLUMNS,
    PENN_STATIC_COLUMNS,
    PennFeatures,
    load_phac2_penn_features,
)
from ._pr2 import load_pr2_biotac_hold
from ._safe_pickle import UnsafePickleError
from ._slide import load_biotac_slide
from ._vt60 import load_vt60, load_vt60_baseline

__all__ = [
    "DATA_HOME_ENV",
    "DatasetInfo",
    "DatasetNotFoundError",
    "LazyImage",
    "PENN_ADJECTIVES",
    "PENN_EPS",
    "PENN_HMM_COLUMNS",
    "PENN_STATIC_COLUMNS",
    "PennFeatures",
    "UnsafePickleError",
    "VerifyReport",
    "convert_dataset",
    "dataset_path",
    "get_data_home",
    "get_dataset_info",
    "load_biotac_slide",
    "list_datasets",
    "load_dataset",
    "load_phac2_penn_features",
    "load_pr2_biotac_hold",
    "load_vt60",
    "load_vt60_baseline",
    "register_dataset",
    "verify_dataset",
]
