"""Errors of the analysis package: one line naming the file or the value that is wrong.

`analysis` imports nothing of `tapcolumn`; the command line turns these into its one-line errors.
"""


class AnalysisError(ValueError):
    """An input the analysis cannot use (out-of-range value, empty table, bad option)."""


class DumpError(AnalysisError):
    """A dump file is missing, truncated or malformed; the message names the file."""
