"""ftgc-gen: the command line. Each subcommand lives in ftgc_codegen/commands/<name>.py.

A command module defines HELP (one line), configure(parser) and run(args) -> int. User errors are raised as
FtgcError and printed as one line; argparse errors exit 2 with argparse's one-line message.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path

from .errors import FtgcError

COMMANDS = ("list", "check", "build", "trim", "sim", "report", "bench", "campaign", "export")


def _parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; only the command named in argv gets its options (configure() may import what they need),
    so `ftgc-gen --help` and a command's run import no more than that command."""
    argv = sys.argv[1:] if argv is None else argv
    chosen = next((a for a in argv if not a.startswith("-")), None)
    parser = argparse.ArgumentParser(
        prog="ftgc-gen",
        description="Check, generate and fly SDRE guidance and control laws for damaged aircraft.",
    )
    parser.add_argument("--models", dest="models_dir", metavar="DIR", type=Path, default=None,
                        help="a folder of your own models (DIR/<name>/model.py), beside the shipped ones; generated "
                             "code goes to generated/ and libraries to build/ beside DIR (default: the folder a "
                             "project file ftgc.toml in this folder or above names, else shipped models only)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.endswith(f"commands.{name}"):
                continue  # command not built yet
            raise
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        if name == chosen:
            mod.configure(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = _parser(argv)
    args = parser.parse_args(argv)
    try:
        from .registry import project_models, use_models

        use_models(args.models_dir if args.models_dir is not None else project_models())
        return int(args._run(args) or 0)
    except FtgcError as exc:
        print(f"ftgc-gen {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("ftgc-gen: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`, which closed early: not an error
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        except OSError:
            pass
        return 0
    except Exception as exc:  # a defect, not a user error: one line, the traceback on request
        if os.environ.get("FTGC_DEBUG"):
            raise
        first = str(exc).splitlines()[0] if str(exc) else ""
        print(f"ftgc-gen {args.command}: internal error: {type(exc).__name__}: {first} "
              "(set FTGC_DEBUG=1 for the traceback, and please report it)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
