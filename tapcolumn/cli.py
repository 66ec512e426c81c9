"""The `tapcolumn` command: what the Snakemake rules and users call.

Every failure a user can cause (bad config, bad flag, missing engine, malformed file, crashed
engine) ends in one line on stderr naming the field or file, and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from tapcolumn.errors import TapcolumnError

Handler = Callable[[argparse.Namespace], int]
_COMMANDS: dict[str, tuple[Callable[[argparse.ArgumentParser], None], Handler]] = {}


def command(name: str, setup: Callable[[argparse.ArgumentParser], None]):
    def register(handler: Handler) -> Handler:
        _COMMANDS[name] = (setup, handler)
        return handler

    return register


def _setup_check(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, help="YAML config file to validate")


@command("check-config", _setup_check)
def _check_config(args: argparse.Namespace) -> int:
    from tapcolumn import config

    cfg = config.load(args.config)
    names = ", ".join(s["name"] for s in cfg["scenes"])
    print(f"{args.config}: valid ({len(cfg['scenes'])} scenes: {names}; preset {cfg['preset']})")
    return 0


def _setup_analytic(p: argparse.ArgumentParser) -> None:
    p.add_argument("--H", type=float, required=True, help="channel width, 1 < H < 1.866")
    p.add_argument("--N", type=int, required=True, help="number of disks, N >= 2")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


@command("analytic", _setup_analytic)
def _analytic(args: argparse.Namespace) -> int:
    from analysis import bowles_ashwin

    try:
        info = bowles_ashwin.summary(args.H, args.N)
    except ValueError as exc:  # out-of-range H or N: the model states which
        raise TapcolumnError(str(exc)) from None
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        for key, val in info.items():
            if isinstance(val, list):
                val = f"[{len(val)} values]"
            print(f"{key:>16}: {val}")
    return 0


def _setup_figure(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", help="figure module in analysis.figures (e.g. fig3_phi_gamma)")
    p.add_argument("--steps", type=Path, help="steps.parquet")
    p.add_argument("--taps", type=Path, help="taps.parquet")
    p.add_argument("--out", type=Path, required=True, help="output stem (writes .png and .pdf)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE")


@command("figure", _setup_figure)
def _figure(args: argparse.Namespace) -> int:
    try:
        module = importlib.import_module(f"analysis.figures.{args.name}")
    except ModuleNotFoundError:
        raise TapcolumnError(f"figure: no figure module analysis.figures.{args.name}") from None
    tables: dict[str, Any] = {}
    for key in ("steps", "taps"):
        path = getattr(args, key)
        if path is not None:
            tables[key] = read_table(path)
    options = dict(o.split("=", 1) for o in args.option)
    try:
        written = module.draw(**tables, out=args.out, **options)
    except (ValueError, KeyError) as exc:
        raise TapcolumnError(f"figure {args.name}: {exc}") from None
    for path in written:
        print(path)
    return 0


def read_table(path: Path) -> Any:
    import pandas as pd

    try:
        return pd.read_parquet(path)
    except FileNotFoundError:
        raise TapcolumnError(f"{path}: no such table") from None
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise TapcolumnError(
            f"{path}: not a readable parquet table ({type(exc).__name__})"
        ) from None


def _register_engine_commands() -> None:
    # the engine commands live with the engine code; importing registers them
    importlib.import_module("tapcolumn.commands")


def build_parser() -> argparse.ArgumentParser:
    _register_engine_commands()
    parser = argparse.ArgumentParser(prog="tapcolumn", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (setup, handler) in _COMMANDS.items():
        p = sub.add_parser(name, help=(handler.__doc__ or name).strip().splitlines()[0])
        setup(p)
        p.set_defaults(handler=handler)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except TapcolumnError as exc:
        print(f"tapcolumn {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"tapcolumn {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    # run as `python -m tapcolumn.cli`: use the importable module so that the engine commands,
    # which register into `tapcolumn.cli`, are found
    from tapcolumn.cli import main as package_main

    sys.exit(package_main())
