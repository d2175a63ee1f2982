"""Reading and writing: the hapticlearn HDF5 format and importers of users' own recordings."""

from ._hdf5 import FORMAT_NAME, SCHEMA_VERSION, FormatError, H5LazyArray, read_trialset, write_trialset
from ._import_csv import import_csv
from ._import_errors import ImportReport, ImportValidationError, SkippedItem
from ._import_npz import import_npz
from ._import_rosbag import import_rosbag
from ._import_spec import ImportSpec
from ._import_table import import_table

__all__ = [
    "FORMAT_NAME",
    "SCHEMA_VERSION",
    "FormatError",
    "H5LazyArray",
    "read_trialset",
    "write_trialset",
    "ImportReport",
    "ImportSpec",
    "ImportValidationError",
    "SkippedItem",
    "import_csv",
    "import_npz",
    "import_rosbag",
    "import_table",
]
