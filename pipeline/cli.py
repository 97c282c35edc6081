"""The command line: ``python -m pipeline COMMAND ...`` (docs/design.md section 3.1)."""

from __future__ import annotations

import argparse
import sys

from pipeline.cli_args import Parser, add_arguments, options
from pipeline.commands import COMMANDS
from planner.world import ConfigError


def build_parser() -> argparse.ArgumentParser:
    """Every command's arguments, from its options dataclass (pipeline.commands)."""
    parser = Parser(prog="python -m pipeline", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (cls, run) in COMMANDS.items():
        p = sub.add_parser(name, help=" ".join(cls.__doc__.split()))
        add_arguments(p, cls)
        p.set_defaults(func=lambda args, cls=cls, run=run: run(options(cls, args)))
    from pipeline.scenarios_cli import register  # scenarios generate | show | list

    register(sub)
    return parser


def _interrupted(e: KeyboardInterrupt) -> int:
    from pipeline.signals import Interrupted

    signum = e.signum if isinstance(e, Interrupted) else 2
    name = {2: "SIGINT (Ctrl-C)", 15: "SIGTERM"}.get(signum, f"signal {signum}")
    s = getattr(e, "summary", None)
    held = (f": {s.skipped + s.done} of {s.total} missions complete, the manifest says which; "
            "run again to resume") if s is not None else ""
    print(f"interrupted by {name}{held}", file=sys.stderr)
    return 128 + signum


def main(argv: list[str] | None = None) -> int:
    """Every refusal and every environment failure is one line on stderr: ``error: ...`` and
    exit code 2; an interruption is one line and 128 + the signal; a failed mission is
    listed and the exit code is 1."""
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        return _interrupted(e)
    except OSError as e:  # a full or read-only disk, a file where a folder should be, ...
        where = f"{e.filename}: " if e.filename else ""
        print(f"error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except Exception as e:
        from pipeline.signals import interrupt_of

        stopped = interrupt_of(e)  # a signal that landed inside DuckDB
        if stopped is None:
            raise
        return _interrupted(stopped)
