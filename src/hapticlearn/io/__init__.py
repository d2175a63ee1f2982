"""Reading and writing: the hapticlearn HDF5 format and importers of users' own recordings."""

from ._hdf5 import FORMAT_NAME, SCHEMA_VERSION, FormatError, H5LazyArray, read_trialset, write_trialset

__all__ = ["FORMAT_NAME", "SCHEMA_VERSION", "FormatError", "H5LazyArray", "read_trialset", "write_trialset"]
