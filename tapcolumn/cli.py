"""The `tapcolumn` command: what the Snakemake rules and users call.

Every failure a user can cause (bad config, bad flag, missing engine, malformed file, crashed
engine) ends in one line on stderr naming the field or file, and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from analysis.errors import AnalysisError
from tapcolumn.commands import COMMANDS
from tapcolumn.errors import TapcolumnError

USER_ERRORS = (TapcolumnError, AnalysisError)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tapcolumn", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (setup, handler) in COMMANDS.items():
        text = (handler.__doc__ or name).strip().splitlines()[0]
        p = sub.add_parser(name, help=text, description=text)
        setup(p)
        p.set_defaults(handler=handler)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except USER_ERRORS as exc:
        print(f"tapcolumn {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"tapcolumn {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader stopped early (`tapcolumn status RUN | head`)
        # stdout's buffer would fail again at exit: point it at nothing, as a pipe reader expects
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
