"""tapcolumn analysis: pure functions on arrays and tidy tables (the exact model, dumps, geometry, statistics, figures)."""
