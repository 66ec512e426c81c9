"""tapcolumn analysis: pure functions on arrays and tidy tables.

The exact model, dumps, geometry, statistics and figures; the workflow calls it, never the reverse.
"""
