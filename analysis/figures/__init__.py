"""Figures: each module draws one figure from tidy tables (never runs an engine).

A figure module ``analysis.figures.<name>`` has

* ``draw(steps=None, taps=None, *, out, <options>) -> list[Path]``: draws from the tables and
  returns every path it wrote.  It computes nothing of its own: the numbers come from the
  ``analysis`` modules (tested there); it picks rows of their tables and draws them.  Its options
  are keyword parameters with annotated types (``int``, ``float``, ``bool``, ``str``, ``Path``, a
  ``Literal`` of strings, ``tuple[float, ...]``, or any of these ``| None``).
* ``OUTPUTS``: the suffixes of every file it writes under the stem ``out`` (as
  ``out.with_suffix``), and, if some option names a further file it writes, ``OUTPUT_OPTIONS``.
* optionally, what it reads of the tables, so a run's taps are never loaded whole
  (``figure_reads``; tapcolumn.tables.read_taps does the reading): ``READS``, the tables it uses
  (default both ``("steps", "taps")``); ``TAPS_COLUMNS``, the taps columns it uses (default all);
  ``TAPS_ROWS``, column == value conditions on the taps rows, or a function of its typed options
  returning them; ``TAPS_REDUCE``, a function of a taps table keeping the rows it draws that
  gives the same rows applied per partition and then to their concatenation (Fig. 1's extreme
  columns: only those taps' list columns are read).

``draw_figure`` is the one place where options given as text (the command line, the workflow)
become typed values, and where the files written are checked against the declared ones.
"""

from __future__ import annotations

import importlib
import inspect
import math
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    import pandas as pd

TABLE_PARAMETERS = ("steps", "taps", "out")
"""Parameters of every ``draw`` that are not options."""
NONE_TEXT = ("None", "none")
"""Option text meaning None, for an option annotated ``... | None``."""


class _BadValue(ValueError):
    pass


def figure_module(name: str) -> types.ModuleType:
    """The figure module ``analysis.figures.<name>``; a one-line ValueError if there is none."""
    if not name.isidentifier() or name.startswith("_"):
        raise ValueError(f"figure {name}: no figure module analysis.figures.{name}")
    qualified = f"{__name__}.{name}"
    try:
        module = importlib.import_module(qualified)
    except ModuleNotFoundError as exc:
        if exc.name != qualified:  # the module exists but misses a dependency: not our message
            raise
        raise ValueError(f"figure {name}: no figure module {qualified}") from None
    if not callable(getattr(module, "draw", None)) or not hasattr(module, "OUTPUTS"):
        raise ValueError(f"figure {name}: {qualified} is not a figure (no draw and OUTPUTS)")
    return module


def option_types(name: str) -> dict[str, Any]:
    """The options of figure ``name`` and their resolved annotations, in signature order."""
    draw = figure_module(name).draw
    hints = typing.get_type_hints(draw)
    return {p: hints[p] for p in inspect.signature(draw).parameters if p not in TABLE_PARAMETERS}


def declared_outputs(
    name: str, out: Path, options: Mapping[str, object] | None = None
) -> list[Path]:
    """Every file figure ``name`` declares it writes for the stem ``out`` and these options."""
    module = figure_module(name)
    paths = [Path(out).with_suffix(suffix) for suffix in module.OUTPUTS]
    for key in getattr(module, "OUTPUT_OPTIONS", ()):
        value = (options or {}).get(key)
        if value is not None and value not in NONE_TEXT:
            paths.append(Path(str(value)))
    return paths


@dataclass(frozen=True)
class Reads:
    """What a figure reads of the tables (see the module docstring)."""

    tables: tuple[str, ...] = ("steps", "taps")
    columns: tuple[str, ...] | None = None
    rows: Mapping[str, object] = field(default_factory=dict)
    reduce: Callable[[pd.DataFrame], pd.DataFrame] | None = None


def typed_options(name: str, options: Mapping[str, str]) -> dict[str, Any]:
    """Options given as text converted to the annotated types of figure ``name``'s ``draw``
    (see ``draw_figure`` for the rules and its one-line ValueErrors)."""
    module = figure_module(name)
    kinds = option_types(name)
    unknown = sorted(set(options) - set(kinds))
    if unknown:
        takes = f"its options: {', '.join(kinds)}" if kinds else "it takes no options"
        raise ValueError(f"figure {name}: unknown option {unknown[0]}= ({takes})")
    parameters = inspect.signature(module.draw).parameters
    for key in kinds:
        if parameters[key].default is inspect.Parameter.empty and key not in options:
            raise ValueError(f"figure {name}: option {key}= is required ({_describe(kinds[key])})")
    typed = {}
    for key, text in options.items():
        try:
            typed[key] = _convert(str(text), kinds[key])
        except _BadValue:
            raise ValueError(
                f"figure {name}: option {key}={text!r}: expected {_describe(kinds[key])}"
            ) from None
    return typed


