"""Restart files that link a chain's segments: a size and sha256 record beside each, checked first.

LIGGGHTS 3.8 restarts have no footer: the engine reads a file with its last bytes cut off, or
with bytes overwritten, without complaint, and stops with errors that do not name the file on
heavier damage. So the runner records every restart's size and sha256 next to it
(`<restart>.check`) and checks them before any engine starts.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from tapcolumn import engines
from tapcolumn.errors import DumpError


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def restart_record(path: Path) -> Path:
    """Where the size and sha256 of restart file `path` are recorded: `<path>.check`."""
    return path.with_name(path.name + ".check")


def record_restart(path: Path) -> Path:
    """Record a restart file's size and sha256 as it is written, for `validate_restart`."""
    record = restart_record(path)
    record.write_text(f"{path.stat().st_size} {_sha256(path)}\n")
    return record


def validate_restart(path: Path, engine: str = "liggghts") -> Path:
    """The restart file `path` (resolved) if the engine can be given it; else DumpError naming it.

    LIGGGHTS 3.8 restarts have no footer: the engine reads a file with its last bytes cut off,
    or with bytes overwritten, without complaint, and stops with errors that do not name the
    file on heavier damage. So the runner records every restart's size and sha256 next to it
    (`<restart>.check`) and checks them here, before any engine starts. A restart without a
    record (written by hand or by an older runner) is only checked for the engine's header.
    """
    path = Path(path).resolve()
    if not path.is_file() or path.stat().st_size == 0:
        raise DumpError(f"{path}: restart file is missing or empty")
    size = path.stat().st_size
    record = restart_record(path)
    if record.is_file():
        try:
            text_size, want_sha = record.read_text().split()
            want_size = int(text_size)
        except ValueError:
            raise DumpError(
                f"{record}: malformed restart record (expected '<bytes> <sha256>')"
            ) from None
        if size < want_size:
            raise DumpError(
                f"{path}: restart file is truncated ({size} of the {want_size} bytes recorded in "
                f"{record.name} when it was written)"
            )
        if size != want_size or _sha256(path) != want_sha:
            raise DumpError(
                f"{path}: restart file is corrupted ({size} bytes; its sha256 differs from the one "
                f"recorded in {record.name} when it was written)"
            )
        return path
    signature = engines.spec(engine).restart_signature
    if signature is not None:
        with open(path, "rb") as fh:
            head = fh.read(256)
        if signature not in head:
            raise DumpError(
                f"{path}: not a {engine} restart file (no {signature.decode()!r} header)"
            )
    return path
