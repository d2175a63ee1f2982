"""Reading and writing: the hapticlearn HDF5 format and importers of users' own recordings."""

from ._corpus import ShardedTrialSet, open_corpus, transform_by_shard, write_corpus
from ._dataframe import DATAFRAME_COLUMNS, from_dataframe, to_dataframe
from ._hdf5 import (
    COMPRESSIONS,
    DEFAULT_COMPRESSION,
    FORMAT_NAME,
    READABLE_VERSIONS,
    SCHEMA_VERSION,
    FormatError,
    H5LazyArray,
    read_trialset,
    write_trialset,
)
from ._import_csv import import_csv
from ._import_errors import ImportReport, ImportValidationError, SkippedItem
from ._import_npz import import_npz
from ._import_rosbag import import_rosbag
from ._import_spec import ImportSpec
from ._import_table import import_table
from ._lerobot import export_lerobot, import_lerobot
from ._mne import MNE_UNITS, from_mne, to_mne
from ._nwb import from_nwb, to_nwb

__all__ = [
    "DATAFRAME_COLUMNS",
    "MNE_UNITS",
    "from_dataframe",
    "from_mne",
    "from_nwb",
    "to_dataframe",
    "to_mne",
    "to_nwb",
    "COMPRESSIONS",
    "DEFAULT_COMPRESSION",
    "FORMAT_NAME",
    "READABLE_VERSIONS",
    "SCHEMA_VERSION",
    "FormatError",
    "H5LazyArray",
    "read_trialset",
    "write_trialset",
    "ShardedTrialSet",
    "open_corpus",
    "transform_by_shard",
    "write_corpus",
    "ImportReport",
    "ImportSpec",
    "ImportValidationError",
    "SkippedItem",
    "import_csv",
    "import_npz",
    "import_rosbag",
    "import_table",
    "import_lerobot",
    "export_lerobot",
]