def figure_reads(name: str, options: Mapping[str, str]) -> Reads:
    """The tables, taps columns and taps rows figure ``name`` reads with these options."""
    module = figure_module(name)
    rows = getattr(module, "TAPS_ROWS", {})
    if callable(rows):
        rows = rows(**typed_options(name, options))
    columns = getattr(module, "TAPS_COLUMNS", None)
    return Reads(
        tables=tuple(getattr(module, "READS", ("steps", "taps"))),
        columns=None if columns is None else tuple(columns),
        rows=dict(rows),
        reduce=getattr(module, "TAPS_REDUCE", None),
    )


def draw_figure(
    name: str,
    *,
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    out: Path,
    options: Mapping[str, str],
) -> list[Path]:
    """Draw figure ``name`` from the tables with options given as text; return the paths written.

    Each option is converted to its parameter's annotated type: "None" (or "none") is None for
    an optional one, bool is true/false (any case), tuple[float, ...] is comma-separated.  An
    unknown option, a missing required one or a value of the wrong type is a one-line ValueError
    naming the figure and the option; a ValueError or KeyError of ``draw`` (bad tables) comes out
    as a ValueError starting "figure <name>: " too.  A figure that writes other files than it
    declares (``declared_outputs``) is a RuntimeError: a bug in the figure, not bad input.
    """
    module = figure_module(name)
    typed = typed_options(name, options)
    try:
        written = list(module.draw(steps=steps, taps=taps, out=Path(out), **typed))
    except ValueError as exc:  # bad tables: the figure's own one-line message, named
        raise ValueError(f"figure {name}: {exc}") from None
    except KeyError as exc:  # a column the table lacks
        raise ValueError(f"figure {name}: missing column or key {exc}") from None
    declared = declared_outputs(name, Path(out), typed)
    if written != declared:
        raise RuntimeError(
            f"figure {name} wrote {[str(p) for p in written]} "
            f"but declares {[str(p) for p in declared]}"
        )
    return written


def _optional(kind: Any) -> tuple[bool, Any]:
    # (is ``T | None``, T) for a union with None; (False, kind) otherwise
    if typing.get_origin(kind) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        if len(args) != 1:
            raise TypeError(f"option type {kind}: only one type besides None is supported")
        return len(args) < len(typing.get_args(kind)), args[0]
    return False, kind


def _describe(kind: Any) -> str:
    optional, kind = _optional(kind)
    origin = typing.get_origin(kind)
    if origin is Literal:
        text = "one of " + ", ".join(str(a) for a in typing.get_args(kind))
    elif origin is tuple:
        text = f"a comma-separated list, each {_describe(_item_type(kind))}"
    elif kind in _SCALARS:
        text = _SCALARS[kind][0]
    else:
        raise TypeError(f"option type {kind} is not supported")
    return f"{text} or None" if optional else text


def _item_type(kind: Any) -> Any:
    args = typing.get_args(kind)
    if len(args) != 2 or args[1] is not Ellipsis:
        raise TypeError(f"option type {kind}: only tuple[T, ...] is supported")
    return args[0]


def _convert(text: str, kind: Any) -> Any:
    optional, kind = _optional(kind)
    if optional and text in NONE_TEXT:
        return None
    origin = typing.get_origin(kind)
    if origin is Literal:
        if text not in typing.get_args(kind):
            raise _BadValue(text)
        return text
    if origin is tuple:
        return tuple(_convert(part.strip(), _item_type(kind)) for part in text.split(","))
    if kind not in _SCALARS:
        raise TypeError(f"option type {kind} is not supported")
    return _SCALARS[kind][1](text)


def _to_int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise _BadValue(text) from None


def _to_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise _BadValue(text) from None
    if not math.isfinite(value):
        raise _BadValue(text)
    return value


def _to_bool(text: str) -> bool:
    if text.lower() not in ("true", "false"):
        raise _BadValue(text)
    return text.lower() == "true"


def _to_path(text: str) -> Path:
    if not text:
        raise _BadValue(text)
    return Path(text)


_SCALARS: dict[Any, tuple[str, Any]] = {
    int: ("an integer", _to_int),
    float: ("a finite number", _to_float),
    bool: ("true or false", _to_bool),
    str: ("text", str),
    Path: ("a path", _to_path),
}
