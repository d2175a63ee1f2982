"""One HTML report for every run (``evaluate``, ``reproduce``, the benchmark): :func:`write_report`.

A Jinja2 template renders a headline table (metric, CI over objects, chance, majority, the published figure,
``leaky`` / ``object_overlap`` flags), the warnings, any further tables and the figures, embedded so the page is
self-contained. Numbers are rounded for people; the JSON beside the report stays exact for machines.
"""

from ._headline import HEADLINE_COLUMNS, headline_table
from ._write import write_report

__all__ = ["HEADLINE_COLUMNS", "headline_table", "write_report"]
