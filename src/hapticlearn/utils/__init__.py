"""Shared helpers: logging and progress bars, run records and atomic JSON writes, system information."""

from ._logging import logger, progress, set_log_level, status
from ._records import run_record, to_jsonable, write_json
from ._sysinfo import sys_info

__all__ = ["logger", "progress", "set_log_level", "status", "run_record", "sys_info", "to_jsonable", "write_json"]
