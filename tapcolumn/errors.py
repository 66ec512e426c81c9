"""The exception types users see: each message is a single line naming the field or file."""


class TapcolumnError(Exception):
    """A user-facing failure; the CLI prints it as one line and exits with status 2."""


class EngineError(TapcolumnError):
    """The engine is missing, crashed, was killed, or broke a physical invariant."""


class DumpError(TapcolumnError):
    """A dump, log or restart file is missing, truncated or malformed."""
